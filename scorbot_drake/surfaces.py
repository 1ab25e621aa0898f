"""Contact surfaces: the one object the plant's geometry and the controller's constraint share.

A surface is the zero set of a signed distance phi(p) (positive outside, |grad phi| = 1 near the
surface), so that the contact constraint of the paper (P-4) is

    h(q) = phi(p_D(q)) - rho,   J_h = g^T J_D,   g = grad phi(p_D),

with rho the radius of a ball tip whose centre is D (0 for the flat pad, whose face centre is D).
d/dt J_h needs the Hessian H of phi: Jdot_h w = (H J_D qdot) . (J_D w) + g . (Jdot_D(qdot) w).

Each surface also has coordinates (u, v) [m] in which the task's paths are written
(`point(uv)` gives p with its first and second derivatives), and a Drake shape with its pose for
the plant's compliant hydroelastic geometry (`shape_and_pose`).

- `Plane(point, normal, axis_u)`: phi = n . (p - o). (u, v) along e_u (the projection of axis_u
  on the plane, by default world x, or world y for a plane normal to x) and e_v = n x e_u:
  p = o + u e_u + v e_v. The table is Plane((0, 0, top_z), (0, 0, 1)), whose (u, v) are (x, y).
- `Sphere(center, radius)`: phi = |p - c| - R. (u, v) are the horizontal offsets from the
  centre of a point on the upper half (an orthographic chart from above):
  p = c + (u, v, sqrt(R^2 - u^2 - v^2)).
- `Cylinder(point, axis, radius, length)`: phi = |P (p - c)| - R, P = I - a a^T. u is the
  distance along the axis a and v the arc length round it from the generator nearest world up
  (e_up = P z / |P z|), towards e_s = a x e_up: p = c + u a + R (cos(v/R) e_up + sin(v/R) e_s).

On its surface every normal n = grad phi is affine in p (constant, (p - c)/R, P (p - c)/R), which
the reference uses for the tool's orientation and its rates (`normal_rates`).

`phi_many`, `gradient_many`, `motion_many` and `normal_rates_many` are the same at k samples at
once (rows of arrays): what the reference samples a whole task with, and validates it by.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Box, Cylinder as DrakeCylinder, Sphere as DrakeSphere
from pydrake.math import RigidTransform, RotationMatrix

_Z = np.array([0.0, 0.0, 1.0])


def _unit(v, name: str) -> np.ndarray:
    v = np.asarray(v, float).reshape(3)
    n = float(np.linalg.norm(v))
    if not (math.isfinite(n) and n > 1e-12):
        raise ValueError(f"{name} = {v.tolist()} is out of range: allowed a finite non-zero 3-vector")
    return v / n


def _frame(z_axis: np.ndarray, x_hint: np.ndarray) -> RotationMatrix:
    """A rotation whose z column is z_axis and whose x column is x_hint projected off it."""
    x = x_hint - (x_hint @ z_axis) * z_axis
    x /= np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(z_axis, x), z_axis]))


class Surface:
    """A signed distance phi(p) with gradient and Hessian, surface coordinates and a shape."""

    kind = "surface"

    def phi(self, p) -> float:
        raise NotImplementedError

    def gradient(self, p) -> np.ndarray:
        raise NotImplementedError

    def hessian(self, p) -> np.ndarray:
        raise NotImplementedError

    def phi_many(self, P) -> np.ndarray:
        """phi at each row of P (k x 3). By default one call per row."""
        return np.array([self.phi(p) for p in P])

    def gradient_many(self, P) -> np.ndarray:
        """grad phi at each row of P (k x 3). By default one call per row."""
        return np.array([self.gradient(p) for p in P]).reshape(len(P), 3)

    def offset(self, rho: float) -> "Surface":
        """The surface at distance rho outside this one (where a ball tip's centre runs)."""
        raise NotImplementedError

    def point(self, uv) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p (3), dp/d(u, v) (3x2), d2p/d(u, v)^2 (3x2x2)) at surface coordinates uv."""
        raise NotImplementedError

    def shape_and_pose(self):
        """(a Drake Shape, X_WS): the solid whose boundary is the surface, for the plant."""
        raise NotImplementedError

    def normal_rates(self, p, p_dot, p_ddot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n, ndot, nddot) of the unit normal along a motion p(t) on the surface."""
        raise NotImplementedError

    def motion(self, uv, uv_dot, uv_ddot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, p_dot, p_ddot) of a motion uv(t) in surface coordinates, by the chain rule."""
        p, dp, ddp = self.point(uv)
        uv_dot = np.asarray(uv_dot, float)
        p_dot = dp @ uv_dot
        p_ddot = dp @ np.asarray(uv_ddot, float) + np.einsum("ijk,j,k->i", ddp, uv_dot, uv_dot)
        return p, p_dot, p_ddot

    def motion_many(self, uv, uv_dot, uv_ddot):
        """`motion` at k samples at once (uv and its rates k x 2; three k x 3 arrays), or None
        where a sample is off the chart (`motion` names it). By default one call per sample."""
        try:
            rows = [self.motion(*row) for row in zip(uv, uv_dot, uv_ddot)]
        except ValueError:
            return None
        return tuple(np.array([r[i] for r in rows]).reshape(len(rows), 3) for i in range(3))

    def normal_rates_many(self, p, p_dot, p_ddot):
        """`normal_rates` at k samples at once (each k x 3). By default one call per sample."""
        rows = [self.normal_rates(*row) for row in zip(p, p_dot, p_ddot)]
        return tuple(np.array([r[i] for r in rows]).reshape(len(rows), 3) for i in range(3))


class Plane(Surface):
    """phi = n . (p - o): a half space below the plane through o with outward normal n."""

    kind = "plane"

    def __init__(self, point, normal=(0.0, 0.0, 1.0), axis_u=None, size=(0.8, 0.8), thickness=0.05,
                 center_uv=(0.0, 0.0)):
        self.o = np.asarray(point, float).reshape(3)
        self.n = _unit(normal, "normal")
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

    def offset(self, rho: float) -> "Plane":
        return Plane(self.o + rho * self.n, self.n, self.e_u, self.size, self.thickness, self.center_uv)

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

    def uv_of(self, p) -> np.ndarray:
        d = np.asarray(p, float) - self.o
        return np.array([d @ self.e_u, d @ self.e_v])

    def normal_rates(self, p, p_dot, p_ddot):
        return self.n.copy(), np.zeros(3), np.zeros(3)

    def shape_and_pose(self):
        R = RotationMatrix(np.column_stack([self.e_u, self.e_v, self.n]))
        c, _, _ = self.point(self.center_uv)
        return Box(self.size[0], self.size[1], self.thickness), RigidTransform(R, c - 0.5 * self.thickness * self.n)


class Sphere(Surface):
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

    def offset(self, rho: float) -> "Sphere":
        return Sphere(self.c, self.R + rho)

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


class Cylinder(Surface):
    """phi = |P (p - c)| - R, P = I - a a^T: a round bar of radius R about the axis through c."""

    kind = "cylinder"

    def __init__(self, point, axis, radius: float, length: float = 0.4):
        self.c = np.asarray(point, float).reshape(3)
        self.a = _unit(axis, "axis")
        self.R = float(radius)
        self.length = float(length)
        if not (math.isfinite(self.R) and self.R > 0):
            raise ValueError(f"radius = {radius!r} is out of range: allowed a finite number > 0")
        self.P = np.eye(3) - np.outer(self.a, self.a)
        up = self.P @ _Z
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

    def offset(self, rho: float) -> "Cylinder":
        return Cylinder(self.c, self.a, self.R + rho, self.length)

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
        return DrakeCylinder(self.R, self.length), RigidTransform(_frame(self.a, self.e_up), self.c)


def table_plane(table) -> Plane:
    """The table top (scenario.table) as a plane: (u, v) = (x, y)."""
    return Plane((0.0, 0.0, table.top_z), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), table.size_xy, table.thickness,
                 table.center_xy)


def surface_from_config(scenario) -> Surface:
    """The task's contact surface (scenario.surface; kind "table" is the table's top plane)."""
    s = scenario.surface
    if s.kind == "table":
        return table_plane(scenario.table)
    if s.kind == "plane":
        return Plane(s.point, s.normal, s.axis_u if any(s.axis_u) else None, s.size, s.thickness, s.center_uv)
    if s.kind == "sphere":
        return Sphere(s.point, s.radius)
    if s.kind == "cylinder":
        return Cylinder(s.point, s.axis, s.radius, s.length)
    raise ValueError(f"surface.kind = {s.kind!r} is out of range: allowed 'table', 'plane', 'sphere', 'cylinder'")


def point_D_surface(scenario) -> Surface:
    """The surface that point D runs on: the task's contact surface offset by the tip's rho (a
    ball tip's radius: its centre is D; 0 for the flat pad, whose face centre is D)."""
    surface = surface_from_config(scenario)
    rho = scenario.tip.radius if scenario.tip.shape == "ball" else 0.0
    return surface.offset(rho) if rho else surface
