"""A round bar's surface (a cylinder), contact on the outside.

- `CylinderSurface(point, axis, radius, length)`: phi = |P (p - c)| - R, P = I - a a^T. u is the
  distance along the axis a and v the arc length round it from the generator nearest world up
  (e_up = P z / |P z|), towards e_s = a x e_up: p = c + u a + R (cos(v/R) e_up + sin(v/R) e_s).

Its config: `Cylinder` (`surface: !Cylinder {...}`; the YAML tag is the class name, so it keeps
Drake's shape's name: pydrake's Cylinder is imported here as DrakeCylinder).
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np
from pydrake.geometry import Cylinder as DrakeCylinder
from pydrake.math import RigidTransform

from ...common.checks import config, nonzero_vector, positive, vector
from .base import Z_AXIS, Body, Surface, frame_with_z, unit_vector


class CylinderSurface(Surface):
    """phi = |P (p - c)| - R, P = I - a a^T: a round bar of radius R about the axis through c."""

    kind = "cylinder"
    body_name = "cylinder"

    def __init__(self, point, axis, radius: float, length: float = 0.4):
        self.c = np.asarray(point, float).reshape(3)
        self.a = unit_vector(axis, "axis")
        self.R = float(radius)
        self.length = float(length)
        if not (math.isfinite(self.R) and self.R > 0):
            raise ValueError(f"radius = {radius!r} is out of range: allowed a finite number > 0")
        self.P = np.eye(3) - np.outer(self.a, self.a)
        up = self.P @ Z_AXIS
        if np.linalg.norm(up) < 1e-9:  # a vertical axis: the arc starts from world x
            up = self.P @ np.array([1.0, 0.0, 0.0])
        self.e_up = up / np.linalg.norm(up)
        self.e_s = np.cross(self.a, self.e_up)

    def phi(self, p) -> float:
        return float(np.linalg.norm(self.P @ (np.asarray(p, float) - self.c)) - self.R)

    def gradient(self, p) -> np.ndarray:
        d = self.P @ (np.asarray(p, float) - self.c)
        return d / np.linalg.norm(d)

    def hessian(self, p) -> np.ndarray:
        d = self.P @ (np.asarray(p, float) - self.c)
        r = np.linalg.norm(d)
        g = d / r
        return (self.P - np.outer(g, g)) / r

    def phi_many(self, P) -> np.ndarray:
        return np.linalg.norm((P - self.c) @ self.P, axis=1) - self.R

    def gradient_many(self, P) -> np.ndarray:
        d = (P - self.c) @ self.P  # P is symmetric
        return d / np.linalg.norm(d, axis=1)[:, None]

    def offset(self, rho: float) -> "CylinderSurface":
        return CylinderSurface(self.c, self.a, self.R + rho, self.length)

    def point(self, uv):
        u, v = float(uv[0]), float(uv[1])
        ang = v / self.R
        ca, sa = math.cos(ang), math.sin(ang)
        radial = ca * self.e_up + sa * self.e_s
        tangent = -sa * self.e_up + ca * self.e_s
        dp = np.column_stack([self.a, tangent])
        ddp = np.zeros((3, 2, 2))
        ddp[:, 1, 1] = -radial / self.R
        return self.c + u * self.a + self.R * radial, dp, ddp

    def normal_rates(self, p, p_dot, p_ddot):
        d = self.P @ (np.asarray(p, float) - self.c)
        r = np.linalg.norm(d)
        return d / r, self.P @ np.asarray(p_dot, float) / r, self.P @ np.asarray(p_ddot, float) / r

    def motion_many(self, uv, uv_dot, uv_ddot):
        """p = c + u a + R radial(v / R): p' = u' a + v' tangent, p'' = u'' a + v'' tangent -
        v'^2 radial / R."""
        ang = uv[:, 1] / self.R
        ca, sa = np.cos(ang)[:, None], np.sin(ang)[:, None]
        radial = ca * self.e_up + sa * self.e_s
        tangent = -sa * self.e_up + ca * self.e_s
        ud, vd = uv_dot[:, :1], uv_dot[:, 1:]
        p = self.c + uv[:, :1] * self.a + self.R * radial
        return p, ud * self.a + vd * tangent, uv_ddot[:, :1] * self.a + uv_ddot[:, 1:] * tangent - vd**2 * radial / self.R

    def normal_rates_many(self, p, p_dot, p_ddot):
        d = (p - self.c) @ self.P  # P is symmetric
        r = np.linalg.norm(d, axis=1)[:, None]
        return d / r, p_dot @ self.P / r, p_ddot @ self.P / r

    def shape_and_pose(self):
        return DrakeCylinder(self.R, self.length), RigidTransform(frame_with_z(self.a, self.e_up), self.c)

    def off_body_many(self, uv) -> np.ndarray:
        return np.abs(uv[:, 0]) > self.length / 2

    def off_body_reason(self) -> str:
        return f"the point lies beyond the cylinder's end, |u| <= {self.length / 2:.3f} m (surface.length)"

    def patch(self, points, margin: float = 0.03) -> np.ndarray:
        d = np.asarray(points) - self.c
        u, ang = d @ self.a, np.arctan2(d @ self.e_s, d @ self.e_up)
        U, A = np.meshgrid(np.linspace(u.min() - margin, u.max() + margin, 10),
                           np.linspace(ang.min() - 0.6, ang.max() + 0.6, 24))
        radial = np.cos(A)[..., None] * self.e_up + np.sin(A)[..., None] * self.e_s
        return self.c + U[..., None] * self.a + self.R * radial


@config
class Cylinder(Body):
    """A round bar of `radius` about the axis through `point` along `axis`, `length` long."""

    point: list[float] = field(default_factory=lambda: [0.33, 0.0, 0.06])
    """A point on the axis, the origin of u [m]."""
    axis: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    """The axis direction."""
    radius: float = 0.06
    """[m]"""
    length: float = 0.3
    """The body's length along its axis [m]."""

    def check(self, key: str = "surface") -> None:
        super().check(key)
        vector(self.point, f"{key}.point", 3)
        nonzero_vector(self.axis, f"{key}.axis")
        positive(self.radius, f"{key}.radius")
        positive(self.length, f"{key}.length")

    def build(self, scenario=None) -> CylinderSurface:
        return CylinderSurface(self.point, self.axis, self.radius, self.length)
