"""The polyline path: a closed polygon through waypoints in (u, v), its corners rounded G2, run
at constant speed (SPEC section 6).

Each corner is a quintic Bezier blend shaped to the least peak curvature; a blend is
parametrised by arc length through a Gauss-Legendre table inverted by Newton, so that
|c'| = length / (2 pi) all along the curve (`PolylineCurve` says how).
"""

from __future__ import annotations

import math
from math import comb

import numpy as np

from ..common.checks import positive
from .curves import TWO_PI, Curve

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_ALPHA_RANGE = (0.01, 0.5)
_MAX_TURN_DEG = 179.0
_INV_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _bezier_power(ctrl: np.ndarray) -> np.ndarray:
    """Power coefficients m_k of a Bezier curve: sum_i C(n,i) w^i (1-w)^(n-i) b_i = sum_k m_k w^k,
    m_k = sum_{i <= k} C(n,k) C(k,i) (-1)^(k-i) b_i."""
    n = len(ctrl) - 1
    M = np.array([[comb(n, k) * comb(k, i) * (-1) ** (k - i) if i <= k else 0 for i in range(n + 1)]
                  for k in range(n + 1)], float)
    return M @ ctrl


def _horner(m: np.ndarray, w: float) -> np.ndarray:
    """sum_k m_k w^k for a scalar w."""
    out = m[-1].copy()
    for c in m[-2::-1]:
        out = out * w + c
    return out


def _poly(m: np.ndarray, w: np.ndarray) -> np.ndarray:
    """sum_k m_k w^k for an array w: shape (len(w), 2)."""
    return np.vander(w, len(m), increasing=True) @ m


def _golden_max(f, a: float, b: float, iters: int) -> tuple[float, float]:
    """(x, f(x)) maximising a unimodal f on [a, b] by golden-section search."""
    x1, x2 = b - _INV_GOLDEN * (b - a), a + _INV_GOLDEN * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iters):
        if f1 >= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - _INV_GOLDEN * (b - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + _INV_GOLDEN * (b - a)
            f2 = f(x2)
    return (x1, f1) if f1 >= f2 else (x2, f2)


class _Line:
    """g(s) = p + s e on [0, length]: g' = e, g'' = 0."""

    kind = "line"

    def __init__(self, p, e, length):
        self.p, self.e, self.length = p, e, float(length)

    def eval(self, s):
        return self.p + s * self.e, self.e.copy(), np.zeros(2)


def _blend_coefficients(A, e_in, B, e_out, a):
    """Power coefficients of q, q', q'' for the quintic Bezier through A, A + a e_in, A + 2a e_in,
    B - 2a e_out, B - a e_out, B (converted relative to A, against cancellation; q(0) = A)."""
    ctrl = np.array([np.zeros(2), a * e_in, 2.0 * a * e_in, B - A - 2.0 * a * e_out, B - A - a * e_out, B - A])
    m0 = _bezier_power(ctrl)
    m0[0] = A
    m1 = m0[1:] * np.arange(1, 6)[:, None]
    return m0, m1, m1[1:] * np.arange(1, 5)[:, None]


def _curvatures(m1, m2, w: np.ndarray) -> np.ndarray:
    """kappa(w) = (q' x q'') / |q'|^3 (signed, + to the left)."""
    q1, q2 = _poly(m1, w), _poly(m2, w)
    return (q1[:, 0] * q2[:, 1] - q1[:, 1] * q2[:, 0]) / np.linalg.norm(q1, axis=1) ** 3


def _peak_curvature(m1, m2, n: int = 257, refine: bool = True) -> float:
    """max |kappa| on w in [0, 1]: on n samples, then golden section round the best one."""
    w = np.linspace(0.0, 1.0, n)
    k = np.abs(_curvatures(m1, m2, w))
    i = int(np.argmax(k))
    if not refine:
        return float(k[i])
    _, best = _golden_max(lambda x: float(abs(_curvatures(m1, m2, np.array([x]))[0])),
                          w[max(i - 1, 0)], w[min(i + 1, n - 1)], 60)
    return max(float(k[i]), best)


def _best_alpha(turn: float) -> float:
    """alpha = a / d in _ALPHA_RANGE minimising the blend's peak curvature for a corner turning by
    |turn| (the shape is scale-free: d = 1, A = (-1, 0), B = (cos, sin) turn)."""
    e_in, e_out = np.array([1.0, 0.0]), np.array([math.cos(turn), math.sin(turn)])

    def neg_peak(alpha):
        _, m1, m2 = _blend_coefficients(-e_in, e_in, e_out, e_out, alpha)
        return -_peak_curvature(m1, m2, refine=False)

    alpha, _ = _golden_max(neg_peak, *_ALPHA_RANGE, 40)
    return alpha


class _Blend:
    """The quintic Bezier q(w), w in [0, 1], through A, A + a e_in, A + 2a e_in, B - 2a e_out,
    B - a e_out, B: q'(0) = 5a e_in, q'(1) = 5a e_out, q''(0) = q''(1) = 0 (curvature 0 at the ends).

    Arc length S(w) = int_0^w |q'|: Gauss-Legendre (12 points) on K equal pieces of [0, 1], K
    doubled until the table at the common nodes changes by < 4e-15 of the blend's length. w(S)
    by safeguarded Newton, w <- w - (S(w) - s) / |q'(w)| inside the table's bracket, to |dw| < 1e-13.
    """

    kind = "blend"

    def __init__(self, A, e_in, B, e_out, a, corner: int):
        self.corner = corner
        self.m0, self.m1, self.m2 = _blend_coefficients(A, e_in, B, e_out, a)
        K = 8
        edges, S = self._table(K)
        while K < 4096:
            edges2, S2 = self._table(2 * K)
            change = float(np.max(np.abs(S2[::2] - S)))
            edges, S, K = edges2, S2, 2 * K
            if change <= 4e-15 * S2[-1]:
                break
        self.table_change = change
        self.K, self.edges, self.S = K, edges, S
        self.length = float(S[-1])
        self.peak_curvature = _peak_curvature(self.m1, self.m2)

    def _speeds(self, w):
        return np.linalg.norm(_poly(self.m1, w), axis=1)

    def _table(self, K):
        edges = np.linspace(0.0, 1.0, K + 1)
        nodes = edges[:-1, None] + (0.5 / K) * (_GL_X[None, :] + 1.0)
        pieces = (0.5 / K) * (self._speeds(nodes.ravel()).reshape(K, -1) @ _GL_W)
        return edges, np.concatenate([[0.0], np.cumsum(pieces)])

    def arc(self, w: float) -> float:
        """S(w) = S_j + (h/2) sum_k W_k |q'(w_j + h (x_k + 1)/2)|, h = w - w_j."""
        j = min(max(int(w * self.K), 0), self.K - 1)
        h = w - self.edges[j]
        if h == 0.0:
            return float(self.S[j])
        return float(self.S[j] + 0.5 * h * (_GL_W @ self._speeds(self.edges[j] + 0.5 * h * (_GL_X + 1.0))))

    def w_of_s(self, s: float) -> float:
        s = min(max(s, 0.0), self.length)
        j = int(np.clip(np.searchsorted(self.S, s, side="right") - 1, 0, self.K - 1))
        lo, hi = float(self.edges[j]), float(self.edges[j + 1])
        w = lo + (hi - lo) * (s - self.S[j]) / (self.S[j + 1] - self.S[j])
        for _ in range(60):
            r = self.arc(w) - s
            if r == 0.0:
                break
            if r > 0.0:
                hi = w
            else:
                lo = w
            w_new = w - r / float(np.linalg.norm(_horner(self.m1, w)))
            if not lo <= w_new <= hi:
                w_new = 0.5 * (lo + hi)
            step, w = w_new - w, w_new
            if abs(step) < 1e-13:
                break
        return w

    def eval(self, s):
        """g = q(w(s)), g' = q'/|q'| = T, g'' = (q'' - (q'' . T) T) / |q'|^2."""
        w = self.w_of_s(s)
        q, q1, q2 = _horner(self.m0, w), _horner(self.m1, w), _horner(self.m2, w)
        sp = float(np.linalg.norm(q1))
        T = q1 / sp
        return q, T, (q2 - (q2 @ T) * T) / sp**2


def _polygon(waypoints) -> np.ndarray:
    """The waypoints as an n x 2 array of finite numbers, n >= 3 (ValueError otherwise)."""
    try:
        P = np.asarray(waypoints, float)
    except (TypeError, ValueError):
        raise ValueError(f"waypoints = {waypoints!r} is out of range: allowed a list of (u, v) pairs") from None
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 3:
        raise ValueError(f"waypoints has shape {P.shape}: allowed at least 3 (u, v) pairs, shape (n >= 3, 2)")
    if not np.all(np.isfinite(P)):
        raise ValueError(f"waypoints = {P.tolist()} is out of range: allowed finite numbers")
    return P


def _corners(P: np.ndarray, r: float):
    """(e, L, turns, d) of the closed polygon P with blends of radius r: the segments' unit
    directions e_i and lengths L_i, the corners' turns theta_i and tangent distances
    d_i = r tan(|theta_i| / 2). ValueError for coinciding waypoints, a turn of 179 deg or more,
    or blends overlapping on a segment."""
    n = len(P)
    E = np.roll(P, -1, axis=0) - P
    L = np.linalg.norm(E, axis=1)
    for i in range(n):
        if not L[i] > 1e-12 * L.max():
            raise ValueError(f"waypoints {i} and {(i + 1) % n} coincide ({P[i].tolist()}): allowed distinct "
                             "consecutive waypoints (the polygon closes itself: do not repeat the first at the end)")
    e = E / L[:, None]
    turns = np.array([math.atan2(e[i - 1, 0] * e[i, 1] - e[i - 1, 1] * e[i, 0], e[i - 1] @ e[i])
                      for i in range(n)])
    for i in range(n):
        if abs(turns[i]) >= math.radians(_MAX_TURN_DEG):
            raise ValueError(f"corner {i} at {P[i].tolist()} turns by {math.degrees(turns[i]):.3f} deg: "
                             f"allowed |turn| < {_MAX_TURN_DEG} deg")
    d = np.where(np.abs(turns) < 1e-12, 0.0, r * np.tan(np.abs(turns) / 2.0))
    for i in range(n):
        k = (i + 1) % n
        if d[i] + d[k] > L[i] * (1.0 + 1e-12):
            raise ValueError(
                f"blend_radius = {r!r}: the blends at corners {i} and {k} overlap on segment {i} "
                f"(waypoint {i} -> {k}, length {L[i]:.6g} m): they take d_{i} + d_{k} = {d[i]:.6g} + "
                f"{d[k]:.6g} = {d[i] + d[k]:.6g} m; allowed d_{i} + d_{k} <= {L[i]:.6g} m "
                f"(d = blend_radius tan(|turn| / 2); reduce blend_radius)")
    return e, L, turns, d


def _polyline_pieces(P: np.ndarray, e, L, turns, d) -> list:
    """The pieces in path order: half of segment 0's straight part from its middle, then each
    corner's blend (`_Blend`, alpha by `_best_alpha`) and the next segment's straight part, and
    the other half of segment 0's."""
    n = len(P)
    straight = np.maximum(L - d - np.roll(d, -1), 0.0)
    pieces: list = []

    def line(p, ei, length):
        if length > 0.0:
            pieces.append(_Line(p, ei, length))

    start = 0.5 * ((P[0] + d[0] * e[0]) + (P[1] - d[1] * e[0]))
    line(start, e[0], 0.5 * straight[0])
    for k in range(1, n + 1):
        i = k % n
        if d[i] > 0.0:
            alpha = _best_alpha(abs(turns[i]))
            pieces.append(_Blend(P[i] - d[i] * e[i - 1], e[i - 1], P[i] + d[i] * e[i], e[i], alpha * d[i], i))
        if k < n:
            line(P[i] + d[i] * e[i], e[i], straight[i])
    line(P[0] + d[0] * e[0], e[0], 0.5 * straight[0])
    return pieces


class PolylineCurve(Curve):
    """A closed polygon P_0 .. P_{n-1} (P_{n-1} joins P_0), corners rounded G2, at constant speed.

    Segment i runs P_i -> P_{i+1} (unit e_i, length L_i); corner i, at P_i, turns by
    theta_i = atan2(e_{i-1} x e_i, e_{i-1} . e_i).

    blend_radius r: the blend of corner i leaves segment i-1 at A_i = P_i - d_i e_{i-1} and joins
    segment i at B_i = P_i + d_i e_i, d_i = r tan(|theta_i| / 2): the tangent points of a circular
    fillet of radius r. In between, the quintic Bezier through A, A + a e_{i-1}, A + 2a e_{i-1},
    B - 2a e_i, B - a e_i, B: tangent along the segments and curvature 0 at both ends, so
    position, unit tangent and curvature are continuous (G2); it lies in the triangle A_i P_i B_i
    (a <= d_i / 2). a = alpha d_i, alpha in [0.01, 0.5] chosen per corner to minimise the blend's
    peak curvature: 1.13 / r to 1.18 / r for every allowed turn (a fillet's is 1 / r).
    A corner turning by < 1e-12 rad is not blended.

    Arc length: c(psi) = g(s), s = length psi / (2 pi) (psi mod 2 pi). On a blend w(s) inverts the
    Gauss-Legendre arc-length table by Newton (`_Blend`); then g' = q'/|q'| is a unit vector, so
    |c'| = length / (2 pi) to rounding, and c'' = (length / 2 pi)^2 (q'' - (q'' . g') g') / |q'|^2.
    The quadrature and the inversion are good to ~1e-15 of the blend's length.

    psi = 0 is the middle of the straight piece of segment 0, (P_0 + d_0 e_0 + P_1 - d_1 e_0) / 2
    (the middle of segment 0 when d_0 = d_1); the path then runs P_1, P_2, ...

    `blend_phases`: per blend, in path order, (corner i, psi where it starts, psi where it ends).
    `max_curvature`: the largest |curvature| [1/m] along the curve (0 on the straight pieces).

    Refused (ValueError): fewer than 3 waypoints, coinciding consecutive waypoints (also the last
    and the first: do not repeat P_0 at the end), |theta_i| >= 179 deg, blends overlapping on a
    segment (d_i + d_{i+1} > L_i).
    """

    def __init__(self, waypoints, blend_radius: float):
        P = _polygon(waypoints)
        positive(blend_radius, "blend_radius")
        r = float(blend_radius)
        e, L, turns, d = _corners(P, r)
        pieces = _polyline_pieces(P, e, L, turns, d)
        self.waypoints, self.blend_radius, self.turns, self.tangent_distances = P, r, turns, d
        self._pieces = pieces
        lengths = np.array([p.length for p in pieces])
        self._starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        self.length = float(lengths.sum())
        to_psi = TWO_PI / self.length
        self.blend_phases = tuple((p.corner, s0 * to_psi, (s0 + p.length) * to_psi)
                                  for p, s0 in zip(pieces, self._starts) if p.kind == "blend")
        self.max_curvature = max((p.peak_curvature for p in pieces if p.kind == "blend"), default=0.0)

    def at(self, psi):
        s = self.length * (float(psi) % TWO_PI) / TWO_PI
        k = int(np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._pieces) - 1))
        g, g1, g2 = self._pieces[k].eval(s - self._starts[k])
        v = self.length / TWO_PI
        return g, v * g1, v * v * g2

    def at_many(self, psi):
        """The straight pieces at once; each blend one phase at a time (its arc length inverted
        by Newton)."""
        s = self.length * (np.asarray(psi, float) % TWO_PI) / TWO_PI
        piece = np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0, len(self._pieces) - 1)
        g, g1, g2 = (np.empty((len(s), 2)) for _ in range(3))
        for k, pc in enumerate(self._pieces):
            rows = np.flatnonzero(piece == k)
            ds = s[rows] - self._starts[k]
            if pc.kind == "line":
                g[rows], g1[rows], g2[rows] = pc.p + ds[:, None] * pc.e, pc.e, 0.0
            else:
                for i, d in zip(rows, ds):
                    g[i], g1[i], g2[i] = pc.eval(d)
        v = self.length / TWO_PI
        return g, v * g1, v * v * g2
