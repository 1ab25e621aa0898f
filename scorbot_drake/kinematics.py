"""Constraint-space kinematics of the tool on a contact surface (SPEC section 3) and the task's IK.

Everything comes from an arm plant from `world.make_arm_plant`: the pose, the Jacobians and the
bias acceleration of D in closed form, as a product of exponentials of the plant's own joint
axes (scorbot_drake/screw.py, compiled; the tests hold them to Drake's CalcPoseInWorld,
CalcJacobianSpatialVelocity and CalcBiasTranslationalAcceleration, which `evaluate_with_drake`
and `bias_D_with_drake` call), and the task's inverse kinematics in closed form from DH lengths
read from that same plant (joint origins at q = 0). None of it can drift from the URDF.

- Constraint h(q) = phi(p_D(q)) = 0 (m1 = 1), phi the signed distance of the surface D runs on
  (scorbot_drake/surfaces.py: the table's plane in the paper, h = z_D - z_table; for a ball tip
  the surface offset by its radius). J_h = g^T J_D (1x5), g = grad phi(p_D).
- theta1 = (q1, q3, q4, q5) = q[THETA1_INDEX], theta2 = q2 = Omega(theta1) by Newton on h = 0.
  The shoulder stays the dependent joint on every surface: `validate_reference` refuses a task
  where |dh/dq2| falls below MIN_DH_DQ2 (its lever to the tip along the normal).
- L (5x4): identity rows for theta1, row dOmega/dtheta1 = -(dh/dq2)^-1 dh/dtheta1 for q2, so
  J_h L = 0 and qdot = L theta1dot (P-7), qddot = L theta1ddot + Ldot theta1dot (P-8).
  L is evaluated at whatever q it is given (a measured q slightly off the surface as well).
- Ldot(q, theta1dot): the time derivative of L(q(t)) along qdot = L(q) theta1dot, analytic. It
  needs Jdot_h w = (H J_D qdot) . (J_D w) + g . (Jdot_D(qdot) w): the surface's curvature H
  (the Hessian of phi) and the arm's. Jdot_D(qdot) w is symmetric in (qdot, w) and
  B(v) = Jdot_D(v) v is an exact quadratic form, so its polarisation
  [B(v + w) - B(v - w)] / 4 gives it without truncation error (10 bias accelerations for the
  full row). `Ldot_times` forms Ldot w directly (e.g. Ldot theta1r_dot of SPEC section 5) from 4.
- J_b(q) (6x5): the geometric Jacobian of the tool_tip frame D, measured in the world, expressed
  in D, Drake's spatial order [angular; translational].
- The task's IK lives in scorbot_drake/task_ik.py (`kinematics.task`; the methods of the same
  names here forward to it).

What each call costs: `python benchmarks/call_costs.py`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from .arm import THETA1_INDEX  # noqa: F401  (theta1's positions in q; read from here too)
from .screw import ScrewChain, express_in, forward, point_bias_accelerations
from .surfaces import PlaneSurface, Surface, point_D_surface
from .world import JOINT_NAMES, TOOL_TIP_FRAME, tip_frame_name

THETA2_INDEX = 1
"""Position of theta2 = q2, the dependent shoulder joint."""
_THETA1 = tuple(THETA1_INDEX)  # a constant of the compiled kernels (this file's: their cache follows it)
MIN_DH_DQ2 = 0.05
"""[m]: the smallest |dh/dq2| a task may reach (the shoulder's lever to the tip along the
surface normal; about 0.3 m on the paper's circle). Below it Omega and L are ill-conditioned."""


@dataclass(slots=True)
class ConstraintEval:
    """The kinematics at one q (shared by every caller of that q: treat it as read-only)."""

    q: np.ndarray
    h: float
    """phi(p_D), the signed distance of D from the surface [m] (z_D - z_table on the table)."""
    J_h: np.ndarray
    """dh/dq, 1x5."""
    L: np.ndarray
    """5x4, qdot = L theta1dot (P-7)."""
    J_b: np.ndarray
    """6x5 geometric Jacobian of frame D in D, [angular; translational]."""
    J_W: np.ndarray
    """6x5 geometric Jacobian of frame D in the world frame, [angular; translational]."""
    R_WD: np.ndarray
    """Orientation of the tool-tip frame D in the world (3x3)."""
    p_WD: np.ndarray
    """Position of point D in the world (3)."""
    g: np.ndarray
    """grad phi at p_D: the surface normal (3, world)."""

    @property
    def J_D(self) -> np.ndarray:
        """3x5 translational Jacobian of point D in the world frame (J_h is its z row)."""
        return self.J_W[3:]

    @property
    def X_WD(self) -> RigidTransform:
        """Pose of the tool-tip frame D in the world."""
        return RigidTransform(RotationMatrix(self.R_WD), self.p_WD)

    @property
    def dh_dq2(self) -> float:
        return float(self.J_h[0, THETA2_INDEX])


@njit(cache=True, error_model="numpy")
def _L_of(J_h):
    """L (5x4) of the row J_h (5): identity rows for theta1 = (q1, q3, q4, q5), and the q2 row
    dOmega/dtheta1 = -J_h[theta1] / J_h[q2] (inf where dh/dq2 = 0: the validation refuses it)."""
    L = np.zeros((5, 4))
    for c, i in enumerate(_THETA1):
        L[i, c] = 1.0
        L[THETA2_INDEX, c] = -J_h[i] / J_h[THETA2_INDEX]
    return L


@njit(cache=True)
def _constraint_kinematics(q, axes, points, R_M, p_M):
    """(R_WD, p_WD, J_W (6x5, world), J_b (6x5, frame D)) at q in one call."""
    R_WD, p_WD, J_W = forward(q, axes, points, R_M, p_M)
    return R_WD, p_WD, J_W, express_in(R_WD, J_W)


@njit(cache=True)
def _constraint_rows(g, J_W):
    """(J_h = g^T J_D (1x5), L (5x4)) for the surface normal g at D."""
    n = J_W.shape[1]
    J_h = np.empty((1, n))
    for c in range(n):
        J_h[0, c] = g[0] * J_W[3, c] + g[1] * J_W[4, c] + g[2] * J_W[5, c]
    return J_h, _L_of(J_h[0])


@njit(cache=True)
def _plane_kinematics(q, axes, points, R_M, p_M, n, o):
    """(R_WD, p_WD, J_W, J_b, J_h, L, h) at q on the plane through o with normal n, in one call:
    h = n . (p_WD - o) and g = n everywhere."""
    R_WD, p_WD, J_W = forward(q, axes, points, R_M, p_M)
    J_h, L = _constraint_rows(n, J_W)
    h = n[0] * (p_WD[0] - o[0]) + n[1] * (p_WD[1] - o[1]) + n[2] * (p_WD[2] - o[2])
    return R_WD, p_WD, J_W, express_in(R_WD, J_W), J_h, L, h


@njit(cache=True)
def _ldot_times_plane(p_WD, J_W, L, J_h, g, theta1dot, w):
    """Ldot(q, theta1dot) w on a plane (`ConstraintKinematics.Ldot_times`; no curvature term),
    from the kinematics at q, in one call."""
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


@njit(cache=True)
def _points_and_dq2_columns(qs, axes, points, R_M, p_M):
    """p_WD and its derivative by q2 (the translational rows of J_W's q2 column) at each row of qs."""
    k = qs.shape[0]
    P, dP = np.empty((k, 3)), np.empty((k, 3))
    for i in range(k):
        _, p_WD, J_W = forward(qs[i], axes, points, R_M, p_M)
        P[i] = p_WD
        dP[i] = J_W[3:, THETA2_INDEX]
    return P, dP


def theta1_of(q) -> np.ndarray:
    """theta1 = (q1, q3, q4, q5)."""
    return np.asarray(q, float)[THETA1_INDEX]


def q_of(theta1, theta2: float) -> np.ndarray:
    """q from theta1 and theta2 = q2."""
    q = np.empty(5)
    q[THETA1_INDEX] = theta1
    q[THETA2_INDEX] = theta2
    return q


class ConstraintKinematics:
    """h, J_h, Omega, L, Ldot, J_b and the tool pose on a private context of an arm plant.

    `surface` is the surface point D runs on (a Surface, or a number: the horizontal plane at that
    height, the paper's table). `evaluate(q)` computes h, J_h, L, J_b and the pose together and
    remembers the last q, so the several callers of one control step pay once.
    """

    def __init__(self, plant: MultibodyPlant, surface: Surface | float, frame_name: str = TOOL_TIP_FRAME):
        if plant.num_positions() != 5 or plant.num_velocities() != 5:
            raise ValueError(f"expected the 5-joint arm plant, got {plant.num_positions()} positions")
        if not isinstance(surface, Surface):
            surface = PlaneSurface((0.0, 0.0, float(surface)), (0.0, 0.0, 1.0))
        self.surface = surface
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._frame_D = plant.GetFrameByName(frame_name)
        self.frame_name = frame_name
        self._world = plant.world_frame()
        self._origin = np.zeros(3)
        self._plane_normal = surface.n.copy() if isinstance(surface, PlaneSurface) else None
        self._plane_origin = surface.o.copy() if isinstance(surface, PlaneSurface) else None
        if self._plane_normal is not None:
            self._plane_normal.flags.writeable = False  # it is every evaluation's g
        self._chain = ScrewChain.from_plant(plant, JOINT_NAMES, self._frame_D)
        self._context_q: np.ndarray | None = None
        self._last: ConstraintEval | None = None
        self._last_key: bytes | None = None  # the bytes of _last.q
        self._last_q2 = 0.0
        self._ldot_key = None
        self._ldot = None
        self._task = None

    @classmethod
    def from_scenario(cls, scenario) -> "ConstraintKinematics":
        """The kinematics of the scenario's task: its surface, offset by a ball tip's radius, and
        its point D (the pad's face centre or the ball's centre)."""
        from .world import make_arm_plant

        surface = point_D_surface(scenario)
        return cls(make_arm_plant(scenario), surface, tip_frame_name(scenario))

    @property
    def plant(self) -> MultibodyPlant:
        return self._plant

    @property
    def table_z(self) -> float:
        """The height of a horizontal plane surface (the paper's table) [m]."""
        n = self._plane_normal
        if n is None or abs(n[2] - 1.0) > 1e-12:
            raise ValueError(f"the surface ({self.surface.kind}) is not a horizontal plane")
        return float(self.surface.o[2])

    # --- forward kinematics ------------------------------------------------------------------

    def evaluate(self, q) -> ConstraintEval:
        """h, J_h, L, J_b and X_WD at q (cached for a repeated q; its arrays are read-only), in
        closed form from the plant's own screw axes (scorbot_drake/screw.py)."""
        q = np.array(q, float)  # a copy: the caller may reuse its array
        key = q.tobytes()
        if key == self._last_key:
            return self._last
        c = self._chain
        if self._plane_normal is None:
            return self._remember(q, *_constraint_kinematics(q, c.axes, c.points, c.R_M, c.p_M))
        R_WD, p_WD, J_W, J_b, J_h, L, h = _plane_kinematics(q, c.axes, c.points, c.R_M, c.p_M, self._plane_normal,
                                                            self._plane_origin)
        return self._store(key, ConstraintEval(q, h, J_h, L, J_b, J_W, R_WD, p_WD, self._plane_normal))

    def evaluate_with_drake(self, q) -> ConstraintEval:
        """The same as evaluate(q), from Drake's CalcPoseInWorld and CalcJacobianSpatialVelocity
        (the reference the closed form is tested against)."""
        q = np.array(q, float)
        self._drake_at(q)
        X_WD = self._frame_D.CalcPoseInWorld(self._context)
        J_b = self._plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self._frame_D, self._origin, self._world, self._frame_D
        )
        R_WD = X_WD.rotation().matrix()
        J_W = np.vstack([R_WD @ J_b[:3], R_WD @ J_b[3:]])
        return self._remember(q, R_WD, X_WD.translation().copy(), J_W, J_b)

    def _normal(self, p_WD: np.ndarray) -> np.ndarray:
        n = self._plane_normal
        return n if n is not None else self.surface.gradient(p_WD)

    def _remember(self, q, R_WD, p_WD, J_W, J_b) -> ConstraintEval:
        g = self._normal(p_WD)
        J_h, L = _constraint_rows(g, J_W)
        return self._store(q.tobytes(), ConstraintEval(q, self.surface.phi(p_WD), J_h, L, J_b, J_W, R_WD, p_WD, g))

    def _store(self, key: bytes, e: ConstraintEval) -> ConstraintEval:
        """Keeps e as the evaluation of the q whose bytes are key; its arrays made read-only."""
        for a in (e.q, e.L, e.J_b, e.J_W, e.R_WD, e.p_WD, e.J_h):
            a.setflags(write=False)  # shared by every caller of this q
        self._last, self._last_key = e, key
        return e

    def _drake_at(self, q: np.ndarray) -> None:
        """Sets the private Drake context's positions to q (for the bias accelerations)."""
        if self._context_q is None or not (self._context_q == q).all():
            self._plant.SetPositions(self._context, q)
            self._context_q = np.array(q, float)

    def _h_and_dh_dq2(self, q: np.ndarray) -> tuple[float, float]:
        """h and dh/dq2 only: the cheap path of Newton's iteration."""
        _, p_WD, J_W = self._chain.forward(np.asarray(q, float))
        return self.surface.phi(p_WD), float(self._normal(p_WD) @ J_W[3:, THETA2_INDEX])

    def h_and_dh_dq2_at(self, qs) -> tuple[np.ndarray, np.ndarray]:
        """h and dh/dq2 = grad phi . d p_D / d q2 at each row of qs (k x 5), all at once (what
        the reference's validation checks every sample with)."""
        qs = np.ascontiguousarray(np.asarray(qs, float).reshape(-1, 5))
        c = self._chain
        P, dP = _points_and_dq2_columns(qs, c.axes, c.points, c.R_M, c.p_M)
        return self.surface.phi_many(P), np.einsum("ij,ij->i", self.surface.gradient_many(P), dP)

    def h(self, q) -> float:
        """h(q) = phi(p_D(q)) [m]: z_D - z_table on the table."""
        return self.evaluate(q).h

    def J_h(self, q) -> np.ndarray:
        """dh/dq, 1x5."""
        return self.evaluate(q).J_h

    def L(self, q) -> np.ndarray:
        """L at q, 5x4 (implicit function theorem on h)."""
        return self.evaluate(q).L

    def J_b(self, q) -> np.ndarray:
        """Geometric Jacobian of the tool-tip frame, expressed in it, 6x5 [angular; translational]."""
        return self.evaluate(q).J_b

    def tool_pose(self, q) -> RigidTransform:
        """X_WD, the pose of the tool-tip frame D (point D is its origin)."""
        return self.evaluate(q).X_WD

    # --- second order --------------------------------------------------------------------------

    def _biases_D(self, q: np.ndarray, velocities) -> np.ndarray:
        """Jdot_D(q, v) v in the world frame for each row v of velocities (k x 3), in closed form
        from the pose and Jacobian that evaluate(q) has (most often already) computed."""
        e = self.evaluate(q)
        return point_bias_accelerations(e.p_WD, e.J_W, np.atleast_2d(np.asarray(velocities, float)))

    def bias_D_with_drake(self, q, qdot) -> np.ndarray:
        """bias_D(q, qdot) from Drake's CalcBiasTranslationalAcceleration (the reference)."""
        self._drake_at(np.asarray(q, float))
        self._plant.SetVelocities(self._context, np.asarray(qdot, float))
        a = self._plant.CalcBiasTranslationalAcceleration(
            self._context, JacobianWrtVariable.kV, self._frame_D, self._origin, self._world, self._world
        )
        return a[:, 0]

    def bias_D(self, q, qdot) -> np.ndarray:
        """Jdot_D qdot, the acceleration of point D when qddot = 0 (3, world frame)."""
        return self._biases_D(q, qdot)[0]

    def _curvature_term(self, e: ConstraintEval, v: np.ndarray, W: np.ndarray) -> np.ndarray:
        """(H J_D v) . (J_D w) for each column w of W: the surface's share of Jdot_h w."""
        if self._plane_normal is not None:
            return np.zeros(W.shape[1])
        H = self.surface.hessian(e.p_WD)
        return (H @ (e.J_D @ v)) @ (e.J_D @ W)

    def Jdot_h(self, q, qdot) -> np.ndarray:
        """d/dt J_h along qdot, 1x5: (H J_D qdot)^T J_D + g^T Jdot_D, the arm's part by
        polarisation of the bias acceleration."""
        v = np.asarray(qdot, float)
        out = np.zeros((1, 5))
        if not np.any(v):
            return out
        e = self.evaluate(q)
        E = np.eye(5)
        b = self._biases_D(q, np.vstack([v + E, v - E])) @ e.g
        out[0] = (b[:5] - b[5:]) / 4.0 + self._curvature_term(e, v, E)
        return out

    def Ldot(self, q, theta1dot) -> np.ndarray:
        """dL/dt (5x4) along the motion qdot = L(q) theta1dot; enters (P-8).

        Only the q2 row moves: l = -j1 / j2 (j1 = dh/dtheta1, j2 = dh/dq2), so
        ldot = -(j1dot j2 - j1 j2dot) / j2^2 with Jdot_h from `Jdot_h`.
        """
        q = np.asarray(q, float)
        theta1dot = np.asarray(theta1dot, float)
        key = (q.tobytes(), theta1dot.tobytes())
        if key == self._ldot_key:
            return self._ldot
        e = self.evaluate(q)
        qdot = e.L @ theta1dot
        jdot = self.Jdot_h(q, qdot)[0]
        j = e.J_h[0]
        j1, j2 = j[THETA1_INDEX], j[THETA2_INDEX]
        Ldot = np.zeros((5, 4))
        Ldot[THETA2_INDEX, :] = -(jdot[THETA1_INDEX] * j2 - j1 * jdot[THETA2_INDEX]) / j2**2
        self._ldot_key, self._ldot = key, Ldot
        return Ldot

    def Ldot_times(self, q, theta1dot, w) -> np.ndarray:
        """Ldot(q, theta1dot) @ w (5,) with 4 bias calls instead of 10, e.g. Ldot theta1r_dot.

        With v = L theta1dot and u = w embedded in q (0 at q2): j1dot . w = Jdot_h(v) u and
        j2dot = Jdot_h(v) e_2, the arm's part of each by polarisation [B(v + x) - B(v - x)] / 4.
        """
        e = self.evaluate(q)
        if self._plane_normal is not None:  # the hot path of the adaptive loop on a plane, compiled
            return _ldot_times_plane(e.p_WD, e.J_W, e.L, e.J_h[0], e.g, np.asarray(theta1dot, float),
                                     np.asarray(w, float))
        v = e.L @ np.asarray(theta1dot, float)
        u = q_of(w, 0.0)
        e2 = np.zeros(5)
        e2[THETA2_INDEX] = 1.0
        b = self._biases_D(e.q, np.vstack([v + u, v - u, v + e2, v - e2])) @ e.g
        j1dot_w = (b[0] - b[1]) / 4.0
        j2dot = (b[2] - b[3]) / 4.0
        if self._plane_normal is None:  # a curved surface: its share
            curvature = self._curvature_term(e, v, np.column_stack([u, e2]))
            j1dot_w += curvature[0]
            j2dot += curvature[1]
        j = e.J_h[0]
        j2 = j[THETA2_INDEX]
        j1_w = float(j[THETA1_INDEX] @ np.asarray(w, float))
        out = np.zeros(5)
        out[THETA2_INDEX] = -(j1dot_w * j2 - j1_w * j2dot) / j2**2
        return out

    # --- the dependent coordinate --------------------------------------------------------------

    def omega(self, theta1, q2_guess: float | None = None, tol: float = 1e-13, max_iterations: int = 30) -> float:
        """theta2 = q2 = Omega(theta1): the shoulder angle that puts D on the surface (h = 0).

        Newton on q2 started from q2_guess (the nearest solution, by default the last one found);
        steps are clipped to 0.5 rad. Raises ValueError naming theta1 when h = 0 has no solution
        near the guess (the surface out of reach) or Newton does not converge.
        """
        theta1 = np.asarray(theta1, float).reshape(4)
        q2 = self._last_q2 if q2_guess is None else float(q2_guess)
        start = q2
        h = math.nan
        for _ in range(max_iterations):
            h, dh = self._h_and_dh_dq2(q_of(theta1, q2))
            if abs(h) <= tol:
                self._last_q2 = q2
                return q2
            if abs(dh) < 1e-9:
                break
            q2 += float(np.clip(-h / dh, -0.5, 0.5))
        raise ValueError(
            f"Omega(theta1 = {np.array2string(theta1, precision=4)} rad): no shoulder angle q2 puts the "
            f"tool tip on the {self.surface.kind} (Newton from q2 = {start:.4f} rad stopped at "
            f"q2 = {q2:.4f} rad with h = {h:.3g} m); the surface is out of reach for this theta1"
        )

    def q_of_theta1(self, theta1, q2_guess: float | None = None) -> np.ndarray:
        """The full q on the surface: (theta1, Omega(theta1))."""
        return q_of(theta1, self.omega(theta1, q2_guess))

    # --- the task's IK (scorbot_drake/task_ik.py; these forward to it) ----------------------------

    @property
    def task(self):
        """The task's inverse kinematics on this arm (task_ik.TaskIK)."""
        if self._task is None:
            from .task_ik import TaskIK

            self._task = TaskIK(self)
        return self._task

    @property
    def dh(self):
        return self.task.dh

    def task_ik(self, p, gamma: float, q5: float = 0.0) -> np.ndarray:
        return self.task.task_ik(p, gamma, q5)

    def tool_down_ik(self, x: float, y: float, q5: float = 0.0) -> np.ndarray:
        return self.task.tool_down_ik(x, y, q5)

    def task_motion(self, p, p_dot, p_ddot, gamma, q5):
        return self.task.task_motion(p, p_dot, p_ddot, gamma, q5)

    def tool_down_motion(self, p, p_dot, p_ddot, q5: float, q5_dot: float, q5_ddot: float):
        return self.task.tool_down_motion(p, p_dot, p_ddot, q5, q5_dot, q5_ddot)

    def tool_down_rates(self, q, p_dot, p_ddot, q5_dot: float, q5_ddot: float):
        return self.task.tool_down_rates(q, p_dot, p_ddot, q5_dot, q5_ddot)
