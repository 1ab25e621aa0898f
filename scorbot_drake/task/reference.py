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
- The path c(psi) in the surface's (u, v) (curves.py: circle, figure_eight, oscillation;
  polyline.py), mapped onto the surface by its chart p(u, v) with the chain rule
  (scorbot_drake/model/surfaces/). The paper's circle: p_d = centre + radius (cos psi, sin psi) on
  the table, whose (u, v) are (x, y). Point D is that point, or, for a ball tip, the ball's
  centre rho along the normal from it.
- The tool's pitch gamma = q2 + q3 + q4: "normal" points the tool's axis along -n (n the
  surface normal at the point) as far as the arm's pitch plane allows, gamma = atan2(a_z, a_r)
  of a = -n in the plane's (e_r, e_z), with its rates by differentiating that (n is affine in p
  on every surface; tool_angles.py); "fixed_pitch" holds tool_pitch.
- Roll q5d = roll_offset + roll_amplitude sin(roll_cycles psi); lambda_d from the force profile.
- Desired joints: analytic, not a spline. q_d is the closed-form IK of (p_D, gamma, q5d);
  qdot_d and qddot_d are its exact derivatives through the task map's Jacobian and bias
  acceleration (`ConstraintKinematics.task_motion`); tests/test_reference.py holds them to
  finite differences and |h(q_d)| to 1e-12.
- theta1d = q_d[[0, 2, 3, 4]] (and its rates): the reduced coordinates of SPEC section 3. Since
  J_h qdot_d = 0, qdot_d = L theta1d_dot (P-7) and qddot_d = L theta1d_ddot + Ldot theta1d_dot (P-8).

All of it is evaluated on arrays, at many times at once (tracking.py; a phased task's approach,
release and lift-off: phased.py); `TaskReference.at` is that at one time. The checks made before
a run are in validation.py, the Drake source of the samples in reference_source.py.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from ..common.arm import THETA1_INDEX
from ..common.checks import ScenarioError
from ..model.kinematics import ConstraintKinematics
from ..model.surfaces.base import surface_from_config
from .config import (
    TaskConfig,
    check_task_timing,
    make_curve,
    make_force_profile,
    reference_duration,
    timed_task,
)
from .phased import phased_samples, tracking_ends
from .schedule import schedule
from .tracking import tracking_samples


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
    lift-off (phased.py)."""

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
        """The phases in time (approach, tracking, release, lift; schedule.py)."""
        self.duration = self.plan.end
        self.kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)
        self.surface = surface_from_config(scenario)
        """The contact surface the path is written on (D runs on it, or rho off it for a ball)."""
        self.rho = scenario.tip.rho
        self._stacked_every: dict[float, dict[str, np.ndarray]] = {}
        plane = self.kinematics.plane_normal
        self.down_on_a_level_plane = plane is not None and plane[2] == 1.0
        """D on a level plane (the paper's table): the tool "normal" points down, its pitch
        -pi/2 (`TaskIK.tool_down_motion_many`)."""

    @staticmethod
    def timed(scenario) -> TaskConfig:
        """scenario.task with its effective lap_period (a polyline's length / speed)."""
        return timed_task(scenario.task, make_curve(scenario.task))

    def roll(self, psi, psi_dot, psi_ddot):
        """(q5d, its rate and second rate): roll_offset + roll_amplitude sin(roll_cycles psi)."""
        k = self.task
        A, n = k.roll_amplitude, k.roll_cycles
        s, c = np.sin(n * psi), np.cos(n * psi)  # psi a number or an array
        return (k.roll_offset + A * s, A * n * c * psi_dot, -A * n * n * s * psi_dot**2 + A * n * c * psi_ddot)

    def at(self, t: float) -> ReferenceSample:
        """The reference at t (held at rest before 0 and after the duration); with phases, the
        approach before the tracking and the release and lift-off after it (phased.py): the
        evaluation at many times (`_samples_at_once`) at this one."""
        return _first_sample(self._samples_at_once(np.array([float(t)])))

    @functools.cached_property
    def phase_ends(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The tracking's first and last samples (one row each), which a phased task's approach
        and lift-off start from (computed once per reference)."""
        return tracking_ends(self)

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
        """The samples at all times at once, on arrays (tracking.py; with phases, phased.py), as
        arrays keyed by the fields of ReferenceSample; None where the arrays cannot take every
        time (a point at the reach's very edge, by rounding), which are then taken one by one.
        A time the task refuses raises, naming it."""
        return tracking_samples(self, times) if not self.plan.phased else phased_samples(self, times)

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


def _first_sample(rows: dict[str, np.ndarray]) -> ReferenceSample:
    """The first row of the samples as arrays (`TaskReference._samples_at_once`), a ReferenceSample."""
    return ReferenceSample(**{f.name: rows[f.name][0] if rows[f.name].ndim > 1 else float(rows[f.name][0])
                              for f in fields(ReferenceSample)})


def stack_samples(samples: list[ReferenceSample]) -> dict[str, np.ndarray]:
    return {key: np.array([getattr(s, key) for s in samples]) for key in SAMPLE_KEYS}


def task_plan(scenario):
    """The scenario's phases in time (schedule.Schedule), without sampling its reference."""
    timed = TaskReference.timed(scenario)
    return schedule(timed, reference_duration(timed))


def run_duration(scenario) -> float:
    """How long a run of the scenario's task lasts [s]: its tracking (reference_duration), with
    the approach, the release and the lift-off of a phased task (schedule.py)."""
    return task_plan(scenario).end


def initial_state(scenario, reference: TaskReference | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0): at rest at the path's first point, the tool at its pitch, the tip just touching
    the surface (h = 0)."""
    q0 = (reference or TaskReference(scenario)).at(0.0).q_d
    return q0, np.zeros_like(q0)
