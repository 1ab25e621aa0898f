"""Contact surfaces: the one object the plant's geometry and the controller's constraint share.

A surface is the zero set of a signed distance phi(p) (positive outside, |grad phi| = 1 near the
surface), so that the contact constraint of the paper (P-4) is

    h(q) = phi(p_D(q)) - rho,   J_h = g^T J_D,   g = grad phi(p_D),

with rho the radius of a ball tip whose centre is D (0 for the flat pad, whose face centre is D).
d/dt J_h needs the Hessian H of phi: Jdot_h w = (H J_D qdot) . (J_D w) + g . (Jdot_D(qdot) w).

Each surface also has coordinates (u, v) [m] in which the task's paths are written
(`point(uv)` gives p with its first and second derivatives), and a Drake shape with its pose for
the plant's compliant hydroelastic geometry (`shape_and_pose`).

- `PlaneSurface(point, normal, axis_u)`: phi = n . (p - o). (u, v) along e_u (the projection of axis_u
  on the plane, by default world x, or world y for a plane normal to x) and e_v = n x e_u:
  p = o + u e_u + v e_v. The table is PlaneSurface((0, 0, top_z), (0, 0, 1)), whose (u, v) are (x, y).
- `SphereSurface(center, radius)`: phi = |p - c| - R. (u, v) are the horizontal offsets from the
  centre of a point on the upper half (an orthographic chart from above):
  p = c + (u, v, sqrt(R^2 - u^2 - v^2)).
- `CylinderSurface(point, axis, radius, length)`: phi = |P (p - c)| - R, P = I - a a^T. u is the
  distance along the axis a and v the arc length round it from the generator nearest world up
  (e_up = P z / |P z|), towards e_s = a x e_up: p = c + u a + R (cos(v/R) e_up + sin(v/R) e_s).

On its surface every normal n = grad phi is affine in p (constant, (p - c)/R, P (p - c)/R), which
the reference uses for the tool's orientation and its rates (`normal_rates`).

`phi_many`, `gradient_many`, `motion_many` and `normal_rates_many` are the same at k samples at
once (rows of arrays): what the reference samples a whole task with, and validates it by.
`off_body_many` flags path points off the world's solid, `patch` gives a grid to draw.

A scenario names its surface by a config class's YAML tag: `Table` (the default), `Plane`,
`Sphere`, `Cylinder` (`surface: !Sphere {center: [0.35, 0, 0.08], radius: 0.08}`). Each config
checks its own keys and builds its surface; `SURFACES` lists them, and a new kind is a config
class with `check(key)` and `build(scenario)` added there (or by `scenario.register_surface`).
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np
from pydrake.geometry import Box, Cylinder as DrakeCylinder, Sphere as DrakeSphere
from pydrake.math import RigidTransform, RotationMatrix

from ..common.checks import config, finite, nonneg, nonzero_vector, positive, require, vector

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
    body_name = "surface"
    """How messages name the part of it the world's solid has."""

    def off_body_many(self, uv) -> np.ndarray:
        """A flag per path point (rows of uv, k x 2) that lies off the world's solid (default:
        none)."""
        return np.zeros(len(uv), bool)

    def off_body_reason(self) -> str:
        """What `off_body_many` checks, naming its keys, for the message that refuses a point."""
        return f"the point lies off the {self.body_name}"

    def patch(self, points, margin: float = 0.03) -> np.ndarray:
        """A grid of surface points (m x n x 3) around the points (k x 3), for drawing it."""
        raise NotImplementedError(f"no drawing for surface {self.kind!r}")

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


class PlaneSurface(Surface):
    """phi = n . (p - o): a half space below the plane through o with outward normal n."""

    kind = "plane"
    body_name = "plane's body"
    axis_names = "uv"
    extent_keys = "surface.center_uv, surface.size"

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

    def uv_of(self, p) -> np.ndarray:
        d = np.asarray(p, float) - self.o
        return np.array([d @ self.e_u, d @ self.e_v])

    def normal_rates(self, p, p_dot, p_ddot):
        return self.n.copy(), np.zeros(3), np.zeros(3)

    def shape_and_pose(self):
        R = RotationMatrix(np.column_stack([self.e_u, self.e_v, self.n]))
        c, _, _ = self.point(self.center_uv)
        return Box(self.size[0], self.size[1], self.thickness), RigidTransform(R, c - 0.5 * self.thickness * self.n)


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


class CylinderSurface(Surface):
    """phi = |P (p - c)| - R, P = I - a a^T: a round bar of radius R about the axis through c."""

    kind = "cylinder"
    body_name = "cylinder"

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
        return DrakeCylinder(self.R, self.length), RigidTransform(_frame(self.a, self.e_up), self.c)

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


def table_plane(table) -> PlaneSurface:
    """The table top (scenario.table) as a plane: (u, v) = (x, y)."""
    plane = PlaneSurface((0.0, 0.0, table.top_z), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), table.size_xy, table.thickness,
                         table.center_xy)
    plane.kind, plane.body_name, plane.axis_names, plane.extent_keys = (
        "table", "table top", "xy", "table.center_xy, table.size_xy")
    return plane


# --- the surfaces' configs: `surface: !Sphere {...}` in a scenario ------------------------------


@config
class Table:
    """The task runs on the table's top (the default); `table:` gives its height, extent and
    material."""

    def check(self, key: str = "surface") -> None:
        pass

    def build(self, scenario) -> Surface:
        return table_plane(scenario.table)


@config
class Material:
    """A compliant hydroelastic solid's material: the table's, or a task surface's body's."""

    hydroelastic_modulus: float = 1.0e7
    """E [Pa]. The pressure gradient of a compliant box is E / (thickness / 2)."""
    mu: float = 0.2
    """Coulomb friction, static and dynamic; the tip takes the same (the pair has mu)."""
    hunt_crossley_dissipation: float = 10.0
    """[s/m], used by the TAMSI and lagged approximations."""
    relaxation_time: float = 0.0
    """[s], used by SAP and similar only. Drake counts 0.1 s for a geometry that sets none."""

    def check(self, key: str) -> None:
        positive(self.hydroelastic_modulus, f"{key}.hydroelastic_modulus")
        require(finite(self.mu) and 0 <= self.mu <= 2, f"{key}.mu", "0 <= mu <= 2", self.mu)
        nonneg(self.hunt_crossley_dissipation, f"{key}.hunt_crossley_dissipation")
        nonneg(self.relaxation_time, f"{key}.relaxation_time")


@config
class Body(Material):
    """The compliant hydroelastic solid that a surface other than the table adds to the world."""

    resolution_hint: float = 0.005
    """[m], the tetrahedral mesh's edge length (a box needs none)."""

    def check(self, key: str = "surface") -> None:
        super().check(key)
        positive(self.resolution_hint, f"{key}.resolution_hint")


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


SURFACES = [Table, Plane, Sphere, Cylinder]
"""The surfaces a scenario may name, by their YAML tag (`surface: !Sphere {...}`); the first is
the default. A surface of one's own: a config class with check(key) and build(scenario) (a
subclass of Body to add a solid), registered with `register_surface` before the scenario loads."""


def surface_from_config(scenario) -> Surface:
    """The task's contact surface (scenario.surface, built by its config)."""
    return scenario.surface.build(scenario)


def point_D_surface(scenario) -> Surface:
    """The surface that point D runs on: the task's contact surface offset by the tip's rho (a
    ball tip's radius: its centre is D; 0 for the flat pad, whose face centre is D)."""
    surface = surface_from_config(scenario)
    rho = scenario.tip.rho
    return surface.offset(rho) if rho else surface
