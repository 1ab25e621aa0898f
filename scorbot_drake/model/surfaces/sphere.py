"""A sphere surface, contact on the outside.

- `SphereSurface(center, radius)`: phi = |p - c| - R. (u, v) are the horizontal offsets from the
  centre of a point on the upper half (an orthographic chart from above):
  p = c + (u, v, sqrt(R^2 - u^2 - v^2)).

Its config: `Sphere` (`surface: !Sphere {center: ..., radius: ...}`; the YAML tag is the class name, so it
keeps Drake's shape's name: pydrake's Sphere is imported here as DrakeSphere).
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np
from pydrake.geometry import Sphere as DrakeSphere
from pydrake.math import RigidTransform

from ...common.checks import config, positive, vector
from .base import Body, Surface


class SphereSurface(Surface):
    """phi = |p - c| - R, contact on the outside."""

    kind = "sphere"

    def __init__(self, center, radius: float):
        self.c = np.asarray(center, float).reshape(3)
        self.R = float(radius)
        if not (math.isfinite(self.R) and self.R > 0):
            raise ValueError(f"radius = {radius!r} is out of range: allowed a finite number > 0")

    def phi(self, p) -> float:
        return float(np.linalg.norm(np.asarray(p, float) - self.c) - self.R)

    def gradient(self, p) -> np.ndarray:
        d = np.asarray(p, float) - self.c
        return d / np.linalg.norm(d)

    def hessian(self, p) -> np.ndarray:
        d = np.asarray(p, float) - self.c
        r = np.linalg.norm(d)
        g = d / r
        return (np.eye(3) - np.outer(g, g)) / r

    def phi_many(self, P) -> np.ndarray:
        return np.linalg.norm(P - self.c, axis=1) - self.R

    def gradient_many(self, P) -> np.ndarray:
        d = P - self.c
        return d / np.linalg.norm(d, axis=1)[:, None]

    def offset(self, rho: float) -> "SphereSurface":
        return SphereSurface(self.c, self.R + rho)

    def point(self, uv):
        u, v = float(uv[0]), float(uv[1])
        w2 = self.R**2 - u * u - v * v
        if w2 <= 0:
            raise ValueError(f"(u, v) = ({u:.4f}, {v:.4f}) m is off the sphere's upper half (radius {self.R} m)")
        w = math.sqrt(w2)
        dp = np.array([[1.0, 0.0], [0.0, 1.0], [-u / w, -v / w]])
        ddp = np.zeros((3, 2, 2))
        ddp[2, 0, 0] = -1.0 / w - u * u / w**3
        ddp[2, 1, 1] = -1.0 / w - v * v / w**3
        ddp[2, 0, 1] = ddp[2, 1, 0] = -u * v / w**3
        return self.c + np.array([u, v, w]), dp, ddp

    def normal_rates(self, p, p_dot, p_ddot):
        d = np.asarray(p, float) - self.c
        r = np.linalg.norm(d)
        return d / r, np.asarray(p_dot, float) / r, np.asarray(p_ddot, float) / r

    def motion_many(self, uv, uv_dot, uv_ddot):
        """p = c + (u, v, w), w = sqrt(R^2 - u^2 - v^2): w' = -(u u' + v v') / w and
        w'' = -(u'^2 + v'^2 + u u'' + v v'' + w'^2) / w."""
        u, v = uv[:, 0], uv[:, 1]
        w2 = self.R**2 - u * u - v * v
        if not np.all(w2 > 0):
            return None
        w = np.sqrt(w2)
        ud, vd, udd, vdd = uv_dot[:, 0], uv_dot[:, 1], uv_ddot[:, 0], uv_ddot[:, 1]
        wd = -(u * ud + v * vd) / w
        wdd = -(ud * ud + vd * vd + u * udd + v * vdd + wd * wd) / w
        return self.c + np.column_stack([u, v, w]), np.column_stack([ud, vd, wd]), np.column_stack([udd, vdd, wdd])

    def normal_rates_many(self, p, p_dot, p_ddot):
        r = np.linalg.norm(p - self.c, axis=1)[:, None]
        return (p - self.c) / r, p_dot / r, p_ddot / r

    def shape_and_pose(self):
        return DrakeSphere(self.R), RigidTransform(self.c)

    def patch(self, points=None, margin: float = 0.03) -> np.ndarray:
        """The upper half."""
        th, ph = np.meshgrid(np.linspace(0, np.pi / 2, 16), np.linspace(0, 2 * np.pi, 33))
        return self.c + self.R * np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)


@config
class Sphere(Body):
    """A sphere of `radius` about `center`, contact on the outside."""

    center: list[float] = field(default_factory=lambda: [0.35, 0.0, 0.08])
    """[m]"""
    radius: float = 0.08
    """[m]"""

    def check(self, key: str = "surface") -> None:
        super().check(key)
        vector(self.center, f"{key}.center", 3)
        positive(self.radius, f"{key}.radius")

    def build(self, scenario=None) -> SphereSurface:
        return SphereSurface(self.center, self.radius)
