"""The contact mode of a phased task and the law off the surface (task/schedule.py lays the
phases out: an approach in free space, a guarded touchdown, the tracking, a lift-off).

**The mode.** Off the surface there is no constraint, and the hybrid law (P-17) is not the law:
`ModeSwitch` holds `mode` (0 free space, 1 contact) as a discrete state, updated at every plant
step with hysteresis on the sensor's lambda: free -> contact when lambda rises above
touchdown_force, contact -> free when it stays below a quarter of it for RELEASE_TIME during the
landing (the tool bounced off and stayed off), and at t_lift by the schedule. The switch is
therefore a discrete event of the diagram, not a branch on a noisy signal. `FreeSpaceLaw`
applies, in free space, the joint-space law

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

from dataclasses import field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.arm import NUM_JOINTS
from ..common.checks import config, positive, vector
from ..common.layout import Layout
from ..task.schedule import Schedule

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
    """The joint-space law of the free-space phases (scorbot_drake/control/mode_switch.py)."""

    K_D: list[float] = field(default_factory=lambda: [200.0, 400.0, 200.0, 20.0, 10.0])
    """diag(K_D) over all five joints [N m s/rad]."""
    Lambda: list[float] = field(default_factory=lambda: [20.0, 20.0, 20.0, 20.0, 20.0])
    """diag(Lambda): s = (qdot_d - qdot) + Lambda (q_d - q) [1/s]."""

    def check(self, key: str = "controller.free_space") -> None:
        vector(self.K_D, f"{key}.K_D", NUM_JOINTS, positive)
        vector(self.Lambda, f"{key}.Lambda", NUM_JOINTS, positive)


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
