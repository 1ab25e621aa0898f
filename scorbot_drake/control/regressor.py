"""The inverse-dynamics regressor of a serial chain of revolute joints, compiled (numba).

    tau = Y_id(q, v, vdot; a_0) pi,   pi = [pi_1 .. pi_n], pi_i = [m, m c (3), Ixx, Iyy, Izz, Ixy, Ixz, Iyz]

each link's 10 parameters in its body frame B_i about its origin (Drake's form of a spatial
inertia, scorbot_drake/control/adaptive.py). The recursion is Newton-Euler's (Lynch and Park, "Modern
Robotics", 2017, section 8.3; Atkeson, An and Hollerbach, "Estimation of inertial parameters of
manipulator loads and links", IJRR 1986, for the regressor form):

- the twist of link i in the space frame, V_i = sum_{j <= i} S_j' qdot_j, and its derivative
  A_i = a_0 + sum_{j <= i} (S_j' vdot_j + [V_{j-1}, S_j'] qdot_j), with S_j' = (w_j', -w_j' x p_j')
  the joint's screw moved by the joints before it and a_0 = (0, -g) the base's acceleration
  that puts gravity in (the usual trick);
- both re-expressed in B_i (V_b = Ad_{T_bs} V_i, A_b = Ad_{T_bs} A_i), the link's wrench about
  Bo in B_i is linear in pi_i:
      f = m (a + w x v) + wdot x (m c) + w x (w x m c)
      n = I wdot + w x (I w) + (m c) x (a + w x v)
  with (w, v) = V_b, (wdot, a) = A_b, I the inertia about Bo;
- joint j's torque is its screw in B_i dotted with every outboard link's wrench.

`ChainRegressor` takes the chain from the Drake plant (the joints' axes and points at q = 0 as
in scorbot_drake/model/screw.py, and each link's body pose at q = 0), so it is the URDF's; the tests
hold Y pi to Drake's CalcInverseDynamics.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..model.screw import chain_poses, compose


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def link_frames(q, axes, points, R_B0, p_B0):
    """S (n x 6), the joints' moved screws, and each link's body pose at q (R (n x 3 x 3),
    p (n x 3)) from its pose at q = 0."""
    S, R, t = chain_poses(q, axes, points)
    n = q.shape[0]
    R_link = np.empty((n, 3, 3))
    p_link = np.empty((n, 3))
    for i in range(n):
        R_link[i], p_link[i] = compose(R[i], t[i], R_B0[i], p_B0[i])
    return S, R_link, p_link


@njit(cache=True)
def _in_body(R, p, V, out):
    """A twist (or its derivative) V = (w, v) of the space frame, in the body frame at (R, p):
    (R^T w, R^T (v + w x p)), into out (6)."""
    u0 = V[3] + V[1] * p[2] - V[2] * p[1]
    u1 = V[4] + V[2] * p[0] - V[0] * p[2]
    u2 = V[5] + V[0] * p[1] - V[1] * p[0]
    for c in range(3):
        out[c] = R[0, c] * V[0] + R[1, c] * V[1] + R[2, c] * V[2]
        out[3 + c] = R[0, c] * u0 + R[1, c] * u1 + R[2, c] * u2


@njit(cache=True)
def _sym_times(k, x, out):
    """E_k x for the k-th inertia parameter's basis matrix E_k (Ixx, Iyy, Izz, Ixy, Ixz, Iyz)."""
    out[0] = out[1] = out[2] = 0.0
    if k < 3:
        out[k] = x[k]
    elif k == 3:
        out[0], out[1] = x[1], x[0]
    elif k == 4:
        out[0], out[2] = x[2], x[0]
    else:
        out[1], out[2] = x[2], x[1]


@njit(cache=True, inline="always")
def _link_motions(S, R_link, p_link, v, vdot, V, A, Vb, Ab):
    """Each link's twist and its derivative in its body frame, into the rows of Vb and Ab (n x 6),
    by the outward recursion V_i = V_{i-1} + S_i' v_i, A_i = A_{i-1} + S_i' vdot_i + [V_{i-1}, S_i'] v_i;
    V and A (6) hold the base's (V = 0, A = (0, a_0)) on entry. Inlined (numba IR) into
    `add_id_regressor`, whose machine code is then that of one function."""
    for i in range(S.shape[0]):
        # The bracket [V_{i-1}, S_i'] = (w x w2, w x v2 + v x w2).
        w, u = V[:3], V[3:]
        s_w, s_v = S[i, :3], S[i, 3:]
        A[0] += S[i, 0] * vdot[i] + (w[1] * s_w[2] - w[2] * s_w[1]) * v[i]
        A[1] += S[i, 1] * vdot[i] + (w[2] * s_w[0] - w[0] * s_w[2]) * v[i]
        A[2] += S[i, 2] * vdot[i] + (w[0] * s_w[1] - w[1] * s_w[0]) * v[i]
        A[3] += S[i, 3] * vdot[i] + (w[1] * s_v[2] - w[2] * s_v[1] + u[1] * s_w[2] - u[2] * s_w[1]) * v[i]
        A[4] += S[i, 4] * vdot[i] + (w[2] * s_v[0] - w[0] * s_v[2] + u[2] * s_w[0] - u[0] * s_w[2]) * v[i]
        A[5] += S[i, 5] * vdot[i] + (w[0] * s_v[1] - w[1] * s_v[0] + u[0] * s_w[1] - u[1] * s_w[0]) * v[i]
        for k in range(6):
            V[k] += S[i, k] * v[i]
        _in_body(R_link[i], p_link[i], V, Vb[i])
        _in_body(R_link[i], p_link[i], A, Ab[i])


@njit(cache=True)
def add_id_regressor(S, R_link, p_link, v, vdot, a0_linear, scale, Y):
    """Y (n x 10 n) += scale Y_id at (v, vdot) with base acceleration (0, a0_linear), the chain
    at the q of `link_frames`: Y_id pi = M(q) vdot + c(q, v) - tau_g(q) for a0 = -g."""
    n = S.shape[0]
    V = np.zeros(6)  # twist of the link before, space frame
    A = np.zeros(6)
    A[3:] = a0_linear
    Vb = np.empty((n, 6))  # each link's twist and its derivative, in its body frame
    Ab = np.empty((n, 6))
    _link_motions(S, R_link, p_link, v, vdot, V, A, Vb, Ab)
    Phi = np.empty((6, 10))
    Xb = np.empty(6)
    acc = np.empty(3)
    tmp = np.empty(3)
    Ew = np.empty(3)
    Edw = np.empty(3)
    for i in range(n):
        wb, vb, dwb, ab = Vb[i, :3], Vb[i, 3:], Ab[i, :3], Ab[i, 3:]
        wx, wy, wz = wb[0], wb[1], wb[2]
        dwx, dwy, dwz = dwb[0], dwb[1], dwb[2]
        _cross(wb, vb, tmp)
        for k in range(3):
            acc[k] = ab[k] + tmp[k]  # a + w x v: the acceleration of Bo
        # Phi (6 x 10): [n; f] = Phi pi_i.
        Phi[:, :] = 0.0
        for k in range(3):
            Phi[3 + k, 0] = acc[k]
        # f from m c: wdot x mc + w x (w x mc) = ([wdot]x + [w]x [w]x) mc
        Phi[3, 1], Phi[3, 2], Phi[3, 3] = -(wy * wy + wz * wz), wx * wy - dwz, wx * wz + dwy
        Phi[4, 1], Phi[4, 2], Phi[4, 3] = wx * wy + dwz, -(wx * wx + wz * wz), wy * wz - dwx
        Phi[5, 1], Phi[5, 2], Phi[5, 3] = wx * wz - dwy, wy * wz + dwx, -(wx * wx + wy * wy)
        # n from m c: mc x acc = -[acc]x mc
        Phi[0, 2], Phi[0, 3] = acc[2], -acc[1]
        Phi[1, 1], Phi[1, 3] = -acc[2], acc[0]
        Phi[2, 1], Phi[2, 2] = acc[1], -acc[0]
        # n from I: I wdot + w x (I w), I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]].
        for k in range(6):
            _sym_times(k, wb, Ew)
            _sym_times(k, dwb, Edw)
            _cross(wb, Ew, tmp)
            for r in range(3):
                Phi[r, 4 + k] = Edw[r] + tmp[r]
        # tau_j += scale (S_j' in B_i) . Phi pi_i for every joint j <= i.
        for j in range(i + 1):
            _in_body(R_link[i], p_link[i], S[j], Xb)
            for col in range(10):
                acc_col = 0.0
                for r in range(6):
                    acc_col += Xb[r] * Phi[r, col]
                Y[j, 10 * i + col] += scale * acc_col


@njit(cache=True)
def christoffel_regressor(q, qdot, qr_dot, qr_ddot, axes, points, R_B0, p_B0, gravity, Y):
    """Y[:, :10 n] = Y_links(q, qdot, qr_dot, qr_ddot) (`ChainRegressor.christoffel`), in one call;
    Y's other columns are left as they are."""
    n = q.shape[0]
    S, R_link, p_link = link_frames(q, axes, points, R_B0, p_B0)  # once for both terms
    v = np.empty(n)
    for j in range(n):
        v[j] = 0.5 * (qdot[j] + qr_dot[j])
    add_id_regressor(S, R_link, p_link, v, qr_ddot, -gravity, 1.0, Y)
    for j in range(n):
        v[j] = 0.5 * (qdot[j] - qr_dot[j])
    add_id_regressor(S, R_link, p_link, v, np.zeros(n), np.zeros(3), -1.0, Y)


class ChainRegressor:
    """Y_id of the arm's links (n x 10 n), read from a Drake plant's joints and bodies at q = 0."""

    def __init__(self, plant, joint_names, body_names):
        from ..model.screw import ScrewChain

        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, np.zeros(plant.num_positions()))
        chain = ScrewChain.from_plant(plant, joint_names, plant.world_frame())
        self.axes, self.points = chain.axes, chain.points
        poses = [plant.GetBodyByName(name).body_frame().CalcPoseInWorld(ctx) for name in body_names]
        self.R_B0 = np.array([X.rotation().matrix() for X in poses])
        self.p_B0 = np.array([X.translation() for X in poses])
        self.gravity = np.asarray(plant.gravity_field().gravity_vector(), float).copy()
        self.n = len(joint_names)

    def christoffel(self, q, qdot, qr_dot, qr_ddot) -> np.ndarray:
        """Y_links with Y_links pi = M qr_ddot + C(q, qdot) qr_dot + G(q), C the Christoffel form:
        by polarisation, Y_id(q, v1, qr_ddot; -g) - Y_id(q, v2, 0; 0), v1,2 = (qdot +- qr_dot) / 2."""
        return self.christoffel_into(q, qdot, qr_dot, qr_ddot, np.zeros((self.n, 10 * self.n)))

    def christoffel_into(self, q, qdot, qr_dot, qr_ddot, Y: np.ndarray) -> np.ndarray:
        """Adds Y_links into the first 10 n columns of Y (zeros there) and returns Y."""
        christoffel_regressor(np.asarray(q, float), np.asarray(qdot, float), np.asarray(qr_dot, float),
                              np.asarray(qr_ddot, float), self.axes, self.points, self.R_B0, self.p_B0, self.gravity, Y)
        return Y
