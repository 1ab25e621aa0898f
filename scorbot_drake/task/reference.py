"""The reference task (SPEC section 6; the paper's Section 4), from `scenario.task` and
`scenario.surface`: a closed path on the contact surface, the tool's orientation, the roll and a
force profile. The paper's task is a circle on the table with the tool pointing down.

- Path speed profile sigma(t): the quintic smoothstep s(u) = 10u^3 - 15u^4 + 6u^5 (C2) rises
  from 0 to 1 over [0, ramp_time], holds 1, falls over the last ramp_time:
  sigma(t) = s(clip(t / T_r)) - s(clip((t - T + T_r) / T_r)).
- Phase psi_dot = omega sigma, omega = 2 pi / lap_period. Since the smoothstep's integral
  over its ramp is T_r / 2, psi(T) = omega (T - T_r), and psi ends exactly at 2 pi laps when
  T = laps * lap_period + ramp_time (`reference_duration`; the paper task lasts 21 s). A polyline
  with a `speed` sets lap_period = its length / speed.
- The path c(psi) in the surface's (u, v) (scorbot_drake/paths.py: circle, figure_eight,
  oscillation, polyline), mapped onto the surface by its chart p(u, v) with the chain rule
  (scorbot_drake/surfaces.py). The paper's circle: p_d = centre + radius (cos psi, sin psi) on
  the table, whose (u, v) are (x, y). Point D is that point, or, for a ball tip, the ball's
  centre rho along the normal from it.
- The tool's pitch gamma = q2 + q3 + q4: "normal" points the tool's axis along -n (n the
  surface normal at the point) as far as the arm's pitch plane allows, gamma = atan2(a_z, a_r)
  of a = -n in the plane's (e_r, e_z), with its rates by differentiating that (n is affine in p
  on every surface); "fixed_pitch" holds tool_pitch.
- Roll q5d = roll_offset + roll_amplitude sin(roll_cycles psi); lambda_d from the force profile.
- Desired joints: analytic, not a spline. q_d is the closed-form IK of (p_D, gamma, q5d);
  qdot_d and qddot_d are its exact derivatives through the task map's Jacobian and bias
  acceleration (`ConstraintKinematics.task_motion`); tests/test_reference.py holds them to
  finite differences and |h(q_d)| to 1e-12.
- theta1d = q_d[[0, 2, 3, 4]] (and its rates): the reduced coordinates of SPEC section 3. Since
  J_h qdot_d = 0, qdot_d = L theta1d_dot (P-7) and qddot_d = L theta1d_ddot + Ldot theta1d_dot (P-8).

`validate_reference` refuses, before any simulation, a path point out of reach or off the
surface's body, a joint beyond its URDF range or faster than its datasheet speed (URDF velocity
limit), a surface normal out of the arm's pitch plane by more than task.pitch_plane_tolerance
(tool "normal"), and a constraint singular for the dependent shoulder (|dh/dq2| < MIN_DH_DQ2),
naming the time, the point and the limit.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.arm import JOINT_NAMES, THETA1_INDEX
from ..common.checks import ScenarioError
from ..model.kinematics import MIN_DH_DQ2, ConstraintKinematics
from ..common.ports import REFERENCE
from .paths import smoothstep
from .phases import approach_elevation, elevation, schedule
from ..model.surfaces import surface_from_config
from .config import (
    TaskConfig, check_task_timing, make_curve, make_force_profile, path_angle, reference_duration, timed_task,
)

def tool_pitch_rates(a, a_dot, a_ddot, q1, q1_dot, q1_ddot):
    """(gamma, gamma_dot, gamma_ddot, out_of_plane) of the tool axis a(t) (3, unit) seen in the
    pitch plane at base angle q1(t): one row of `tool_pitch_rates_many`."""
    rows = [np.asarray(x, float).reshape(1, 3) for x in (a, a_dot, a_ddot)]
    angles = (np.array([float(x)]) for x in (q1, q1_dot, q1_ddot))
    return tuple(float(x[0]) for x in tool_pitch_rates_many(*rows, *angles))


def tool_pitch_rates_many(a, a_dot, a_ddot, q1, q1_dot, q1_ddot):
    """(gamma, gamma_dot, gamma_ddot, out_of_plane), each (k,), of the tool axes a (k x 3, unit)
    with their rates, seen in the pitch plane at base angles q1 (k) with theirs: with
    e_r = (cos q1, sin q1, 0), e_p = (-sin q1, cos q1, 0), z = a.e_r + i a_z, gamma = arg z,
    gamma_dot = Im(z'/z), gamma_ddot = Im(z''/z - (z'/z)^2); out_of_plane = a.e_p (the sine of
    the angle by which a leaves the plane)."""
    c, s = np.cos(q1), np.sin(q1)

    def along(v):  # (v.e_r, v.e_p)
        return v[:, 0] * c + v[:, 1] * s, -v[:, 0] * s + v[:, 1] * c

    ar, ap = along(a)
    ad_r, ad_p = along(a_dot)
    add_r, _ = along(a_ddot)
    ar_dot = ad_r + q1_dot * ap
    ar_ddot = add_r + 2 * q1_dot * ad_p + q1_ddot * ap - q1_dot**2 * ar
    z = ar + 1j * a[:, 2]
    w1 = (ar_dot + 1j * a_dot[:, 2]) / z
    w2 = (ar_ddot + 1j * a_ddot[:, 2]) / z
    return np.arctan2(a[:, 2], ar), w1.imag, (w2 - w1 * w1).imag, ap


def base_angle_rates(p, p_dot, p_ddot):
    """(q1, q1_dot, q1_ddot) of q1 = atan2(y, x) along p(t) (p a 3-vector, or k x 3 with the
    results k each)."""
    p, p_dot, p_ddot = (np.asarray(v, float).T for v in (p, p_dot, p_ddot))
    x, y = p[0], p[1]
    xd, yd = p_dot[0], p_dot[1]
    r2 = x * x + y * y
    w = (x * yd - y * xd) / r2
    w_dot = (x * p_ddot[1] - y * p_ddot[0]) / r2 - 2.0 * (x * xd + y * yd) * w / r2
    return np.arctan2(y, x), w, w_dot


# --- the desired trajectory ----------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceSample:
    """The reference at one time t."""

    t: float
    psi: float
    p_d: np.ndarray
    """Desired contact point in the surface's (u, v) [m]: (x, y) on the table."""
    q_d: np.ndarray
    qdot_d: np.ndarray
    qddot_d: np.ndarray
    lambda_d: float
    p_D_d: np.ndarray
    """Desired point D in the world (3) [m]."""
    gamma_d: float
    """Desired tool pitch q2 + q3 + q4 [rad]."""
    out_of_plane: float
    """The sine of the angle by which the tool's ideal axis (-n, tool "normal") leaves the arm's
    pitch plane (0 for "fixed_pitch")."""
    elevation: float = 0.0
    """D's height above the surface along its normal [m]: 0 on it, > 0 in the approach and the
    lift-off (scorbot_drake/phases.py)."""

    @property
    def theta1d(self) -> np.ndarray:
        return self.q_d[THETA1_INDEX]

    @property
    def theta1d_dot(self) -> np.ndarray:
        return self.qdot_d[THETA1_INDEX]

    @property
    def theta1d_ddot(self) -> np.ndarray:
        return self.qddot_d[THETA1_INDEX]


SAMPLE_KEYS = ("t", "psi", "p_d", "q_d", "qdot_d", "qddot_d", "theta1d", "theta1d_dot", "theta1d_ddot", "lambda_d",
               "p_D_d", "gamma_d", "elevation")


MAX_SAMPLES = 20_000_000
"""The most samples a task may have at the plant step (5.5 hours at 1 ms; the reference's table
and the log hold them all)."""


class TaskReference:
    """The desired path, tool pitch, roll, joints and force of the scenario's task as functions
    of time."""

    def __init__(self, scenario, kinematics: ConstraintKinematics | None = None):
        self.scenario = scenario
        self.curve = make_curve(scenario.task)
        self.task = timed_task(scenario.task, self.curve)
        check_task_timing(self.task)
        self.force_profile = make_force_profile(self.task)
        self.plan = schedule(self.task, reference_duration(self.task))
        """The phases in time (approach, tracking, release, lift; phases.py)."""
        self.duration = self.plan.end
        self.kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)
        self.surface = surface_from_config(scenario)
        """The contact surface the path is written on (D runs on it, or rho off it for a ball)."""
        self.rho = scenario.tip.rho
        self._samples_every: dict[float, list[ReferenceSample]] = {}
        self._stacked_every: dict[float, dict[str, np.ndarray]] = {}
        plane = self.kinematics._plane_normal
        self._down_on_a_level_plane = plane is not None and plane[2] == 1.0
        """D on a level plane (the paper's table): the tool "normal" points down, its pitch
        -pi/2 (`tool_down_motion`)."""

    @staticmethod
    def timed(scenario) -> TaskConfig:
        """scenario.task with its effective lap_period (a polyline's length / speed)."""
        return timed_task(scenario.task, make_curve(scenario.task))

    def path(self, t: float):
        """(psi, uv, p, p_dot, p_ddot): the phase, the path point in (u, v) and the contact
        point on the surface in the world with its rates, at t."""
        psi, psi_dot, psi_ddot = path_angle(t, self.task)
        c, dc, ddc = self.curve.at(psi)
        uv_dot = dc * psi_dot
        uv_ddot = ddc * psi_dot**2 + dc * psi_ddot
        try:
            p, p_dot, p_ddot = self.surface.motion(c, uv_dot, uv_ddot)
        except ValueError as e:
            raise ScenarioError(f"reference at t = {t:.3f} s: {e}") from None
        return psi, psi_dot, psi_ddot, c, p, p_dot, p_ddot

    def roll(self, psi, psi_dot, psi_ddot):
        """(q5d, its rate and second rate): roll_offset + roll_amplitude sin(roll_cycles psi)."""
        k = self.task
        A, n = k.roll_amplitude, k.roll_cycles
        s, c = np.sin(n * psi), np.cos(n * psi)  # psi a number or an array
        return (k.roll_offset + A * s, A * n * c * psi_dot, -A * n * n * s * psi_dot**2 + A * n * c * psi_ddot)

    def at(self, t: float) -> ReferenceSample:
        """The reference at t (held at rest before 0 and after the duration); with phases, the
        approach before the tracking and the release and lift-off after it (phases.py)."""
        t = float(t)
        return self._tracking_at(t) if not self.plan.phased else phased_at(self, t)

    def _tracking_at(self, t: float) -> ReferenceSample:
        """The task without its phases, at t (held at rest before 0 and after its duration)."""
        psi, psi_dot, psi_ddot, uv, p, p_dot, p_ddot = self.path(t)
        n, n_dot, n_ddot = self.surface.normal_rates(p, p_dot, p_ddot)
        D = (p + self.rho * n, p_dot + self.rho * n_dot, p_ddot + self.rho * n_ddot)
        if math.hypot(D[0][0], D[0][1]) < 1e-6:
            raise ScenarioError(f"reference at t = {t:.3f} s: point D ({D[0][0]:.4f}, {D[0][1]:.4f}, {D[0][2]:.4f}) m "
                                "is on the base's axis, where the base angle is undefined; move the path (task.path)")
        q1 = base_angle_rates(*D)
        if self.task.tool == "normal" and self._down_on_a_level_plane:
            gamma, out_of_plane = (-math.pi / 2, 0.0, 0.0), 0.0  # what tool_pitch_rates gives there
        elif self.task.tool == "normal":
            *gamma, out_of_plane = tool_pitch_rates(-n, -n_dot, -n_ddot, *q1)
        else:
            gamma, out_of_plane = (math.radians(self.task.tool_pitch), 0.0, 0.0), 0.0
        q5 = self.roll(psi, psi_dot, psi_ddot)
        try:
            if self._down_on_a_level_plane and tuple(gamma) == (-math.pi / 2, 0.0, 0.0):
                q, qdot, qddot = self.kinematics.tool_down_motion(D[0][:2], D[1][:2], D[2][:2], *q5)
            else:
                q, qdot, qddot = self.kinematics.task_motion(*D, gamma, q5)
        except ValueError as e:
            raise ScenarioError(f"reference at t = {t:.3f} s: {e}") from None
        lambda_d = self.force_profile.at(t)[0]
        return ReferenceSample(t, psi, uv, q, qdot, qddot, lambda_d, D[0], gamma[0], out_of_plane)

    def stacked_every(self, dt: float | None = None) -> dict[str, np.ndarray]:
        """The samples at sample_times(dt) as arrays (SAMPLE_KEYS and out_of_plane), computed once
        per dt and kept: what validation checks and the source's table holds."""
        dt = self.scenario.plant.time_step if dt is None else float(dt)
        if dt not in self._stacked_every:
            stacked = self._stacked(self.sample_times(dt))
            for a in stacked.values():
                a.setflags(write=False)  # shared by every reader of these samples
            self._stacked_every[dt] = stacked
        return self._stacked_every[dt]

    def _stacked(self, times) -> dict[str, np.ndarray]:
        """The samples at times as arrays: all at once (`_samples_at_once`), or one `at` per time
        where the arrays cannot take them."""
        out = self._samples_at_once(times)
        if out is None:
            samples = [self.at(t) for t in times]
            out = stack_samples(samples)
            out["out_of_plane"] = np.array([x.out_of_plane for x in samples])
        return out

    def _samples_at_once(self, times) -> dict[str, np.ndarray] | None:
        """`at` over all times at once, on arrays (`samples_at_once`); None if `at` takes every
        time, and the samples are then taken one by one. With phases: the tracking at once, the
        approach, release and lift-off (a few thousand samples) one by one."""
        return samples_at_once(self, times) if not self.plan.phased else phased_samples_at_once(self, times)

    def sample_times(self, dt: float | None = None) -> np.ndarray:
        """0, dt, 2 dt, ... up to the first grid time >= the duration (dt: the plant step)."""
        dt = self.scenario.plant.time_step if dt is None else dt
        n = math.ceil(self.duration / dt - 1e-9)
        if n > MAX_SAMPLES:
            k = self.task
            raise ScenarioError(
                f"the task lasts {self.duration:.6g} s (task.laps = {k.laps} x task.lap_period = {k.lap_period} s + "
                f"task.ramp_time = {k.ramp_time} s): {n} samples every {dt} s, more than the {MAX_SAMPLES:.0e} a run "
                "can hold")
        return np.arange(n + 1) * dt

    def sample(self, times) -> dict[str, np.ndarray]:
        """The reference at each time, as arrays keyed by SAMPLE_KEYS."""
        out = self._stacked(np.asarray(times, float).reshape(-1))
        return {key: out[key] for key in SAMPLE_KEYS}

    def samples_every(self, dt: float | None = None) -> list[ReferenceSample]:
        """The samples at sample_times(dt), computed once per dt and kept (what validation checks
        and the source tables are the same samples)."""
        dt = self.scenario.plant.time_step if dt is None else float(dt)
        if dt not in self._samples_every:
            self._samples_every[dt] = [self.at(t) for t in self.sample_times(dt)]
        return self._samples_every[dt]


def phased_at(ref: TaskReference, t: float) -> ReferenceSample:
    """`ref.at` of a phased task (phases.py): the approach before the tracking, the tracking
    shifted by it, then the force released at rest and the lift-off."""
    plan = ref.plan
    start, end = phase_ends(ref)
    if t < plan.t_touch:
        s = off_surface_at(ref, t, start, approach_elevation(t, ref.task))
        return dataclasses.replace(s, lambda_d=plan.touchdown_force)
    if t <= plan.t_track_end or plan.lift == 0:
        s = ref._tracking_at(t - plan.t_touch)
        return dataclasses.replace(s, t=t, lambda_d=from_touchdown(ref, t - plan.t_touch, s.lambda_d))
    if t < plan.t_lift:  # the force released, at rest at the path's end
        lam = end.lambda_d * (1.0 - float(smoothstep((t - plan.t_track_end) / plan.release)[0]))
        return dataclasses.replace(end, t=t, lambda_d=lam)
    return off_surface_at(ref, t, end, [float(x) for x in elevation(t, plan.t_lift, plan.lift, plan.retract_height,
                                                                      True)])


def phase_ends(ref: TaskReference) -> tuple[ReferenceSample, ReferenceSample]:
    """The tracking's first and last samples, which the approach and the lift-off start from
    (computed once per reference)."""
    if getattr(ref, "_phase_ends", None) is None:
        ref._phase_ends = (ref._tracking_at(0.0), ref._tracking_at(ref.plan.tracking))
    return ref._phase_ends


def from_touchdown(ref: TaskReference, tau, lambda_d):
    """lambda_d of the tracking at its time tau, ramped from the touchdown force: during the
    force ramp it does not fall below task.touchdown_force, the force the guard holds."""
    floor = np.where(np.asarray(tau) < ref.task.force_ramp_time, ref.plan.touchdown_force, 0.0)
    out = np.maximum(lambda_d, floor)
    return float(out) if np.ndim(out) == 0 else out


def off_surface_at(ref: TaskReference, t: float, on: ReferenceSample, height) -> ReferenceSample:
    """The sample at t of an approach or lift-off: D moved from on's point along the surface
    normal there by height = (e, e_dot, e_ddot), the tool's pitch and roll held, no force."""
    e, e_dot, e_ddot = height
    g = ref.surface.gradient(on.p_D_d)
    n = g / np.linalg.norm(g)  # the normal at D's foot (the same along the normal, for these surfaces)
    D = (on.p_D_d + e * n, e_dot * n, e_ddot * n)
    try:
        q, qdot, qddot = ref.kinematics.task_motion(*D, (on.gamma_d, 0.0, 0.0), (on.q_d[4], 0.0, 0.0))
    except ValueError as err:
        phase = "lift-off" if t > ref.plan.t_touch else "approach"
        raise ScenarioError(f"reference at t = {t:.3f} s ({phase}, {e * 1e3:.1f} mm above the surface): {err}") from None
    return dataclasses.replace(on, t=t, q_d=q, qdot_d=qdot, qddot_d=qddot, lambda_d=0.0, p_D_d=D[0], elevation=e)


def phased_samples_at_once(ref: TaskReference, times) -> dict[str, np.ndarray] | None:
    """`samples_at_once` of a phased task: the tracking at once, the approach, the release and
    the lift-off (a few thousand samples) one by one."""
    times = np.asarray(times, float)
    plan = ref.plan
    on = (times >= plan.t_touch) & ((times <= plan.t_track_end) | (plan.lift == 0))
    tracking = samples_at_once(ref, times[on] - plan.t_touch)
    if tracking is None:
        return None
    tracking["t"] = times[on]
    tracking["lambda_d"] = from_touchdown(ref, times[on] - plan.t_touch, tracking["lambda_d"])
    start, end = phase_ends(ref)
    approach, release, lift = times < plan.t_touch, ~on & (times >= plan.t_touch) & (times < plan.t_lift), \
        ~on & (times >= plan.t_lift)
    parts = [(on, tracking),
             (approach, off_surface_many(ref, times[approach], start, approach_elevation(times[approach], ref.task),
                                         plan.touchdown_force)),
             (lift, off_surface_many(ref, times[lift], end, elevation(times[lift], plan.t_lift, plan.lift,
                                                                      plan.retract_height, True), 0.0))]
    if release.any():  # at rest at the path's end, the force ramped down: few samples, one by one
        parts.append((release, stack_samples([ref.at(t) for t in times[release]]) | {
            "out_of_plane": np.full(release.sum(), end.out_of_plane)}))
    out = {}
    for key, value in tracking.items():
        full = np.empty((len(times),) + value.shape[1:])
        for where, part in parts:
            if where.any():
                full[where] = part[key]
        out[key] = full
    return out


def off_surface_many(ref: TaskReference, times, on: ReferenceSample, height, lambda_d: float) -> dict:
    """`off_surface_at` over times at once (the task map on arrays): D moved from on's point along
    the surface normal by height = (e, e_dot, e_ddot) arrays, the pitch and roll held."""
    k = len(times)
    if not k:
        return {}
    e, e_dot, e_ddot = (np.asarray(x, float).reshape(k) for x in height)
    g = ref.surface.gradient(on.p_D_d)
    n = g / np.linalg.norm(g)
    D = (on.p_D_d + e[:, None] * n, e_dot[:, None] * n, e_ddot[:, None] * n)
    hold = lambda v: (np.full(k, v), np.zeros(k), np.zeros(k))  # noqa: E731 (a held angle's triple)
    motion = ref.kinematics.task.task_motion_many(*D, hold(on.gamma_d), hold(on.q_d[4]))
    if motion is None:  # a point out of reach: `off_surface_at` names it
        for t, x in zip(times, zip(e, e_dot, e_ddot)):
            off_surface_at(ref, t, on, x)
    q, qdot, qddot = motion
    rows = lambda v: np.repeat(np.asarray(v, float)[None], k, axis=0)  # noqa: E731
    return {"t": np.asarray(times, float), "psi": np.full(k, on.psi), "p_d": rows(on.p_d), "q_d": q, "qdot_d": qdot,
            "qddot_d": qddot, "theta1d": q[:, THETA1_INDEX], "theta1d_dot": qdot[:, THETA1_INDEX],
            "theta1d_ddot": qddot[:, THETA1_INDEX], "lambda_d": np.full(k, lambda_d), "p_D_d": D[0],
            "gamma_d": np.full(k, on.gamma_d), "out_of_plane": np.full(k, on.out_of_plane), "elevation": e}


def samples_at_once(ref: TaskReference, times) -> dict[str, np.ndarray] | None:
    """`ref.at` over all times at once, on arrays: the path, its map onto the surface, the
    normal's rates, the pitch and the roll, then the closed-form task motion
    (`TaskIK.task_motion_many`; on a level plane with the tool "normal", the tool-down one).
    A time whose point `at` would refuse (off the chart, on the base's axis, out of reach) is
    handed to `at`, which raises with its message; None if `at` takes every time (a point at
    the reach's very edge, rounding), and the samples are then taken one by one."""
    t = np.asarray(times, float)
    psi, psi_dot, psi_ddot = path_angle(t, ref.task)
    c, dc, ddc = ref.curve.at_many(psi)
    uv_dot = dc * psi_dot[:, None]
    uv_ddot = ddc * psi_dot[:, None] ** 2 + dc * psi_ddot[:, None]
    q5 = ref.roll(psi, psi_dot, psi_ddot)
    bad, D, gamma, out_of_plane, motion = _joints_many(ref, c, uv_dot, uv_ddot, q5)
    if motion is None:  # the first time `at` refuses names it
        for k in np.flatnonzero(bad) if bad.any() else range(len(t)):
            ref.at(t[k])
        return None  # `at` took every time (a point at the reach's very edge): one by one
    q, qdot, qddot = motion
    return {"t": t, "psi": psi, "p_d": c, "q_d": q, "qdot_d": qdot, "qddot_d": qddot,
            "theta1d": q[:, THETA1_INDEX], "theta1d_dot": qdot[:, THETA1_INDEX],
            "theta1d_ddot": qddot[:, THETA1_INDEX], "lambda_d": ref.force_profile.at_many(t), "p_D_d": D[0],
            "gamma_d": gamma, "out_of_plane": out_of_plane, "elevation": np.zeros(len(t))}


def _joints_many(ref: TaskReference, uv, uv_dot, uv_ddot, q5):
    """(bad, D, gamma, out_of_plane, (q, qdot, qddot)) at the path points uv (k x 2) with their
    rates and the roll q5: point D's motion, the tool's pitch and the task motion. The motion is
    None where the arrays cannot take every point: off the surface's chart, on the base's axis
    (flagged in bad), or out of reach."""
    n = len(uv)
    bad = np.zeros(n, bool)
    surface_motion = ref.surface.motion_many(uv, uv_dot, uv_ddot)
    if surface_motion is None:
        return bad, None, None, None, None
    p, p_dot, p_ddot = surface_motion
    tool_down = ref.task.tool == "normal" and ref._down_on_a_level_plane
    if tool_down:  # the normal constant, D on the plane offset by rho (the paper's table)
        D = (p + ref.rho * ref.surface.n, p_dot, p_ddot)
    else:
        nrm = ref.surface.normal_rates_many(p, p_dot, p_ddot)
        D = tuple(x + ref.rho * dn for x, dn in zip((p, p_dot, p_ddot), nrm))
    bad = np.hypot(D[0][:, 0], D[0][:, 1]) < 1e-6
    if bad.any():
        return bad, D, None, None, None
    task = ref.kinematics.task
    if tool_down:
        motion = task.tool_down_motion_many(D[0][:, :2], D[1][:, :2], D[2][:, :2], *q5)
        return bad, D, np.full(n, -math.pi / 2), np.zeros(n), motion
    if ref.task.tool == "normal":
        *pitch, out_of_plane = tool_pitch_rates_many(*(-x for x in nrm), *base_angle_rates(*D))
    else:
        pitch, out_of_plane = (np.full(n, math.radians(ref.task.tool_pitch)), np.zeros(n), np.zeros(n)), np.zeros(n)
    return bad, D, pitch[0], out_of_plane, task.task_motion_many(*D, tuple(pitch), q5)


def stack_samples(samples: list[ReferenceSample]) -> dict[str, np.ndarray]:
    return {key: np.array([getattr(s, key) for s in samples]) for key in SAMPLE_KEYS}


# --- validation ----------------------------------------------------------------------------------


def _where(s: ReferenceSample, surface) -> str:
    if surface.kind == "table":
        return f"reference at t = {s.t:.3f} s, tip point (x, y) = ({s.p_d[0]:.4f}, {s.p_d[1]:.4f}) m"
    p = s.p_D_d
    return (f"reference at t = {s.t:.3f} s, path point (u, v) = ({s.p_d[0]:.4f}, {s.p_d[1]:.4f}) m on the "
            f"{surface.kind}, D at (x, y, z) = ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m")


def _check_sample(s: ReferenceSample, ref: TaskReference, lower, upper, vmax) -> None:
    scenario, kin = ref.scenario, ref.kinematics
    where = _where(s, ref.surface)
    if ref.surface.off_body_many(np.asarray(s.p_d, float).reshape(1, 2))[0]:
        raise ScenarioError(f"{where}: {ref.surface.off_body_reason()}")
    for name in ("q_d", "qdot_d", "qddot_d"):
        if not np.all(np.isfinite(getattr(s, name))):
            raise ScenarioError(f"{where}: the desired joints are not finite ({name}): the task is singular there")
    e = kin.evaluate(s.q_d)
    if abs(e.h - s.elevation) > 1e-9:
        raise ScenarioError(f"{where}: the IK misses the surface by h = {e.h - s.elevation:.3g} m (is the URDF the "
                            "SPEC's DH arm?)")
    tol = scenario.task.pitch_plane_tolerance
    angle = math.degrees(math.asin(min(1.0, abs(s.out_of_plane))))
    if angle > tol:
        raise ScenarioError(
            f"{where}: the surface normal leaves the arm's pitch plane (the vertical plane through the "
            f"base axis and the tip) by {angle:.2f} deg, more than task.pitch_plane_tolerance = {tol} deg: "
            "the 5-axis arm cannot hold its tool normal there; use task.tool 'fixed_pitch' with a ball tip"
        )
    if abs(e.dh_dq2) < MIN_DH_DQ2:
        raise ScenarioError(
            f"{where}: the constraint is singular for the dependent shoulder joint: |dh/dq2| = "
            f"{abs(e.dh_dq2):.4f} m is below {MIN_DH_DQ2} m (the shoulder barely moves the tip along the normal)"
        )
    for i, name in enumerate(JOINT_NAMES):
        q = s.q_d[i]
        if not lower[i] <= q <= upper[i]:
            raise ScenarioError(
                f"{where}: joint '{name}' q = {q:.4f} rad ({math.degrees(q):.1f} deg) is beyond its "
                f"URDF range [{lower[i]:.4f}, {upper[i]:.4f}] rad "
                f"([{math.degrees(lower[i]):.0f}, {math.degrees(upper[i]):.0f}] deg)"
            )
    for i, name in enumerate(JOINT_NAMES):
        v = abs(s.qdot_d[i])
        if v > vmax[i] * (1 + 1e-12):
            k = scenario.task
            raise ScenarioError(
                f"{where}: joint '{name}' speed {v:.4f} rad/s ({math.degrees(v):.1f} deg/s) exceeds its "
                f"datasheet speed {vmax[i]:.4f} rad/s ({math.degrees(vmax[i]):.0f} deg/s, the URDF "
                f"velocity limit); the path is too fast (task.path = {k.path}, task.lap_period = "
                f"{ref.task.lap_period} s, task.roll_amplitude = {k.roll_amplitude} rad)"
            )


def validate_reference(
    scenario, dt: float | None = None, reference: TaskReference | None = None
) -> dict[str, np.ndarray]:
    """Samples the reference every dt (default the plant step) over its whole duration and
    refuses it (ScenarioError, a ValueError) at the first time whose point is out of reach or
    off the table, or whose joint is beyond its URDF range or faster than its URDF velocity
    limit, naming the time, the point and the limit. Returns the samples (SAMPLE_KEYS)."""
    ref = reference or TaskReference(scenario)
    kin = ref.kinematics
    plant = kin.plant
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    vmax = plant.GetVelocityUpperLimits()
    stacked = ref.stacked_every(dt)  # kept: the source's table is the same samples
    # Every check at once over the samples; the first sample that may fail is then checked
    # alone, which names the time, the point and the limit.
    for k in np.flatnonzero(_suspect_samples(stacked, ref, lower, upper, vmax)):
        _check_sample(ref.at(stacked["t"][k]), ref, lower, upper, vmax)
    return {key: stacked[key] for key in SAMPLE_KEYS}


def _suspect_samples(stacked, ref: TaskReference, lower, upper, vmax) -> np.ndarray:
    """A flag per sample: True where `_check_sample` may refuse it (never False where it would)."""
    scenario, kin = ref.scenario, ref.kinematics
    bad = ref.surface.off_body_many(stacked["p_d"]).copy()
    for name in ("q_d", "qdot_d", "qddot_d"):
        bad |= ~np.all(np.isfinite(stacked[name]), axis=1)
    sin_tol = math.sin(math.radians(min(90.0, scenario.task.pitch_plane_tolerance)))
    bad |= np.abs(stacked["out_of_plane"]) >= sin_tol * (1 - 1e-12)
    q, qdot = stacked["q_d"], stacked["qdot_d"]
    bad |= np.any((q < lower) | (q > upper), axis=1)
    bad |= np.any(np.abs(qdot) > vmax * (1 + 1e-12), axis=1)
    ok = np.flatnonzero(~bad)
    h, dh_dq2 = kin.h_and_dh_dq2_at(q[ok])
    bad[ok] = (np.abs(h - stacked["elevation"][ok]) > 1e-9) | (np.abs(dh_dq2) < MIN_DH_DQ2)
    return bad


def task_plan(scenario):
    """The scenario's phases in time (phases.Schedule), without sampling its reference."""
    timed = TaskReference.timed(scenario)
    return schedule(timed, reference_duration(timed))


def run_duration(scenario) -> float:
    """How long a run of the scenario's task lasts [s]: its tracking (reference_duration), with
    the approach, the release and the lift-off of a phased task (phases.py)."""
    return task_plan(scenario).end


def initial_state(scenario, reference: TaskReference | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0): at rest at the path's first point, the tool at its pitch, the tip just touching
    the surface (h = 0)."""
    q0 = (reference or TaskReference(scenario)).at(0.0).q_d
    return q0, np.zeros_like(q0)


def write_reference(scenario, path) -> Path:
    """Validates the reference and writes it, sampled at the plant step, to an .npz with the
    arrays of SAMPLE_KEYS (t, psi, p_d, q_d, qdot_d, qddot_d, theta1d, theta1d_dot, theta1d_ddot,
    lambda_d, p_D_d, gamma_d)."""
    samples = validate_reference(scenario)
    path = Path(path)
    np.savez(path, **samples)
    return path


# --- the source system ---------------------------------------------------------------------------




def pack(sample: ReferenceSample) -> np.ndarray:
    """One sample as the packed vector of REFERENCE."""
    return REFERENCE.pack(**{name: getattr(sample, name) for name in REFERENCE.names})


class ReferenceSource(LeafSystem):
    """The reference as a Drake source, a function of time only (no input).

    Output `samples` (28, the layout REFERENCE): theta1d, theta1d_dot, theta1d_ddot (4),
           lambda_d (1), q_d, qdot_d, qddot_d (5); what the controller and the logger read.
    Outputs `theta1d`, ..., `qddot_d`: the same signals one by one (slices of `samples`,
           computed only when something reads them).
    Add it as `builder.AddNamedSystem("reference", ReferenceSource(scenario, period=h))`.

    period = 0: the outputs are the reference at the context's time.
    period = h > 0 (the plant step; what the diagram uses): the reference is sampled as the
    discrete plant is. The outputs hold the sample of t = k h: k = 0 at the start, and the update
    at t_k = k h sets k + 1. Over [t_k, t_k+1), while the plant's state is already the one of
    t_k+1 (its update at t_k produced it), the controller thus sees the reference of t_k+1 beside
    it, and at the plant's update at t_k+1 the reference of t_k+1 too. Over a step the outputs do
    not change, so what depends on them (the controller's signals) is computed once per step, not
    at every integrator stage. With lead = 0 (the hardware mode, where the controller's inputs are
    held samples of t_k) the update at t_k puts the reference of t_k itself. The samples k h over
    the task are computed once, when the system is built, and looked up; `samples` is then a
    state output port, and the whole source costs one small update per plant step.
    """

    def __init__(self, scenario, reference: TaskReference | None = None, period: float = 0.0, lead: int = 1):
        super().__init__()
        self._reference = reference or TaskReference(scenario)
        self.period = float(period)
        self.lead = int(lead)
        if not (math.isfinite(self.period) and self.period >= 0):
            raise ValueError(f"period = {period!r} is out of range: allowed a number >= 0")
        if self.period > 0:
            stacked = self._reference.stacked_every(self.period)
            n = len(stacked["t"])
            self._table = np.hstack([np.asarray(stacked[name], float).reshape(n, -1) for name in REFERENCE.names])
            self._table.flags.writeable = False
            self._k = self.DeclareDiscreteState(1)  # k, the sample on the output
            self._samples_state = self.DeclareDiscreteState(self._table[0])
            self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._Advance)
            source = {self.discrete_state_ticket(self._samples_state)}
        else:
            self._table = None
            source = {self.time_ticket()}
        for name, size in REFERENCE:  # the named signals, then the packed one (the ports' order)
            self.DeclareVectorOutputPort(name=name, size=size, calc=self._slice_of_samples(REFERENCE[name]),
                                         prerequisites_of_calc=source)
        if self.period > 0:
            self._samples = self.DeclareStateOutputPort("samples", self._samples_state)
        else:
            self._samples = self.DeclareVectorOutputPort(name="samples", size=REFERENCE.size, calc=self._CalcSamples,
                                                         prerequisites_of_calc=source)

    @property
    def reference(self) -> TaskReference:
        return self._reference

    def sample(self, k: int) -> np.ndarray:
        """The packed sample of t = k h (at rest past the task's end)."""
        if 0 <= k < len(self._table):
            return self._table[k]
        return pack(self._reference.at(k * self.period))

    def sample_time(self, context) -> float:
        """The time of the sample on the outputs (context: this source's own, or the root
        context of a diagram that holds it)."""
        try:
            self.ValidateContext(context)
        except RuntimeError:
            context = self.GetMyContextFromRoot(context)
        if self.period > 0:
            return context.get_discrete_state(self._k).GetAtIndex(0) * self.period
        return context.get_time()

    def _Advance(self, context, discrete_state):
        k = round(context.get_time() / self.period) + self.lead
        discrete_state.set_value(self._k, np.array([float(k)]))
        discrete_state.set_value(self._samples_state, self.sample(k))

    def _CalcSamples(self, context, output: BasicVector):
        output.SetFromVector(pack(self._reference.at(context.get_time())))

    def _slice_of_samples(self, entries: slice):
        def calc(context, output: BasicVector):
            output.SetFromVector(self._samples.Eval(context)[entries])

        return calc
