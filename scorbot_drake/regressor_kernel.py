"""The inverse-dynamics regressor of a serial chain of revolute joints, compiled (numba).

    tau = Y_id(q, v, vdot; a_0) pi,   pi = [pi_1 .. pi_n], pi_i = [m, m c (3), Ixx, Iyy, Izz, Ixy, Ixz, Iyz]

each link's 10 parameters in its body frame B_i about its origin (Drake's form of a spatial
inertia, scorbot_drake/adaptive.py). The recursion is Newton-Euler's (Lynch and Park, "Modern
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
in scorbot_drake/screw.py, and each link's body pose at q = 0), so it is the URDF's; the tests
hold Y pi to Drake's CalcInverseDynamics.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .screw import rotation_about


@njit(cache=True)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def id_regressor(q, v, vdot, a0_linear, axes, points, R_B0, p_B0, Y):
    """Y (n x 10 n) += the inverse-dynamics regressor at (q, v, vdot), base acceleration
    (0, a0_linear) in the world: Y pi = M(q) vdot + c(q, v) - tau_g(q) for a0 = -g."""
    n = q.shape[0]
    R = np.eye(3)
    t = np.zeros(3)
    Ri = np.empty((3, 3))
    Rn = np.empty((3, 3))
    d = np.empty(3)
    tmp = np.empty(3)
    S = np.empty((n, 6))  # the moved screws S_j' (angular; linear), space frame
    V = np.zeros(6)  # twist of the link before, space frame
    A = np.zeros(6)
    A[3:] = a0_linear
    R_link = np.empty((n, 3, 3))
    p_link = np.empty((n, 3))
    V_link = np.empty((n, 6))
    A_link = np.empty((n, 6))
    for i in range(n):
        w, p = axes[i], points[i]
        for r in range(3):
            S[i, r] = R[r, 0] * w[0] + R[r, 1] * w[1] + R[r, 2] * w[2]
            d[r] = R[r, 0] * p[0] + R[r, 1] * p[1] + R[r, 2] * p[2] + t[r]  # the moved point
        _cross(d, S[i, :3], tmp)  # -w' x p' = p' x w'
        S[i, 3:] = tmp
        # A_i = A_{i-1} + S_i' vdot_i + [V_{i-1}, S_i'] qdot_i, the bracket (w x w2, w x v2 + v x w2).
        bw = np.empty(3)
        bv = np.empty(3)
        _cross(V[:3], S[i, :3], bw)
        _cross(V[:3], S[i, 3:], bv)
        _cross(V[3:], S[i, :3], tmp)
        for k in range(3):
            A[k] += S[i, k] * vdot[i] + bw[k] * v[i]
            A[3 + k] += S[i, 3 + k] * vdot[i] + (bv[k] + tmp[k]) * v[i]
        for k in range(6):
            V[k] += S[i, k] * v[i]
        # The pose after joint i: T <- T exp([S_i] q_i) (about the zero-configuration axis).
        rotation_about(w, q[i], Ri)
        for r in range(3):
            d[r] = p[r] - (Ri[r, 0] * p[0] + Ri[r, 1] * p[1] + Ri[r, 2] * p[2])
        for r in range(3):
            t[r] += R[r, 0] * d[0] + R[r, 1] * d[1] + R[r, 2] * d[2]
            for c in range(3):
                Rn[r, c] = R[r, 0] * Ri[0, c] + R[r, 1] * Ri[1, c] + R[r, 2] * Ri[2, c]
        R[:, :] = Rn
        # Link i's body pose T_sb = T M_i.
        for r in range(3):
            p_link[i, r] = R[r, 0] * p_B0[i, 0] + R[r, 1] * p_B0[i, 1] + R[r, 2] * p_B0[i, 2] + t[r]
            for c in range(3):
                R_link[i, r, c] = R[r, 0] * R_B0[i, 0, c] + R[r, 1] * R_B0[i, 1, c] + R[r, 2] * R_B0[i, 2, c]
        V_link[i] = V
        A_link[i] = A
    Xb = np.empty(6)
    for i in range(n):
        Rb = R_link[i]
        pb = p_link[i]
        # (w, v), (wdot, a) in B_i: w_b = R^T w, v_b = R^T (v + w x p).
        wv = np.empty(12)
        for src in range(2):
            src_vec = V_link[i] if src == 0 else A_link[i]
            _cross(src_vec[:3], pb, tmp)
            for c in range(3):
                wv[6 * src + c] = Rb[0, c] * src_vec[0] + Rb[1, c] * src_vec[1] + Rb[2, c] * src_vec[2]
                wv[6 * src + 3 + c] = (Rb[0, c] * (src_vec[3] + tmp[0]) + Rb[1, c] * (src_vec[4] + tmp[1])
                                       + Rb[2, c] * (src_vec[5] + tmp[2]))
        wx, wy, wz = wv[0], wv[1], wv[2]
        vb = wv[3:6]
        dwx, dwy, dwz = wv[6], wv[7], wv[8]
        ab = wv[9:12]
        # a + w x v: the acceleration of Bo.
        acc = np.empty(3)
        _cross(wv[0:3], vb, tmp)
        for k in range(3):
            acc[k] = ab[k] + tmp[k]
        # Phi (6 x 10): [n; f] = Phi pi_i.
        Phi = np.zeros((6, 10))
        for k in range(3):
            Phi[3 + k, 0] = acc[k]
        # f from m c: wdot x mc + w x (w x mc) = ([wdot]x + [w]x [w]x) mc
        K = np.array([[0.0, -dwz, dwy], [dwz, 0.0, -dwx], [-dwy, dwx, 0.0]])
        W = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
        for r in range(3):
            for c in range(3):
                WW = W[r, 0] * W[0, c] + W[r, 1] * W[1, c] + W[r, 2] * W[2, c]
                Phi[3 + r, 1 + c] = K[r, c] + WW
        # n from m c: mc x acc = -[acc]x mc
        Phi[0, 2], Phi[0, 3] = acc[2], -acc[1]
        Phi[1, 1], Phi[1, 3] = -acc[2], acc[0]
        Phi[2, 1], Phi[2, 2] = acc[1], -acc[0]
        # n from I: I wdot + w x (I w), I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]].
        for k in range(6):
            E = np.zeros((3, 3))
            if k == 0:
                E[0, 0] = 1.0
            elif k == 1:
                E[1, 1] = 1.0
            elif k == 2:
                E[2, 2] = 1.0
            elif k == 3:
                E[0, 1] = E[1, 0] = 1.0
            elif k == 4:
                E[0, 2] = E[2, 0] = 1.0
            else:
                E[1, 2] = E[2, 1] = 1.0
            Ew = np.empty(3)
            for r in range(3):
                Ew[r] = E[r, 0] * wx + E[r, 1] * wy + E[r, 2] * wz
            _cross(wv[0:3], Ew, tmp)
            for r in range(3):
                Phi[r, 4 + k] = E[r, 0] * dwx + E[r, 1] * dwy + E[r, 2] * dwz + tmp[r]
        # tau_j += (S_j' in B_i) . Phi pi_i for every joint j <= i.
        for j in range(i + 1):
            _cross(S[j, :3], pb, tmp)
            for c in range(3):
                Xb[c] = Rb[0, c] * S[j, 0] + Rb[1, c] * S[j, 1] + Rb[2, c] * S[j, 2]
                Xb[3 + c] = Rb[0, c] * (S[j, 3] + tmp[0]) + Rb[1, c] * (S[j, 4] + tmp[1]) + Rb[2, c] * (S[j, 5] + tmp[2])
            for col in range(10):
                acc_col = 0.0
                for r in range(6):
                    acc_col += Xb[r] * Phi[r, col]
                Y[j, 10 * i + col] += acc_col


class ChainRegressor:
    """Y_id of the arm's links (n x 10 n), read from a Drake plant's joints and bodies at q = 0."""

    def __init__(self, plant, joint_names, body_names):
        from .screw import ScrewChain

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
        q, qdot, qr_dot = np.asarray(q, float), np.asarray(qdot, float), np.asarray(qr_dot, float)
        Y = np.zeros((self.n, 10 * self.n))
        id_regressor(q, 0.5 * (qdot + qr_dot), np.asarray(qr_ddot, float), -self.gravity, self.axes, self.points,
                     self.R_B0, self.p_B0, Y)
        Y2 = np.zeros((self.n, 10 * self.n))
        id_regressor(q, 0.5 * (qdot - qr_dot), np.zeros(self.n), np.zeros(3), self.axes, self.points,
                     self.R_B0, self.p_B0, Y2)
        return Y - Y2
