"""Forward kinematics and Jacobians of the arm as a product of exponentials, compiled.

A serial chain of revolute joints is fixed by each joint's axis w_i and a point p_i on it, both
in the world at q = 0, and the pose M = X_WD(0) of the tool-tip frame D (Lynch and Park,
"Modern Robotics", 2017, sections 4.1 and 5.1):

    X_WD(q) = exp([S_1] q_1) ... exp([S_5] q_5) M,   S_i = (w_i, -w_i x p_i)

and the i-th column of the geometric Jacobian of point D, measured and expressed in the world,
is (w_i', w_i' x (p_WD - p_i')), with w_i', p_i' the axis and its point moved by the joints
before it. `ScrewChain.from_plant` reads w_i, p_i and M from the Drake plant itself, so the
chain is the URDF's and cannot drift from it; tests/test_kinematics.py holds it to Drake's
CalcJacobianSpatialVelocity and CalcPoseInWorld at random q to 1e-12.

Compiled (numba, explicit loops, no Python objects inside) for the controller's once-per-step
h, J_h, L and J_b (why, and what it costs against Drake's calls: docs/performance.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(cache=True)
def rotation_about(w, angle, out):
    """Rodrigues: the rotation by angle about the unit axis w, into out (3x3)."""
    c, s = np.cos(angle), np.sin(angle)
    k = 1.0 - c
    x, y, z = w[0], w[1], w[2]
    out[0, 0] = c + k * x * x
    out[0, 1] = k * x * y - s * z
    out[0, 2] = k * x * z + s * y
    out[1, 0] = k * x * y + s * z
    out[1, 1] = c + k * y * y
    out[1, 2] = k * y * z - s * x
    out[2, 0] = k * x * z - s * y
    out[2, 1] = k * y * z + s * x
    out[2, 2] = c + k * z * z


@njit(cache=True)
def chain_poses(q, axes, points):
    """The chain at q, joint by joint: S (n x 6), each joint's screw moved by the joints before it,
    (w_i', p_i' x w_i') in the world; R (n x 3 x 3) and t (n x 3), the motion
    exp([S_1] q_1) ... exp([S_i] q_i) after joint i (each factor a rotation by q_i about the
    axis w_i through p_i: (Ri, p_i - Ri p_i))."""
    n = q.shape[0]
    S = np.empty((n, 6))
    R_all = np.empty((n, 3, 3))
    t_all = np.empty((n, 3))
    R = np.eye(3)
    t = np.zeros(3)
    Ri = np.empty((3, 3))
    Rn = np.empty((3, 3))
    d = np.empty(3)
    for i in range(n):
        w, p = axes[i], points[i]
        for r in range(3):
            S[i, r] = R[r, 0] * w[0] + R[r, 1] * w[1] + R[r, 2] * w[2]
            d[r] = R[r, 0] * p[0] + R[r, 1] * p[1] + R[r, 2] * p[2] + t[r]  # p_i'
        S[i, 3] = d[1] * S[i, 2] - d[2] * S[i, 1]
        S[i, 4] = d[2] * S[i, 0] - d[0] * S[i, 2]
        S[i, 5] = d[0] * S[i, 1] - d[1] * S[i, 0]
        rotation_about(w, q[i], Ri)
        for r in range(3):
            d[r] = p[r] - (Ri[r, 0] * p[0] + Ri[r, 1] * p[1] + Ri[r, 2] * p[2])
        for r in range(3):
            t[r] += R[r, 0] * d[0] + R[r, 1] * d[1] + R[r, 2] * d[2]
            for c in range(3):
                Rn[r, c] = R[r, 0] * Ri[0, c] + R[r, 1] * Ri[1, c] + R[r, 2] * Ri[2, c]
        R[:, :] = Rn
        R_all[i] = R
        t_all[i] = t
    return S, R_all, t_all


@njit(cache=True)
def compose(R, t, R_M, p_M):
    """(R R_M, R p_M + t): a frame's pose at q from its pose M at q = 0 and the motion (R, t)."""
    R_out = np.empty((3, 3))
    p_out = np.empty(3)
    for r in range(3):
        p_out[r] = R[r, 0] * p_M[0] + R[r, 1] * p_M[1] + R[r, 2] * p_M[2] + t[r]
        for c in range(3):
            R_out[r, c] = R[r, 0] * R_M[0, c] + R[r, 1] * R_M[1, c] + R[r, 2] * R_M[2, c]
    return R_out, p_out


@njit(cache=True)
def pose(q, axes, points, R_M, p_M):
    """(R_WD (3x3), p_WD (3)): the pose of D alone at q (`forward` without the Jacobian)."""
    S, R, t = chain_poses(q, axes, points)
    return compose(R[q.shape[0] - 1], t[q.shape[0] - 1], R_M, p_M)


@njit(cache=True)
def positions(Q, axes, points, R_M, p_M):
    """p_WD at each row of Q (k x n): `pose`'s position, k configurations in one call (k x 3)."""
    out = np.empty((Q.shape[0], 3))
    for k in range(Q.shape[0]):
        out[k] = pose(np.ascontiguousarray(Q[k]), axes, points, R_M, p_M)[1]
    return out


@njit(cache=True)
def forward(q, axes, points, R_M, p_M):
    """(R_WD (3x3), p_WD (3), J_W (6xn)): the pose of D and the geometric Jacobian of frame D
    measured in the world, expressed in the world, [angular; translational] (Drake's order):
    column i is (w_i', w_i' x (p_D - p_i')) = (w_i', w_i' x p_D + p_i' x w_i')."""
    n = q.shape[0]
    S, R, t = chain_poses(q, axes, points)
    R_WD, p_WD = compose(R[n - 1], t[n - 1], R_M, p_M)
    J_W = np.empty((6, n))
    for i in range(n):
        w0, w1, w2 = S[i, 0], S[i, 1], S[i, 2]
        J_W[0, i], J_W[1, i], J_W[2, i] = w0, w1, w2
        J_W[3, i] = w1 * p_WD[2] - w2 * p_WD[1] + S[i, 3]
        J_W[4, i] = w2 * p_WD[0] - w0 * p_WD[2] + S[i, 4]
        J_W[5, i] = w0 * p_WD[1] - w1 * p_WD[0] + S[i, 5]
    return R_WD, p_WD, J_W


@njit(cache=True)
def express_in(R_WD, J_W):
    """J in frame D: R_WD^T applied to the angular and the translational rows of J_W."""
    n = J_W.shape[1]
    J_D = np.empty((6, n))
    for i in range(n):
        for c in range(3):
            J_D[c, i] = R_WD[0, c] * J_W[0, i] + R_WD[1, c] * J_W[1, i] + R_WD[2, c] * J_W[2, i]
            J_D[3 + c, i] = R_WD[0, c] * J_W[3, i] + R_WD[1, c] * J_W[4, i] + R_WD[2, c] * J_W[5, i]
    return J_D


@dataclass(frozen=True)
class ScrewChain:
    """The chain's axes w_i (n x 3), their points p_i (n x 3) and M = (R_M, p_M), at q = 0."""

    axes: np.ndarray
    points: np.ndarray
    R_M: np.ndarray
    p_M: np.ndarray

    @classmethod
    def from_plant(cls, plant, joint_names, frame) -> "ScrewChain":
        """Read from a MultibodyPlant whose positions are the revolute joints joint_names, in order."""
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, np.zeros(plant.num_positions()))
        axes, points = [], []
        for name in joint_names:
            joint = plant.GetJointByName(name)
            if joint.type_name() != "revolute" or joint.position_start() != len(axes):
                raise ValueError(f"joint '{name}': expected revolute joints in the order of q")
            X_WF = joint.frame_on_parent().CalcPoseInWorld(ctx)
            axes.append(X_WF.rotation().matrix() @ joint.revolute_axis())
            points.append(X_WF.translation())
        X_WM = frame.CalcPoseInWorld(ctx)
        return cls(np.array(axes), np.array(points), X_WM.rotation().matrix().copy(), X_WM.translation().copy())

    def forward(self, q: np.ndarray):
        """(R_WD, p_WD, J_W) at q; see `forward`."""
        return forward(q, self.axes, self.points, self.R_M, self.p_M)

    def positions(self, Q: np.ndarray) -> np.ndarray:
        """p_WD at each row of Q (k x n); see `positions`."""
        return positions(np.ascontiguousarray(Q, dtype=float), self.axes, self.points, self.R_M, self.p_M)


@njit(cache=True)
def point_bias_accelerations(p_WD, J_W, velocities):
    """Jdot_D(q, v) v for each row v of velocities (k x n): the world acceleration of point D
    when qddot = 0 (k x 3), from D's position and Jacobian at q (`forward`). Along the chain the
    twist V and its derivative A grow as V += S_i' v_i, A += [V, S_i'] v_i (the bracket of the
    twist before joint i with its moved screw); D then moves at v_D = v + w x p and accelerates
    at a + wdot x p + w x v_D."""
    n = J_W.shape[1]
    # The moved screws S_i' = (w_i', p_i' x w_i'), J_W's columns less w_i' x p_D.
    S = np.empty((n, 6))
    for i in range(n):
        w0, w1, w2 = J_W[0, i], J_W[1, i], J_W[2, i]
        S[i, 0], S[i, 1], S[i, 2] = w0, w1, w2
        S[i, 3] = J_W[3, i] - (w1 * p_WD[2] - w2 * p_WD[1])
        S[i, 4] = J_W[4, i] - (w2 * p_WD[0] - w0 * p_WD[2])
        S[i, 5] = J_W[5, i] - (w0 * p_WD[1] - w1 * p_WD[0])
    k_rows = velocities.shape[0]
    out = np.empty((k_rows, 3))
    for k in range(k_rows):
        V = np.zeros(6)
        A = np.zeros(6)
        for i in range(n):
            vi = velocities[k, i]
            w, v = V[:3], V[3:]
            s_w, s_v = S[i, :3], S[i, 3:]
            A[0] += (w[1] * s_w[2] - w[2] * s_w[1]) * vi
            A[1] += (w[2] * s_w[0] - w[0] * s_w[2]) * vi
            A[2] += (w[0] * s_w[1] - w[1] * s_w[0]) * vi
            A[3] += (w[1] * s_v[2] - w[2] * s_v[1] + v[1] * s_w[2] - v[2] * s_w[1]) * vi
            A[4] += (w[2] * s_v[0] - w[0] * s_v[2] + v[2] * s_w[0] - v[0] * s_w[2]) * vi
            A[5] += (w[0] * s_v[1] - w[1] * s_v[0] + v[0] * s_w[1] - v[1] * s_w[0]) * vi
            for c in range(6):
                V[c] += S[i, c] * vi
        w0, w1, w2 = V[0], V[1], V[2]
        px, py, pz = p_WD[0], p_WD[1], p_WD[2]
        vD0 = V[3] + w1 * pz - w2 * py
        vD1 = V[4] + w2 * px - w0 * pz
        vD2 = V[5] + w0 * py - w1 * px
        out[k, 0] = A[3] + (A[1] * pz - A[2] * py) + (w1 * vD2 - w2 * vD1)
        out[k, 1] = A[4] + (A[2] * px - A[0] * pz) + (w2 * vD0 - w0 * vD2)
        out[k, 2] = A[5] + (A[0] * py - A[1] * px) + (w0 * vD1 - w1 * vD0)
    return out
