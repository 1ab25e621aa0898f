"""The whole task: an approach in free space, a guarded touchdown, the tracking, a lift-off.

The scenario's task keys (all 0 or absent: the paper's task, which starts in contact, bit for
bit the same):

    task.approach_height [m]   start this far above the path's first point, along the normal
    task.approach_hold   [s]   and hold there this long first (the networks learning to hold
                               the arm, before it comes down)
    task.approach_speed  [m/s] and come down at this mean speed (a quintic from rest to rest),
                               the last 2 mm thirty times slower, to 1 mm below the surface
                               (a guarded move: the touch at about 0.4 mm/s)
    task.touchdown_force [N]   contact is the force above this (the guard)
    task.retract_height  [m]   after the laps: lambda_d ramped down over the force ramp's time,
                               then a lift-off along the normal to this height

`Schedule` lays the phases out in time: the approach over [0, t_touch), the tracking (the task
as it is without phases, shifted by t_touch) up to t_track_end, the force released over
[t_track_end, t_lift), the lift over [t_lift, t_end].

**The mode.** Off the surface there is no constraint, and the hybrid law (P-17) is not the law:
`ModeSwitch` holds `mode` (0 free space, 1 contact) as a discrete state, updated at every plant
step with hysteresis on the sensor's lambda: free -> contact when lambda rises above
touchdown_force, contact -> free when it stays below a quarter of it for RELEASE_TIME during the
landing (the tool bounced off and stayed off), and at t_lift by the schedule. The switch is therefore a discrete event of the diagram,
not a branch on a noisy signal. `FreeSpaceLaw` applies, in free space, the joint-space law

    u = f_hat + K_D_free (qdot_d - qdot + Lambda_free (q_d - q))   over all five joints

with no force term, and in contact the hybrid controller's own u, blended over BLEND_TIME after
the touchdown and back over HANDBACK_TIME at the lift-off (bumpless transfers: at the lift-off
the force loop's integral carries part of the arm, which a sudden hand-back would drop on the
table). The compensator runs in both modes and keeps its state and its learning across the
switch; in free space (the controller's `mode` input) it learns from the joint-space s above in
the place of L s, and there is no force error to integrate or learn from.

**Holding the arm in free space.** Cold, the weights are zero and f_hat holds nothing: the
gravity torque on the shoulder at q(0) is 9.2 N m, which the contact law's K_D Lambda = 10 would
answer with a sag of about 0.9 rad; (P-23)'s learned weights do not hold it either, never having
learned the weight along J_h^T. The free-space law therefore has gains of its own
(`controller.free_space`, default K_D = [200, 400, 200, 20, 10], Lambda = 20: a sag of about
1 mrad at the shoulder, each joint's discrete loop h K_D / I well below 2); a learned start
(`--trials`, `--warm-start`) of a force-aware law adds an f_hat that carries the weight too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.arm import NUM_JOINTS
from ..common.checks import config, nonneg, positive, vector
from ..common.layout import Layout
from .paths import smoothstep

FREE, CONTACT = 0.0, 1.0
RELEASE_FRACTION = 0.25
"""Contact -> free while landing when lambda stays below this fraction of touchdown_force ..."""
RELEASE_TIME = 0.05
"""... for this long [s]: a bounce off the surface shorter than this keeps the contact mode."""
BLEND_TIME = 0.01
"""The free-space law hands over to the hybrid law over this long after the touchdown [s]: the
actuation is blended, so that the stiff joint-space law's share of the arm's weight passes to the
force loop without a jump (a bumpless transfer)."""
HANDBACK_TIME = 0.2
"""The hybrid law hands back to the free-space law over this long at the lift-off [s]: the force
loop's support of the arm (its integral) passes to the free-space law's without a drop."""


@config
class FreeSpaceConfig:
    """The joint-space law of the free-space phases (scorbot_drake/phases.py)."""

    K_D: list[float] = field(default_factory=lambda: [200.0, 400.0, 200.0, 20.0, 10.0])
    """diag(K_D) over all five joints [N m s/rad]."""
    Lambda: list[float] = field(default_factory=lambda: [20.0, 20.0, 20.0, 20.0, 20.0])
    """diag(Lambda): s = (qdot_d - qdot) + Lambda (q_d - q) [1/s]."""

    def check(self, key: str = "controller.free_space") -> None:
        vector(self.K_D, f"{key}.K_D", NUM_JOINTS, positive)
        vector(self.Lambda, f"{key}.Lambda", NUM_JOINTS, positive)


@dataclass(frozen=True)
class Schedule:
    """The phases in time [s] (see the module's docstring); all zero but `tracking` without phases."""

    approach: float
    tracking: float
    release: float
    lift: float
    approach_height: float = 0.0
    retract_height: float = 0.0
    touchdown_force: float = 0.0

    @property
    def phased(self) -> bool:
        return self.approach > 0 or self.lift > 0

    @property
    def t_touch(self) -> float:
        return self.approach

    @property
    def t_track_end(self) -> float:
        return self.approach + self.tracking

    @property
    def t_lift(self) -> float:
        return self.t_track_end + self.release

    @property
    def end(self) -> float:
        return self.t_lift + self.lift


STANDOFF = 0.002
"""The approach's last stretch [m]: from this height (or half the approach height, if less) to
half of it below the surface the tool comes down SLOWDOWN times slower, so that it touches at
about 0.4 mm/s and presses until the guard trips (the overshoot of the touch follows its speed:
docs/results.md)."""
SLOWDOWN = 30.0


def standoff(task) -> float:
    return min(STANDOFF, task.approach_height / 2.0)


def press_depth(task) -> float:
    """How far below the surface the approach's reference ends: a guarded move presses on
    until the guard trips (a free-space law that tracks well would otherwise just touch)."""
    return standoff(task) / 2.0


def schedule(task, tracking: float) -> Schedule:
    """The phases of task, its tracking lasting `tracking` (reference_duration)."""
    h, v = task.approach_height, task.approach_speed
    slow = (standoff(task) + press_depth(task)) * SLOWDOWN / v
    approach = task.approach_hold + (h - standoff(task)) / v + slow if h > 0 else 0.0
    lift = task.retract_height / task.approach_speed if task.retract_height > 0 else 0.0
    release = task.force_profile.ramp_time if lift > 0 else 0.0
    return Schedule(approach, tracking, release, lift, task.approach_height, task.retract_height,
                    task.touchdown_force)


def check_task_phases(task, key: str = "task") -> None:
    nonneg(task.approach_height, f"{key}.approach_height")
    nonneg(task.approach_hold, f"{key}.approach_hold")
    positive(task.approach_speed, f"{key}.approach_speed")
    nonneg(task.touchdown_force, f"{key}.touchdown_force")
    nonneg(task.retract_height, f"{key}.retract_height")
    if task.approach_height > 0:
        positive(task.touchdown_force, f"{key}.touchdown_force")


def elevation(t, start: float, duration: float, height: float, rising: bool):
    """(e, e_dot, e_ddot): D's height above the surface along its normal, a quintic from rest to
    rest over [start, start + duration], from height to 0 (approach) or from 0 to height (lift)."""
    s, ds, dds = smoothstep((np.asarray(t, float) - start) / duration)
    sign = 1.0 if rising else -1.0
    return (height * (s if rising else 1.0 - s), sign * height * ds / duration, sign * height * dds / duration**2)


def approach_elevation(t, task):
    """(e, e_dot, e_ddot) of the approach at t (a number or an array): held at approach_height
    over the hold, a quintic down to the standoff at the mean approach_speed, then a quintic
    SLOWDOWN times slower to press_depth below the surface."""
    h, v, s_off, hold = task.approach_height, task.approach_speed, standoff(task), task.approach_hold
    t1 = hold + (h - s_off) / v
    depth = press_depth(task)
    fast = elevation(t, hold, t1 - hold, h - s_off, False)
    slow = elevation(t, t1, (s_off + depth) * SLOWDOWN / v, s_off + depth, False)
    early = np.asarray(t) < t1
    e, de, dde = (np.where(early, a, b) for a, b in zip((fast[0] + s_off, *fast[1:]), (slow[0] - depth, *slow[1:])))
    return (float(e), float(de), float(dde)) if np.ndim(e) == 0 else (e, de, dde)


class ModeSwitch(LeafSystem):
    """The contact mode as a discrete event (the module's docstring).

    Input:  lambda (1), the sensor's normal force.
    Output: mode (1): 0 free space, 1 contact; blend (1): the hybrid law's share of the
            actuation, rising to 1 over BLEND_TIME in contact and falling to 0 over HANDBACK_TIME
            in free space (FreeSpaceLaw).
    State:  mode, the time lambda has been low, the blend, updated every `period` (the plant step):
            free -> contact when lambda > touchdown_force before t_lift; contact -> free when
            lambda stays below RELEASE_FRACTION touchdown_force for RELEASE_TIME before
            `landing_until` (the tool bounced off and stayed off), and at t_lift.
    """

    def __init__(self, plan: Schedule, period: float, landing_until: float):
        super().__init__()
        self.plan, self.landing_until, self.period = plan, float(landing_until), float(period)
        self._lambda = self.DeclareVectorInputPort("lambda", 1)
        start = FREE if plan.approach > 0 else CONTACT
        self._mode = self.DeclareDiscreteState(BasicVector([start]))
        self._low = self.DeclareDiscreteState(1)  # how long lambda has been below the release force [s]
        # The hybrid law's share of the actuation: up to 1 over BLEND_TIME in contact, down to 0
        # over HANDBACK_TIME in free space (the lift-off's hand-back, without a drop).
        self._share = self.DeclareDiscreteState(BasicVector([start]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Update)
        self.DeclareStateOutputPort("mode", self._mode)
        self.DeclareStateOutputPort("blend", self._share)

    def next_mode(self, t: float, mode: float, low: float, lam: float) -> tuple[float, float]:
        """(mode, low) after one update at t (the rule above)."""
        on = self.plan.touchdown_force
        if t >= self.plan.t_lift - 1e-12 and self.plan.lift > 0:
            return FREE, 0.0
        if mode == FREE:
            return (CONTACT if lam > on else FREE), 0.0
        low = low + self.period if lam < RELEASE_FRACTION * on else 0.0
        if t < self.landing_until and low >= RELEASE_TIME - 1e-12:
            return FREE, 0.0
        return CONTACT, low

    def _Update(self, context, discrete_state):
        mode = context.get_discrete_state(self._mode).GetAtIndex(0)
        low = context.get_discrete_state(self._low).GetAtIndex(0)
        share = context.get_discrete_state(self._share).GetAtIndex(0)
        mode, low = self.next_mode(context.get_time(), mode, low, float(self._lambda.Eval(context)[0]))
        discrete_state.get_mutable_vector(self._mode).SetAtIndex(0, mode)
        discrete_state.get_mutable_vector(self._low).SetAtIndex(0, low)
        share = min(1.0, share + self.period / BLEND_TIME) if mode == CONTACT else \
            max(0.0, share - self.period / HANDBACK_TIME)
        discrete_state.get_mutable_vector(self._share).SetAtIndex(0, share)


FREE_INPUTS = Layout(("plant_state", 2 * NUM_JOINTS), ("q_d", NUM_JOINTS), ("qdot_d", NUM_JOINTS),
                     ("f_hat", NUM_JOINTS), ("contact_actuation", NUM_JOINTS), ("blend", 1))


class FreeSpaceLaw(LeafSystem):
    """The actuation of a phased task: in contact the hybrid controller's own u, in free space
    u = f_hat + K_D_free (qdot_d - qdot + Lambda_free (q_d - q)), clamped at the effort limits.

    Inputs: plant_state (10), q_d (5), qdot_d (5), f_hat (5, the compensator's; a controller
            without one: 0), contact_actuation (5, the controller's u), blend (1, ModeSwitch's:
            0 free space, rising to 1 over BLEND_TIME after the touchdown).
    Output: actuation (5) = blend u_contact + (1 - blend) u_free.
    """

    def __init__(self, free: FreeSpaceConfig, effort_limits, saturate: bool = True):
        super().__init__()
        self.K_D, self.Lambda = np.asarray(free.K_D, float), np.asarray(free.Lambda, float)
        self.limits, self.saturate = np.asarray(effort_limits, float), bool(saturate)
        self._in = {name: self.DeclareVectorInputPort(name, size) for name, size in FREE_INPUTS}
        self.DeclareVectorOutputPort("actuation", NUM_JOINTS, self._CalcActuation,
                                     prerequisites_of_calc={p.ticket() for p in self._in.values()})

    def free_space_torque(self, x, q_d, qdot_d, f_hat) -> np.ndarray:
        q, qdot = x[:NUM_JOINTS], x[NUM_JOINTS:]
        u = f_hat + self.K_D * ((qdot_d - qdot) + self.Lambda * (q_d - q))
        return np.clip(u, -self.limits, self.limits) if self.saturate else u

    def _CalcActuation(self, context, output: BasicVector):
        blend = self._in["blend"].Eval(context)[0]
        if blend >= 1.0:  # in contact, handed over
            output.SetFromVector(self._in["contact_actuation"].Eval(context))
            return
        free = self.free_space_torque(*(self._in[name].Eval(context)
                                        for name in ("plant_state", "q_d", "qdot_d", "f_hat")))
        output.SetFromVector(free if blend <= 0.0 else blend * self._in["contact_actuation"].Eval(context)
                             + (1.0 - blend) * free)


def touchdown_figures(t, lam, lam_d, plan: Schedule, contact_force: float) -> dict:
    """The touchdown: the peak force from the first contact to 2 s into the tracking (the landing
    and the force ramp), its overshoot (the largest lambda - lambda_d there, over the held
    lambda_d), and the time from the first contact until lambda stays within 10% of the held
    lambda_d of lambda_d; the lift-off: the time from the release's start to no force (NaN if it
    never came)."""
    out = {}
    touching = np.flatnonzero((lam > contact_force) & (t <= plan.t_track_end))
    if touching.size:
        t_c = float(t[touching[0]])
        hold = float(np.max(lam_d[(t >= plan.t_touch) & (t <= plan.t_track_end)]))
        window = (t >= t_c) & (t <= max(t_c, plan.t_touch) + 2.0)  # the landing, the force ramp and a second
        over = lam[window] - lam_d[window]
        track = (t >= t_c) & (t <= plan.t_track_end)
        off = track & (np.abs(lam - lam_d) > 0.1 * hold)
        settled = float(t[np.flatnonzero(off)[-1]]) if off.any() else t_c
        out.update(touchdown_time=t_c, touchdown_peak_force=float(np.max(lam[window])),
                   touchdown_overshoot=max(0.0, float(np.max(over)) / hold) if hold > 0 else math.nan,
                   touchdown_settle_time=settled - t_c)
    if plan.lift > 0:  # from the release's start (lambda_d ramped down) to no force
        free = np.flatnonzero((t >= plan.t_track_end) & (lam <= 0.05))
        out["liftoff_time_to_zero_force"] = float(t[free[0]] - plan.t_track_end) if free.size else math.nan
    return out
