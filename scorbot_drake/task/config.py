"""The task's configuration and its timing laws (SPEC section 6; the paper's Section 4).

`TaskConfig` is `scenario.task`: the path (a tagged config of scorbot_drake/task/paths.py, the
paper's `!Circle` by default), the force profile (force_profiles.py, `!RampHold` by default), the
laps and their timing, the tool's pitch mode, the roll, and the phases before and after the
tracking (schedule.py).

- Path speed profile sigma(t): the quintic smoothstep s(u) = 10u^3 - 15u^4 + 6u^5 (C2) rises
  from 0 to 1 over [0, ramp_time], holds 1, falls over the last ramp_time:
  sigma(t) = s(clip(t / T_r)) - s(clip((t - T + T_r) / T_r)).
- Phase psi_dot = omega sigma, omega = 2 pi / lap_period. Since the smoothstep's integral over
  its ramp is T_r / 2, psi(T) = omega (T - T_r), and psi ends exactly at 2 pi laps when
  T = laps * lap_period + ramp_time (`reference_duration`; the paper task lasts 21 s). A path may
  set its own lap_period (a polyline's length / speed: `timed_task`).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import field

import numpy as np

from ..common.checks import (
    ScenarioError,
    between,
    check_finite,
    config,
    one_of,
    positive,
)
from .force_profiles import FORCE_PROFILES, RampHold
from .paths import PATHS, Circle
from .ramps import clip01, smoothstep

PathConfig = typing.Union[tuple(PATHS)]
ForceProfileConfig = typing.Union[tuple(FORCE_PROFILES)]
TOOL_MODES = ("normal", "fixed_pitch")


@config
class TaskConfig:
    """The reference task: a closed path in the surface's (u, v) coordinates traversed `laps`
    times, the tool's orientation, the roll and a force profile."""

    path: PathConfig = field(default_factory=Circle)
    """`!Circle` (the paper's), `!FigureEight`, `!Oscillation`, `!Polyline` (scorbot_drake/task/paths.py)."""
    force_profile: ForceProfileConfig = field(default_factory=RampHold)
    """`!RampHold` (the paper's), `!Steps`, `!Sinusoid` (scorbot_drake/task/force_profiles.py)."""
    laps: float = 2.0
    lap_period: float = 10.0
    """2 pi / omega [s]: the time of one lap at full path speed."""
    ramp_time: float = 1.0
    """Rise (and fall) time of the quintic path-speed profile [s]."""
    tool: str = "normal"
    """The tool's axis: "normal" to the surface (in the arm's pitch plane; the flat pad), or
    "fixed_pitch" at tool_pitch (a ball tip)."""
    tool_pitch: float = -90.0
    """fixed_pitch: q2 + q3 + q4 in degrees (-90 points the tool straight down)."""
    pitch_plane_tolerance: float = 2.0
    """tool "normal": the largest angle [deg] by which the surface normal may leave the arm's
    pitch plane (the vertical plane through the base axis and the tip) before the task is refused."""
    roll_amplitude: float = 0.5
    """q5d = roll_offset + roll_amplitude sin(roll_cycles psi) [rad]."""
    roll_offset: float = 0.0
    """[rad]"""
    roll_cycles: float = 1.0
    """Roll cycles per lap."""
    approach_height: float = 0.0
    """[m] start this far above the path's first point along the surface normal, in free space,
    and come down (scorbot_drake/task/schedule.py); 0: start in contact (the paper's task)."""
    approach_hold: float = 0.0
    """[s] the arm held at the approach height this long before it comes down, its compensator
    learning to hold it in free space (a learning hold; schedule.py)."""
    approach_speed: float = 0.01
    """[m/s] the mean speed of the approach and of the lift-off (a quintic from rest to rest)."""
    touchdown_force: float = 1.0
    """[N] the normal force above which the tool counts as touching down (the guard)."""
    retract_height: float = 0.0
    """[m] after the laps, lambda_d ramped down, then a lift-off along the normal to this height;
    0: the task ends in contact."""

    @property
    def force_ramp_time(self) -> float:
        """The force profile's ramp time [s] (the former key task.force_ramp_time)."""
        return self.force_profile.ramp_time

    def check(self, key: str = "task") -> None:
        positive(self.laps, f"{key}.laps")
        positive(self.lap_period, f"{key}.lap_period")
        positive(self.ramp_time, f"{key}.ramp_time")
        one_of(self.tool, f"{key}.tool", TOOL_MODES)
        between(self.tool_pitch, f"{key}.tool_pitch", -180, 180, "deg")
        between(self.pitch_plane_tolerance, f"{key}.pitch_plane_tolerance", 0, 45, "deg")
        for name in ("roll_amplitude", "roll_offset", "roll_cycles"):
            check_finite(getattr(self, name), f"{key}.{name}")
        curve = self.path.build(f"{key}.path")
        self.force_profile.build(f"{key}.force_profile")
        check_task_timing(timed_task(self, curve))
        from .schedule import check_task_phases

        check_task_phases(self, key)


def timed_task(task: TaskConfig, curve=None) -> TaskConfig:
    """task with the lap_period its path sets (a polyline's length / speed), else as it is."""
    curve = curve if curve is not None else task.path.build()
    lap_period = task.path.lap_period(task.lap_period, curve)
    return task if lap_period == task.lap_period else dataclasses.replace(task, lap_period=lap_period)


def _smoothstep_integral(u: float) -> float:
    """int_0^u s = 2.5u^4 - 3u^5 + u^6 on u clipped to [0, 1] (1/2 at u = 1), s = `smoothstep`."""
    u = clip01(u)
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
    t0 = np.maximum(t, 0.0)
    integral = (
        Tr * _smoothstep_integral(t0 / Tr)
        + np.maximum(t0 - Tr, 0.0)
        - Tr * _smoothstep_integral((t0 - T + Tr) / Tr)
        - np.maximum(t0 - T, 0.0)
    )
    return w * integral, w * sigma, w * sigma_dot


def desired_force(t: float, task: TaskConfig) -> float:
    """lambda_d(t) of the task's force profile (the paper's: the quintic ramp from 0 to 10 N over
    [0, 1] s, then constant)."""
    return task.force_profile.build().at(t)[0]


def make_curve(task: TaskConfig):
    """The task's path c(psi) in the surface's (u, v)."""
    return task.path.build("task.path")


def make_force_profile(task: TaskConfig):
    """lambda_d(t) of the task's force profile."""
    return task.force_profile.build("task.force_profile")
