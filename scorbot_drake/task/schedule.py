"""The phases of the whole task in time: an approach in free space, a guarded touchdown, the
tracking, a lift-off (SPEC section 6 is the tracking; the phases come before and after it).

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
[t_track_end, t_lift), the lift over [t_lift, t_end]. `elevation` and `approach_elevation` give
point D's height above the surface in the approach and the lift-off (phased.py samples them);
the contact mode and the free-space law of these phases are control/mode_switch.py's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.checks import nonneg, positive
from .ramps import smoothstep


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
