"""Contact surfaces: the one object the plant's geometry and the controller's constraint share.

A surface is the zero set of a signed distance phi(p) (positive outside, |grad phi| = 1 near the
surface), so that the contact constraint of the paper (P-4) is

    h(q) = phi(p_D(q)) - rho,   J_h = g^T J_D,   g = grad phi(p_D),

with rho the radius of a ball tip whose centre is D (0 for the flat pad, whose face centre is D).
d/dt J_h needs the Hessian H of phi: Jdot_h w = (H J_D qdot) . (J_D w) + g . (Jdot_D(qdot) w).

Each surface also has coordinates (u, v) [m] in which the task's paths are written
(`point(uv)` gives p with its first and second derivatives), and a Drake shape with its pose for
the plant's compliant hydroelastic geometry (`shape_and_pose`).

On its surface every normal n = grad phi is affine in p (constant, (p - c)/R, P (p - c)/R), which
the reference uses for the tool's orientation and its rates (`normal_rates`).

`phi_many`, `gradient_many`, `motion_many` and `normal_rates_many` are the same at k samples at
once (rows of arrays): what the reference samples a whole task with, and validates it by.
`off_body_many` flags path points off the world's solid, `patch` gives a grid to draw.

The kinds (a module each: a geometry and its config class) are in plane.py, sphere.py and cylinder.py;
`Material` and `Body` are what a kind's config builds its solid from.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RotationMatrix

from ...common.checks import config, finite, nonneg, positive, require

Z_AXIS = np.array([0.0, 0.0, 1.0])


def unit_vector(v, name: str) -> np.ndarray:
    v = np.asarray(v, float).reshape(3)
    n = float(np.linalg.norm(v))
    if not (math.isfinite(n) and n > 1e-12):
        raise ValueError(f"{name} = {v.tolist()} is out of range: allowed a finite non-zero 3-vector")
    return v / n


def frame_with_z(z_axis: np.ndarray, x_hint: np.ndarray) -> RotationMatrix:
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


def surface_from_config(scenario) -> Surface:
    """The task's contact surface (scenario.surface, built by its config)."""
    return scenario.surface.build(scenario)


def point_D_surface(scenario) -> Surface:
    """The surface that point D runs on: the task's contact surface offset by the tip's rho (a
    ball tip's radius: its centre is D; 0 for the flat pad, whose face centre is D)."""
    surface = surface_from_config(scenario)
    rho = scenario.tip.rho
    return surface.offset(rho) if rho else surface


def solid_centre_z(surface) -> float:
    """The world z of the centre of a surface's solid (its `shape_and_pose`): at or below the
    table's top, half of the solid or more is inside the table."""
    return float(surface.shape_and_pose()[1].translation()[2])
