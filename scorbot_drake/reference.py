"""The reference task (SPEC section 6; the paper's Section 4): a circle on the table, the tool
pointing down, a roll sinusoid and a force ramp. Numbers come from `scenario.task`.

- Path speed profile sigma(t): the quintic smoothstep s(u) = 10u^3 - 15u^4 + 6u^5 (C2) rises
  from 0 to 1 over [0, ramp_time], holds 1, falls over the last ramp_time:
  sigma(t) = s(clip(t / T_r)) - s(clip((t - T + T_r) / T_r)).
- Path angle psi_dot = omega sigma, omega = 2 pi / lap_period. Since the smoothstep's integral
  over its ramp is T_r / 2, psi(T) = omega (T - T_r), and psi ends exactly at 2 pi laps when
  T = laps * lap_period + ramp_time (`reference_duration`; the paper task lasts 21 s).
- Tip point p_d = centre + radius (cos psi, sin psi), counter-clockwise from centre + (radius, 0);
  roll q5d = roll_amplitude sin(psi); lambda_d = force s(clip(t / force_ramp_time)).
- Desired joints: analytic, not a spline. q_d is the closed-form tool-down IK of p_d and q5d;
  qdot_d and qddot_d are its exact derivatives by the chain rule through the task map's Drake
  Jacobian and bias acceleration (`ConstraintKinematics.tool_down_rates`). Measured against
  central finite differences (step 1e-5 s, 421 times over the paper task): qdot_d within
  1.2e-10 rad/s, qddot_d within 2.3e-10 rad/s^2 (the finite differences' own error), and
  |h(q_d)| <= 1e-16 m along the path; tests/test_reference.py pins them to 1e-9, 1e-8, 1e-12. One `at(t)` costs
  about 50 us; validating the paper task's 21001 samples at 1 ms takes 1.6 s.
- theta1d = q_d[[0, 2, 3, 4]] (and its rates): the reduced coordinates of SPEC section 3. Since
  J_h qdot_d = 0, qdot_d = L theta1d_dot (P-7) and qddot_d = L theta1d_ddot + Ldot theta1d_dot (P-8).

`validate_reference` refuses, before any simulation, a path point out of reach or off the table,
a joint beyond its URDF range, or a joint faster than its datasheet speed (URDF velocity limit),
naming the time, the point and the limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem

from .kinematics import THETA1_INDEX, ConstraintKinematics
from .packing import export_split
from .scenario import Scenario, ScenarioError, TaskConfig
from .world import JOINT_NAMES

# --- timing laws ---------------------------------------------------------------------------------


def smoothstep(u: float) -> tuple[float, float, float]:
    """The quintic smoothstep s(u) = 10u^3 - 15u^4 + 6u^5 on u clipped to [0, 1], with s', s''."""
    u = min(max(u, 0.0), 1.0)
    s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u**2 * (1.0 - u) ** 2
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return s, ds, dds


def _smoothstep_integral(u: float) -> float:
    """int_0^u s = 2.5u^4 - 3u^5 + u^6 on u clipped to [0, 1] (1/2 at u = 1)."""
    u = min(max(u, 0.0), 1.0)
    return u**4 * (2.5 + u * (-3.0 + u))


def check_task_timing(task: TaskConfig) -> None:
    """The rise and fall of sigma must not overlap: laps * lap_period >= ramp_time."""
    if task.laps * task.lap_period < task.ramp_time:
        raise ScenarioError(
            f"task.laps * task.lap_period = {task.laps * task.lap_period} s is shorter than "
            f"task.ramp_time = {task.ramp_time} s: the speed ramps would overlap"
        )


def reference_duration(task: TaskConfig) -> float:
    """T = laps * lap_period + ramp_time [s]: psi(T) = omega (T - ramp_time) = 2 pi laps."""
    return task.laps * task.lap_period + task.ramp_time


def path_speed_profile(t: float, task: TaskConfig) -> tuple[float, float, float]:
    """sigma(t) and its first two time derivatives (0 before 0 and after T)."""
    T, Tr = reference_duration(task), task.ramp_time
    s1, d1, dd1 = smoothstep(t / Tr)
    s2, d2, dd2 = smoothstep((t - T + Tr) / Tr)
    return s1 - s2, (d1 - d2) / Tr, (dd1 - dd2) / Tr**2


def path_angle(t: float, task: TaskConfig) -> tuple[float, float, float]:
    """psi(t), psi_dot = omega sigma, psi_ddot = omega sigma_dot; psi in [0, 2 pi laps]."""
    T, Tr = reference_duration(task), task.ramp_time
    w = 2.0 * math.pi / task.lap_period
    sigma, sigma_dot, _ = path_speed_profile(t, task)
    t0 = max(t, 0.0)
    integral = (
        Tr * _smoothstep_integral(t0 / Tr)
        + max(t0 - Tr, 0.0)
        - Tr * _smoothstep_integral((t0 - T + Tr) / Tr)
        - max(t0 - T, 0.0)
    )
    return w * integral, w * sigma, w * sigma_dot


def desired_force(t: float, task: TaskConfig) -> float:
    """lambda_d(t): the quintic ramp from 0 to task.force over [0, force_ramp_time], then constant."""
    return task.force * smoothstep(t / task.force_ramp_time)[0]


# --- the desired trajectory ----------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceSample:
    """The reference at one time t."""

    t: float
    psi: float
    p_d: np.ndarray
    """Desired tip point (x, y) on the table [m]."""
    q_d: np.ndarray
    qdot_d: np.ndarray
    qddot_d: np.ndarray
    lambda_d: float

    @property
    def theta1d(self) -> np.ndarray:
        return self.q_d[THETA1_INDEX]

    @property
    def theta1d_dot(self) -> np.ndarray:
        return self.qdot_d[THETA1_INDEX]

    @property
    def theta1d_ddot(self) -> np.ndarray:
        return self.qddot_d[THETA1_INDEX]


SAMPLE_KEYS = ("t", "psi", "p_d", "q_d", "qdot_d", "qddot_d", "theta1d", "theta1d_dot", "theta1d_ddot", "lambda_d")


class TaskReference:
    """The desired path, roll, joints and force of scenario.task as functions of time."""

    def __init__(self, scenario: Scenario, kinematics: ConstraintKinematics | None = None):
        check_task_timing(scenario.task)
        self.scenario = scenario
        self.task = scenario.task
        self.duration = reference_duration(scenario.task)
        self.kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)

    def path(self, t: float):
        """(psi, p_d, p_dot, p_ddot, q5d, q5d_dot, q5d_ddot) at t."""
        k = self.task
        psi, psi_dot, psi_ddot = path_angle(t, k)
        c, s = math.cos(psi), math.sin(psi)
        r = k.radius
        p = np.array([k.center_xy[0] + r * c, k.center_xy[1] + r * s])
        p_dot = r * psi_dot * np.array([-s, c])
        p_ddot = r * psi_dot**2 * np.array([-c, -s]) + r * psi_ddot * np.array([-s, c])
        A = k.roll_amplitude
        q5 = A * s
        q5_dot = A * c * psi_dot
        q5_ddot = -A * s * psi_dot**2 + A * c * psi_ddot
        return psi, p, p_dot, p_ddot, q5, q5_dot, q5_ddot

    def at(self, t: float) -> ReferenceSample:
        """The reference at t (held at rest before 0 and after the duration)."""
        t = float(t)
        psi, p, p_dot, p_ddot, q5, q5_dot, q5_ddot = self.path(t)
        try:
            q, qdot, qddot = self.kinematics.tool_down_motion(p, p_dot, p_ddot, q5, q5_dot, q5_ddot)
        except ValueError as e:
            raise ScenarioError(f"reference at t = {t:.3f} s: {e}") from None
        return ReferenceSample(t, psi, p, q, qdot, qddot, desired_force(t, self.task))

    def sample_times(self, dt: float | None = None) -> np.ndarray:
        """0, dt, 2 dt, ... up to the first grid time >= the duration (dt: the plant step)."""
        dt = self.scenario.plant.time_step if dt is None else dt
        n = math.ceil(self.duration / dt - 1e-9)
        return np.arange(n + 1) * dt

    def sample(self, times) -> dict[str, np.ndarray]:
        """The reference at each time, as arrays keyed by SAMPLE_KEYS."""
        samples = [self.at(t) for t in times]
        return stack_samples(samples)


def stack_samples(samples: list[ReferenceSample]) -> dict[str, np.ndarray]:
    return {key: np.array([getattr(s, key) for s in samples]) for key in SAMPLE_KEYS}


# --- validation ----------------------------------------------------------------------------------


def _check_sample(s: ReferenceSample, scenario: Scenario, kin: ConstraintKinematics, lower, upper, vmax) -> None:
    where = f"reference at t = {s.t:.3f} s, tip point (x, y) = ({s.p_d[0]:.4f}, {s.p_d[1]:.4f}) m"
    tb = scenario.table
    half = np.asarray(tb.size_xy) / 2
    lo, hi = np.asarray(tb.center_xy) - half, np.asarray(tb.center_xy) + half
    if np.any(s.p_d < lo) or np.any(s.p_d > hi):
        raise ScenarioError(
            f"{where}: the point lies off the table top x in [{lo[0]:.3f}, {hi[0]:.3f}], "
            f"y in [{lo[1]:.3f}, {hi[1]:.3f}] m (table.center_xy, table.size_xy)"
        )
    h = kin.h(s.q_d)
    if abs(h) > 1e-9:
        raise ScenarioError(f"{where}: the IK misses the table by h = {h:.3g} m (is the URDF the SPEC's DH arm?)")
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
            raise ScenarioError(
                f"{where}: joint '{name}' speed {v:.4f} rad/s ({math.degrees(v):.1f} deg/s) exceeds its "
                f"datasheet speed {vmax[i]:.4f} rad/s ({math.degrees(vmax[i]):.0f} deg/s, the URDF "
                f"velocity limit); the path is too fast (task.lap_period = {scenario.task.lap_period} s, "
                f"task.radius = {scenario.task.radius} m, task.roll_amplitude = {scenario.task.roll_amplitude} rad)"
            )


def validate_reference(
    scenario: Scenario, dt: float | None = None, reference: TaskReference | None = None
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
    samples = []
    for t in ref.sample_times(dt):
        s = ref.at(t)
        _check_sample(s, scenario, kin, lower, upper, vmax)
        samples.append(s)
    return stack_samples(samples)


def initial_state(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0): at rest at the circle's first point, tool down, the tip just touching (h = 0)."""
    q0 = TaskReference(scenario).at(0.0).q_d
    return q0, np.zeros_like(q0)


def write_reference(scenario: Scenario, path) -> Path:
    """Validates the reference and writes it, sampled at the plant step, to an .npz with the
    arrays t, psi, p_d, q_d, qdot_d, qddot_d, theta1d, theta1d_dot, theta1d_ddot, lambda_d."""
    samples = validate_reference(scenario)
    path = Path(path)
    np.savez(path, **samples)
    return path


# --- the source system ---------------------------------------------------------------------------


REFERENCE_PORTS = (
    ("theta1d", 4),
    ("theta1d_dot", 4),
    ("theta1d_ddot", 4),
    ("lambda_d", 1),
    ("q_d", 5),
    ("qdot_d", 5),
    ("qddot_d", 5),
)
"""The reference's output ports, in the order of its packed output `samples` (28)."""
PACKED_SIZE = sum(size for _, size in REFERENCE_PORTS)


def pack(sample: ReferenceSample) -> np.ndarray:
    """One sample as the packed vector of REFERENCE_PORTS."""
    return np.concatenate([np.atleast_1d(getattr(sample, name)) for name, _ in REFERENCE_PORTS])


class ReferenceSignal(LeafSystem):
    """The reference's one Python system: its output `samples` (28, the order of
    REFERENCE_PORTS) is the reference at the context's time (period = 0) or, sampled
    (period = h > 0), a discrete state that one update per period rewrites (see ReferenceSource
    for the timing). Sampled, the port is a state output port: reading it costs no callback."""

    def __init__(self, reference: TaskReference, period: float = 0.0, lead: int = 1):
        super().__init__()
        self._reference = reference
        self.period = float(period)
        self.lead = int(lead)
        if not (math.isfinite(self.period) and self.period >= 0):
            raise ValueError(f"period = {period!r} is out of range: allowed a number >= 0")
        if self.period > 0:
            n = math.ceil(reference.duration / self.period - 1e-9) + 1
            self._table = np.array([pack(reference.at(k * self.period)) for k in range(n)])
            self._table.flags.writeable = False
            self._k = self.DeclareDiscreteState(1)  # k, the sample on the output
            self._samples = self.DeclareDiscreteState(self._table[0])
            self.DeclareStateOutputPort("samples", self._samples)
            self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._Advance)
        else:
            self._table = None
            self.DeclareVectorOutputPort(
                name="samples", size=PACKED_SIZE, calc=self._CalcSamples, prerequisites_of_calc={self.time_ticket()}
            )

    def sample(self, k: int) -> np.ndarray:
        """The packed sample of t = k h (at rest past the task's end)."""
        if 0 <= k < len(self._table):
            return self._table[k]
        return pack(self._reference.at(k * self.period))

    def sample_time(self, context) -> float:
        """The time of the sample on the output (this system's context)."""
        if self.period > 0:
            return context.get_discrete_state(self._k).GetAtIndex(0) * self.period
        return context.get_time()

    def _Advance(self, context, discrete_state):
        k = round(context.get_time() / self.period) + self.lead
        discrete_state.set_value(self._k, np.array([float(k)]))
        discrete_state.set_value(self._samples, self.sample(k))

    def _CalcSamples(self, context, output: BasicVector):
        output.SetFromVector(pack(self._reference.at(context.get_time())))


class ReferenceSource(Diagram):
    """The reference as a Drake source: outputs `theta1d`, `theta1d_dot`, `theta1d_ddot` (4),
    `lambda_d` (1), `q_d`, `qdot_d`, `qddot_d` (5), functions of time only (no input), and all of
    them packed in `samples` (28, the order of REFERENCE_PORTS; what the logger records).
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
    the task are computed once, when the system is built (the same values `validate_reference`
    checks), and looked up.

    Inside: one ReferenceSignal (`signal`) whose packed `samples` Drake's MatrixGains split into
    the named ports. Sampled, the whole source costs one Python callback per plant step, the
    update that writes the next row; the gains' outputs depend on their input alone, so nothing
    downstream is recomputed when only the time moves.
    """

    def __init__(self, scenario: Scenario, reference: TaskReference | None = None, period: float = 0.0, lead: int = 1):
        super().__init__()
        self._reference = reference or TaskReference(scenario)
        builder = DiagramBuilder()
        signal = builder.AddNamedSystem("signal", ReferenceSignal(self._reference, period, lead))
        export_split(builder, signal.get_output_port(), REFERENCE_PORTS)
        builder.ExportOutput(signal.get_output_port(), "samples")
        builder.BuildInto(self)
        self.signal = signal
        self.period, self.lead = signal.period, signal.lead

    @property
    def reference(self) -> TaskReference:
        return self._reference

    def sample(self, k: int) -> np.ndarray:
        """The packed sample of t = k h (at rest past the task's end)."""
        return self.signal.sample(k)

    def sample_time(self, context) -> float:
        """The time of the sample on the outputs (context: the root context of a diagram that
        holds this source, or this source's own)."""
        return self.signal.sample_time(self.signal.GetMyContextFromRoot(context))
