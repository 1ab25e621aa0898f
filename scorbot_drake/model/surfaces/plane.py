"""A plane surface, and the table's top as one (SPEC section 2).

- `PlaneSurface(point, normal, axis_u)`: phi = n . (p - o). (u, v) along e_u (the projection of axis_u
  on the plane, by default world x, or world y for a plane normal to x) and e_v = n x e_u:
  p = o + u e_u + v e_v. The table is PlaneSurface((0, 0, top_z), (0, 0, 1)), whose (u, v) are (x, y).

Its configs: `Table` (`surface: !Table`, the default: the table's top) and `Plane` (`surface: !Plane {...}`).
"""

from __future__ import annotations

from dataclasses import field

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RotationMatrix

from ...common.checks import config, nonzero_vector, positive, vector
from .base import Body, Surface, unit_vector


class PlaneSurface(Surface):
    """phi = n . (p - o): a half space below the plane through o with outward normal n."""

    kind = "plane"
    body_name = "plane's body"
    axis_names = "uv"
    extent_keys = "surface.center_uv, surface.size"

    def __init__(self, point, normal=(0.0, 0.0, 1.0), axis_u=None, size=(0.8, 0.8), thickness=0.05,
                 center_uv=(0.0, 0.0)):
        self.o = np.asarray(point, float).reshape(3)
        self.n = unit_vector(normal, "normal")
        if axis_u is None:
            axis_u = (1.0, 0.0, 0.0) if abs(self.n[0]) < 0.9 else (0.0, 1.0, 0.0)
        a = np.asarray(axis_u, float).reshape(3)
        e_u = a - (a @ self.n) * self.n
        if np.linalg.norm(e_u) < 1e-9:
            raise ValueError(f"axis_u = {a.tolist()} is out of range: allowed a direction not along the normal")
        self.e_u = e_u / np.linalg.norm(e_u)
        self.e_v = np.cross(self.n, self.e_u)
        self._dp = np.column_stack([self.e_u, self.e_v])  # the chart's constant tangents
        self._dp.flags.writeable = False
        self.size = np.asarray(size, float).reshape(2)
        self.thickness = float(thickness)
        self.center_uv = np.asarray(center_uv, float).reshape(2)

    def phi(self, p) -> float:
        return float(self.n @ (np.asarray(p, float) - self.o))

    def gradient(self, p) -> np.ndarray:
        return self.n.copy()

    def hessian(self, p) -> np.ndarray:
        return np.zeros((3, 3))

    def phi_many(self, P) -> np.ndarray:
        return (P - self.o) @ self.n

    def gradient_many(self, P) -> np.ndarray:
        return np.tile(self.n, (len(P), 1))

    def offset(self, rho: float) -> "PlaneSurface":
        return PlaneSurface(self.o + rho * self.n, self.n, self.e_u, self.size, self.thickness, self.center_uv)

    def point(self, uv):
        u, v = float(uv[0]), float(uv[1])
        return self.o + u * self.e_u + v * self.e_v, self._dp, np.zeros((3, 2, 2))

    def motion(self, uv, uv_dot, uv_ddot):
        """The chart is affine: p = o + [e_u e_v] uv, and its rates the tangents' (no curvature)."""
        return self.o + self._dp @ np.asarray(uv, float), self._dp @ np.asarray(uv_dot, float), \
            self._dp @ np.asarray(uv_ddot, float)

    def motion_many(self, uv, uv_dot, uv_ddot):
        return self.o + uv @ self._dp.T, uv_dot @ self._dp.T, uv_ddot @ self._dp.T

    def normal_rates_many(self, p, p_dot, p_ddot):
        k = len(p)
        return np.tile(self.n, (k, 1)), np.zeros((k, 3)), np.zeros((k, 3))

    def _extent(self):
        half = self.size / 2
        return self.center_uv - half, self.center_uv + half

    def off_body_many(self, uv) -> np.ndarray:
        lo, hi = self._extent()
        return np.any((uv < lo) | (uv > hi), axis=1)

    def off_body_reason(self) -> str:
        (lo, hi), (a, b) = self._extent(), self.axis_names
        return (f"the point lies off the {self.body_name} {a} in [{lo[0]:.3f}, {hi[0]:.3f}], {b} in [{lo[1]:.3f}, "
                f"{hi[1]:.3f}] m ({self.extent_keys})")

    def patch(self, points, margin: float = 0.03) -> np.ndarray:
        uv = (np.asarray(points) - self.o) @ self._dp
        lo, hi = uv.min(axis=0) - margin, uv.max(axis=0) + margin
        U, V = np.meshgrid(np.linspace(lo[0], hi[0], 12), np.linspace(lo[1], hi[1], 12))
        return self.o + U[..., None] * self.e_u + V[..., None] * self.e_v

    def normal_rates(self, p, p_dot, p_ddot):
        return self.n.copy(), np.zeros(3), np.zeros(3)

    def shape_and_pose(self):
        R = RotationMatrix(np.column_stack([self.e_u, self.e_v, self.n]))
        c, _, _ = self.point(self.center_uv)
        return Box(self.size[0], self.size[1], self.thickness), RigidTransform(R, c - 0.5 * self.thickness * self.n)


def table_plane(table) -> PlaneSurface:
    """The table top (scenario.table) as a plane: (u, v) = (x, y)."""
    plane = PlaneSurface((0.0, 0.0, table.top_z), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), table.size_xy, table.thickness,
                         table.center_xy)
    plane.kind, plane.body_name, plane.axis_names, plane.extent_keys = (
        "table", "table top", "xy", "table.center_xy, table.size_xy")
    return plane


@config
class Table:
    """The task runs on the table's top (the default); `table:` gives its height, extent and
    material."""

    def check(self, key: str = "surface") -> None:
        pass

    def build(self, scenario) -> Surface:
        return table_plane(scenario.table)


@config
class Plane(Body):
    """A plane through `point` with outward `normal` (an incline, a wall, a table at any height),
    its solid a box of `size` centred at `center_uv`, `thickness` below it."""

    point: list[float] = field(default_factory=lambda: [0.35, 0.0, 0.0])
    """A point on it, the origin of its (u, v) [m]."""
    normal: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    """The outward normal (need not be unit)."""
    axis_u: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """The direction of u, projected on the plane (zeros: world x, or y for a plane normal to x)."""
    size: list[float] = field(default_factory=lambda: [0.3, 0.3])
    """The body's extent along u and v [m] ..."""
    center_uv: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """... centred at this (u, v) [m] ..."""
    thickness: float = 0.05
    """... and its thickness below the plane [m]."""

    def check(self, key: str = "surface") -> None:
        super().check(key)
        vector(self.point, f"{key}.point", 3)
        nonzero_vector(self.normal, f"{key}.normal")
        vector(self.axis_u, f"{key}.axis_u", 3)
        vector(self.size, f"{key}.size", 2, positive)
        vector(self.center_uv, f"{key}.center_uv", 2)
        positive(self.thickness, f"{key}.thickness")

    def build(self, scenario=None) -> PlaneSurface:
        return PlaneSurface(self.point, self.normal, self.axis_u if any(self.axis_u) else None, self.size,
                            self.thickness, self.center_uv)
