"""The task's paths as a scenario names them: `task.path: !Circle {...}` (SPEC section 6).

Each config class, by its YAML tag, builds its curve c(psi) in the surface's (u, v) (curves.py:
circle, figure-eight, oscillation; polyline.py: a polygon with rounded corners) and says the
lap period it runs at. `PATHS` lists them for the scenario's tagged union.
"""

from __future__ import annotations

import math
from dataclasses import field

from ..common.checks import ScenarioError, built, config
from .curves import CircleCurve, Curve, FigureEightCurve, OscillationCurve
from .polyline import PolylineCurve


class PathKind:
    """What every path's config has: a lap at the task's lap_period (a path may set its own)."""

    def lap_period(self, lap_period: float, curve: Curve) -> float:
        return lap_period


@config
class Circle(PathKind):
    """The paper's path: a circle of `radius` about `center`, counter-clockwise from angle 0."""

    center: list[float] = field(default_factory=lambda: [0.35, 0.0])
    """(u, v) [m]: (x, y) on the table."""
    radius: float = 0.05
    """[m]"""

    def build(self, key: str = "task.path") -> Curve:
        return built(key, self, lambda: CircleCurve(self.center, self.radius))


@config
class FigureEight(PathKind):
    """A 1:2 Lissajous through `center`, of `amplitude` (A_u, A_v)."""

    center: list[float] = field(default_factory=lambda: [0.35, 0.0])
    """(u, v) [m]"""
    amplitude: list[float] = field(default_factory=lambda: [0.04, 0.03])
    """(A_u, A_v) [m]"""

    def build(self, key: str = "task.path") -> Curve:
        return built(key, self, lambda: FigureEightCurve(self.center, self.amplitude))


@config
class Oscillation(PathKind):
    """Back and forth along `direction` through `center`, `amplitude` either side."""

    center: list[float] = field(default_factory=lambda: [0.35, 0.0])
    """(u, v) [m]"""
    direction: list[float] = field(default_factory=lambda: [1.0, 0.0])
    """(d_u, d_v), need not be unit."""
    amplitude: float = 0.04
    """[m]"""

    def build(self, key: str = "task.path") -> Curve:
        return built(key, self, lambda: OscillationCurve(self.center, self.direction, self.amplitude))


@config
class Polyline(PathKind):
    """A closed polygon through `waypoints` with G2-rounded corners, at constant speed."""

    waypoints: list[list[float]] = field(default_factory=list)
    """The corners (u, v) [m], at least 3; the path closes back to the first."""
    blend_radius: float = 0.01
    """The size of each corner's rounding [m]."""
    speed: float = 0.0
    """The path speed [m/s] after the ramp: lap_period = length / speed (0: keep task.lap_period)."""

    def build(self, key: str = "task.path") -> Curve:
        if self.speed < 0 or not math.isfinite(self.speed):
            raise ScenarioError(f"{key}.speed = {self.speed!r} is out of range: allowed a finite number >= 0")
        return built(key, self, lambda: PolylineCurve(self.waypoints, self.blend_radius))

    def lap_period(self, lap_period: float, curve: Curve) -> float:
        return curve.length / self.speed if self.speed > 0 else lap_period


PATHS = [Circle, FigureEight, Oscillation, Polyline]
"""The paths a scenario may name by YAML tag; the first is the default. A path of one's own: a
config class with build(key) -> Curve and lap_period(lap_period, curve), added by
`scenario.register_path`."""
