"""The constraint's second order (SPEC section 3): Jdot_h, Ldot and Ldot w, for (P-8).

qddot = L theta1ddot + Ldot theta1dot (P-8), Ldot the time derivative of L(q(t)) along
qdot = L(q) theta1dot. Only L's q2 row moves: l = -j1 / j2 (j1 = dh/dtheta1, j2 = dh/dq2), so
ldot = -(j1dot j2 - j1 j2dot) / j2^2, with Jdot_h w = (H J_D qdot) . (J_D w) + g . (Jdot_D(qdot) w):
the surface's curvature (H the Hessian of phi) and the arm's, the latter exact by polarisation
of the bias acceleration B(v) = Jdot_D(v) v. The functions take the `ConstraintEval` at q;
docs/kinematics.md has the derivation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..common.arm import THETA1_INDEX
from .constraint_eval import _THETA1, THETA2_INDEX, q_of
from .screw import point_bias_accelerations


def point_biases(e, velocities) -> np.ndarray:
    """Jdot_D(q, v) v in the world frame for each row v of velocities (k x 5), in closed form from
    the pose and Jacobian of the evaluation e at q."""
    return point_bias_accelerations(e.p_WD, e.J_W, np.atleast_2d(np.asarray(velocities, float)))


def curvature_term(surface, e, v: np.ndarray, W: np.ndarray) -> np.ndarray:
    """(H J_D v) . (J_D w) for each column w of W: a curved surface's share of Jdot_h w."""
    H = surface.hessian(e.p_WD)
    return (H @ (e.J_D @ v)) @ (e.J_D @ W)


def jdot_h(e, v: np.ndarray, curvature) -> np.ndarray:
    """d/dt J_h at e along qdot = v, 1x5: the arm's part g^T Jdot_D by polarisation of the bias
    acceleration, plus curvature(e, v, I) (`curvature_term`, or zeros on a plane)."""
    out = np.zeros((1, 5))
    E = np.eye(5)
    b = point_biases(e, np.vstack([v + E, v - E])) @ e.g
    out[0] = (b[:5] - b[5:]) / 4.0 + curvature(e, v, E)
    return out


def ldot_of(j: np.ndarray, jdot: np.ndarray) -> np.ndarray:
    """Ldot (5x4) from the rows J_h (j) and Jdot_h (jdot): the q2 row
    -(j1dot j2 - j1 j2dot) / j2^2, the others zero (P-8)."""
    j1, j2 = j[THETA1_INDEX], j[THETA2_INDEX]
    Ldot = np.zeros((5, 4))
    Ldot[THETA2_INDEX, :] = -(jdot[THETA1_INDEX] * j2 - j1 * jdot[THETA2_INDEX]) / j2**2
    return Ldot


def ldot_times(e, theta1dot, w, curvature) -> np.ndarray:
    """Ldot(q, theta1dot) @ w (5,) at e from 4 bias accelerations: with v = L theta1dot and
    u = w embedded in q (0 at q2), j1dot . w = Jdot_h(v) u and j2dot = Jdot_h(v) e_2, each the
    arm's part by polarisation plus curvature(e, v, [u, e_2])."""
    v = e.L @ np.asarray(theta1dot, float)
    u = q_of(w, 0.0)
    e2 = np.zeros(5)
    e2[THETA2_INDEX] = 1.0
    b = point_biases(e, np.vstack([v + u, v - u, v + e2, v - e2])) @ e.g
    j1dot_w = (b[0] - b[1]) / 4.0
    j2dot = (b[2] - b[3]) / 4.0
    surface_share = curvature(e, v, np.column_stack([u, e2]))
    j1dot_w += surface_share[0]
    j2dot += surface_share[1]
    j = e.J_h[0]
    j2 = j[THETA2_INDEX]
    j1_w = float(j[THETA1_INDEX] @ np.asarray(w, float))
    out = np.zeros(5)
    out[THETA2_INDEX] = -(j1dot_w * j2 - j1_w * j2dot) / j2**2
    return out


@njit(cache=True)
def ldot_times_plane(p_WD, J_W, L, J_h, g, theta1dot, w):
    """`ldot_times` on a plane (no curvature term), from the kinematics at q, in one compiled
    call: the adaptive loop's hot path."""
    n = J_W.shape[1]
    V = np.zeros((4, n))  # the polarisation's velocities: v + u, v - u, v + e2, v - e2
    for r in range(n):
        v = 0.0
        for c in range(L.shape[1]):
            v += L[r, c] * theta1dot[c]
        V[0, r] = V[1, r] = V[2, r] = V[3, r] = v
    j1_w = 0.0
    for c, i in enumerate(_THETA1):
        V[0, i] += w[c]
        V[1, i] -= w[c]
        j1_w += J_h[i] * w[c]
    V[2, THETA2_INDEX] += 1.0
    V[3, THETA2_INDEX] -= 1.0
    B = point_bias_accelerations(p_WD, J_W, V)
    b = np.empty(4)
    for k in range(4):
        b[k] = B[k, 0] * g[0] + B[k, 1] * g[1] + B[k, 2] * g[2]
    j1dot_w = (b[0] - b[1]) / 4.0
    j2dot = (b[2] - b[3]) / 4.0
    j2 = J_h[THETA2_INDEX]
    out = np.zeros(n)
    out[THETA2_INDEX] = -(j1dot_w * j2 - j1_w * j2dot) / j2**2
    return out
