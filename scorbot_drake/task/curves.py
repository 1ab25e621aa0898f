"""Closed task paths c(psi) [m] in a surface's (u, v) coordinates (SPEC section 6).

A path is periodic in the phase psi with period 2 pi and C2 all the way round. `at(psi)` gives
c, c' = dc/dpsi and c'' = d2c/dpsi2 in closed form, so that a caller with the time law psi(t) has

    uv_dot = c'(psi) psi_dot,   uv_ddot = c''(psi) psi_dot^2 + c'(psi) psi_ddot.

- `CircleCurve(center, radius, start_angle)`: c = o + r (cos(psi + a0), sin(psi + a0)),
  counter-clockwise; length 2 pi r.
- `FigureEightCurve(center, amplitude)`: the 1:2 Lissajous c = o + (A_u sin psi, A_v sin 2 psi), through
  the centre at psi = 0 and pi; length by the periodic trapezoidal rule (spectral, to 1e-14).
- `OscillationCurve(center, direction, amplitude)`: c = o + A sin(psi) d / |d|; length 4 A.

The closed polygon with rounded corners, `PolylineCurve`, is in polyline.py; the configs that
name these in a scenario (`task.path: !Circle {...}`) are in paths.py.
"""

from __future__ import annotations

import math

import numpy as np

from ..common.checks import check_finite, positive, vector

TWO_PI = 2.0 * math.pi


def _uv(value, key: str) -> np.ndarray:
    """A finite (u, v) pair as an array (refused by name otherwise)."""
    vector(value, key, 2)
    return np.asarray(value, float)


class Curve:
    """A closed curve c(psi) in (u, v) [m], period 2 pi in psi; `length` [m] per lap."""

    length: float

    def at(self, psi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(c, dc/dpsi, d2c/dpsi2), each shape (2,), at phase psi (any real; periodic 2 pi)."""
        raise NotImplementedError

    def at_many(self, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`at` at each phase of psi (k,): three arrays (k x 2) (by default one call per phase)."""
        rows = [self.at(float(x)) for x in np.asarray(psi, float)]
        return tuple(np.array([r[i] for r in rows]).reshape(len(rows), 2) for i in range(3))


def _periodic_length(speed, tol: float = 1e-14) -> float:
    """int_0^{2 pi} |c'| by the periodic trapezoidal rule, N doubled until it changes < tol."""
    n, prev = 64, None
    while n <= 2**20:
        total = float(np.mean(speed(np.arange(n) * (TWO_PI / n)))) * TWO_PI
        if prev is not None and abs(total - prev) <= tol * total:
            return total
        n, prev = 2 * n, total
    return total


class CircleCurve(Curve):
    """c = o + r (cos(psi + a0), sin(psi + a0)), counter-clockwise; c(0) = o + r (cos a0, sin a0).

    c' = r (-sin, cos), c'' = -r (cos, sin); length 2 pi r.
    """

    def __init__(self, center, radius: float, start_angle: float = 0.0):
        self.center = _uv(center, "center")
        positive(radius, "radius")
        check_finite(start_angle, "start_angle")
        self.radius, self.start_angle = float(radius), float(start_angle)
        self.length = TWO_PI * self.radius

    def at(self, psi):
        a = psi + self.start_angle
        cs = np.array([math.cos(a), math.sin(a)])
        r = self.radius
        return self.center + r * cs, r * np.array([-cs[1], cs[0]]), -r * cs

    def at_many(self, psi):
        a = np.asarray(psi, float) + self.start_angle
        cs = np.column_stack([np.cos(a), np.sin(a)])
        r = self.radius
        return self.center + r * cs, r * np.column_stack([-cs[:, 1], cs[:, 0]]), -r * cs


class FigureEightCurve(Curve):
    """The 1:2 Lissajous c = o + (A_u sin psi, A_v sin 2 psi), crossing itself at the centre.

    c' = (A_u cos psi, 2 A_v cos 2 psi), c'' = -(A_u sin psi, 4 A_v sin 2 psi); |c'| never
    vanishes (cos psi = 0 gives cos 2 psi = -1), so the length's trapezoidal rule is spectral.
    """

    def __init__(self, center, amplitude):
        self.center = _uv(center, "center")
        vector(amplitude, "amplitude", 2, positive)
        a = self.amplitude = np.asarray(amplitude, float)
        au, av = a
        self.length = _periodic_length(lambda p: np.hypot(au * np.cos(p), 2.0 * av * np.cos(2.0 * p)))

    def at(self, psi):
        au, av = self.amplitude
        s1, c1, s2, c2 = math.sin(psi), math.cos(psi), math.sin(2.0 * psi), math.cos(2.0 * psi)
        return (self.center + np.array([au * s1, av * s2]),
                np.array([au * c1, 2.0 * av * c2]),
                np.array([-au * s1, -4.0 * av * s2]))

    def at_many(self, psi):
        au, av = self.amplitude
        psi = np.asarray(psi, float)
        s1, c1, s2, c2 = np.sin(psi), np.cos(psi), np.sin(2.0 * psi), np.cos(2.0 * psi)
        return (self.center + np.column_stack([au * s1, av * s2]), np.column_stack([au * c1, 2.0 * av * c2]),
                np.column_stack([-au * s1, -4.0 * av * s2]))


class OscillationCurve(Curve):
    """Back and forth on a segment: c = o + A sin(psi) e, e = d / |d|; length 4 A.

    c' = A cos(psi) e, c'' = -A sin(psi) e (the speed is 0 at the two ends, psi = pi/2, 3 pi/2).
    """

    def __init__(self, center, direction, amplitude: float):
        self.center = _uv(center, "center")
        d = _uv(direction, "direction")
        n = float(np.hypot(*d))
        if not n > 1e-12:
            raise ValueError(f"direction = {d.tolist()} is out of range: allowed a non-zero (d_u, d_v)")
        self.direction = d / n
        positive(amplitude, "amplitude")
        self.amplitude = float(amplitude)
        self.length = 4.0 * self.amplitude

    def at(self, psi):
        a, e = self.amplitude, self.direction
        return self.center + a * math.sin(psi) * e, a * math.cos(psi) * e, -a * math.sin(psi) * e

    def at_many(self, psi):
        a, e = self.amplitude, self.direction
        s, c = np.sin(np.asarray(psi, float))[:, None], np.cos(np.asarray(psi, float))[:, None]
        return self.center + a * s * e, a * c * e, -a * s * e
