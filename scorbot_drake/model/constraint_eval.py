"""The constraint kinematics at one q (SPEC section 3): h, J_h, L (P-7), J_b and the pose of D.

`ConstraintEval` holds them; the compiled kernels here fill it from the arm's screw chain
(scorbot_drake/model/screw.py): the general form, given the surface normal g at D, and the fast path
of a plane (h and g in closed form); a batch form gives h and dh/dq2 at many q.
`ConstraintEvaluator` runs them at q and keeps the last; `ConstraintKinematics`
(scorbot_drake/model/kinematics.py) is that evaluator with the second order, Omega and the task's IK.

- J_h = g^T J_D (1x5), g = grad phi(p_D).
- L (5x4): identity rows for theta1 = (q1, q3, q4, q5), row dOmega/dtheta1 = -(dh/dq2)^-1 dh/dtheta1
  for q2, so J_h L = 0 and qdot = L theta1dot (P-7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from ..common.arm import JOINT_NAMES, THETA1_INDEX, TOOL_TIP_FRAME
from .kinematics_drake import DrakeKinematics
from .screw import ScrewChain, express_in, forward
from .surfaces.base import Surface
from .surfaces.plane import PlaneSurface

THETA2_INDEX = 1
"""Position of theta2 = q2, the dependent shoulder joint."""
_THETA1 = tuple(THETA1_INDEX)  # a constant of the compiled kernels (this file's and constraint_rates.py's)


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


def theta1_of(q) -> np.ndarray:
    """theta1 = (q1, q3, q4, q5)."""
    return np.asarray(q, float)[THETA1_INDEX]


def q_of(theta1, theta2: float) -> np.ndarray:
    """q from theta1 and theta2 = q2."""
    q = np.empty(5)
    q[THETA1_INDEX] = theta1
    q[THETA2_INDEX] = theta2
    return q


@njit(cache=True, error_model="numpy")
def L_of(J_h):
    """L (5x4) of the row J_h (5), (P-7): identity rows for theta1, and the q2 row
    -J_h[theta1] / J_h[q2] (inf where dh/dq2 = 0: the validation refuses it)."""
    L = np.zeros((5, 4))
    for c, i in enumerate(_THETA1):
        L[i, c] = 1.0
        L[THETA2_INDEX, c] = -J_h[i] / J_h[THETA2_INDEX]
    return L


@njit(cache=True)
def constraint_kinematics(q, axes, points, R_M, p_M):
    """(R_WD, p_WD, J_W (6x5, world), J_b (6x5, frame D)) at q in one call."""
    R_WD, p_WD, J_W = forward(q, axes, points, R_M, p_M)
    return R_WD, p_WD, J_W, express_in(R_WD, J_W)


@njit(cache=True)
def constraint_rows(g, J_W):
    """(J_h = g^T J_D (1x5), L (5x4)) for the surface normal g at D."""
    n = J_W.shape[1]
    J_h = np.empty((1, n))
    for c in range(n):
        J_h[0, c] = g[0] * J_W[3, c] + g[1] * J_W[4, c] + g[2] * J_W[5, c]
    return J_h, L_of(J_h[0])


@njit(cache=True)
def plane_kinematics(q, axes, points, R_M, p_M, n, o):
    """(R_WD, p_WD, J_W, J_b, J_h, L, h) at q on the plane through o with normal n, in one call:
    h = n . (p_WD - o) and g = n everywhere (the fast path of a plane)."""
    R_WD, p_WD, J_W = forward(q, axes, points, R_M, p_M)
    J_h, L = constraint_rows(n, J_W)
    h = n[0] * (p_WD[0] - o[0]) + n[1] * (p_WD[1] - o[1]) + n[2] * (p_WD[2] - o[2])
    return R_WD, p_WD, J_W, express_in(R_WD, J_W), J_h, L, h


@njit(cache=True)
def points_and_dq2_columns(qs, axes, points, R_M, p_M):
    """p_WD and its derivative by q2 (the translational rows of J_W's q2 column) at each row of qs
    (the batch form of h and dh/dq2)."""
    k = qs.shape[0]
    P, dP = np.empty((k, 3)), np.empty((k, 3))
    for i in range(k):
        _, p_WD, J_W = forward(qs[i], axes, points, R_M, p_M)
        P[i] = p_WD
        dP[i] = J_W[3:, THETA2_INDEX]
    return P, dP


class ConstraintEvaluator:
    """h, J_h, L, J_b and the tool pose at q of an arm plant's point D on a surface.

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
        self._drake = DrakeKinematics(plant, frame_name)  # the reference of the closed form
        self.frame_name = frame_name
        on_plane = isinstance(surface, PlaneSurface)  # the plane's fast paths
        self._plane_normal = surface.n.copy() if on_plane else None
        self._plane_origin = surface.o.copy() if on_plane else None
        if on_plane:
            self._plane_normal.flags.writeable = False  # it is every evaluation's g
        self._chain = ScrewChain.from_plant(plant, JOINT_NAMES, self._drake.frame_D)
        self._last: ConstraintEval | None = None
        self._last_key: bytes | None = None  # the bytes of _last.q

    @property
    def chain(self) -> ScrewChain:
        """The arm's compiled screw chain to D (`positions(q)` gives D at many q at once)."""
        return self._chain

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

    def evaluate(self, q) -> ConstraintEval:
        """h, J_h, L, J_b and X_WD at q (cached for a repeated q; its arrays are read-only), in
        closed form from the plant's own screw axes; on a plane by its fast path."""
        q = np.array(q, float)  # a copy: the caller may reuse its array
        key = q.tobytes()
        if key == self._last_key:
            return self._last
        c = self._chain
        if self._plane_normal is None:
            return self._remember(q, *constraint_kinematics(q, c.axes, c.points, c.R_M, c.p_M))
        R_WD, p_WD, J_W, J_b, J_h, L, h = plane_kinematics(q, c.axes, c.points, c.R_M, c.p_M, self._plane_normal,
                                                           self._plane_origin)
        return self._store(key, ConstraintEval(q, h, J_h, L, J_b, J_W, R_WD, p_WD, self._plane_normal))

    def evaluate_with_drake(self, q) -> ConstraintEval:
        """The same as evaluate(q), from Drake's CalcPoseInWorld and CalcJacobianSpatialVelocity
        (the reference the closed form is tested against)."""
        q = np.array(q, float)
        return self._remember(q, *self._drake.pose_and_jacobians(q))

    def _normal(self, p_WD: np.ndarray) -> np.ndarray:
        n = self._plane_normal
        return n if n is not None else self.surface.gradient(p_WD)

    def _remember(self, q, R_WD, p_WD, J_W, J_b) -> ConstraintEval:
        g = self._normal(p_WD)
        J_h, L = constraint_rows(g, J_W)
        return self._store(q.tobytes(), ConstraintEval(q, self.surface.phi(p_WD), J_h, L, J_b, J_W, R_WD, p_WD, g))

    def _store(self, key: bytes, e: ConstraintEval) -> ConstraintEval:
        """Keeps e as the evaluation of the q whose bytes are key; its arrays made read-only."""
        for a in (e.q, e.L, e.J_b, e.J_W, e.R_WD, e.p_WD, e.J_h):
            a.setflags(write=False)  # shared by every caller of this q
        self._last, self._last_key = e, key
        return e

    def _h_and_dh_dq2(self, q: np.ndarray) -> tuple[float, float]:
        """h and dh/dq2 only: the cheap path of Newton's iteration."""
        _, p_WD, J_W = self._chain.forward(np.asarray(q, float))
        return self.surface.phi(p_WD), float(self._normal(p_WD) @ J_W[3:, THETA2_INDEX])

    def h_and_dh_dq2_at(self, qs) -> tuple[np.ndarray, np.ndarray]:
        """h and dh/dq2 = grad phi . d p_D / d q2 at each row of qs (k x 5), all at once (what
        the reference's validation checks every sample with)."""
        qs = np.ascontiguousarray(np.asarray(qs, float).reshape(-1, 5))
        c = self._chain
        P, dP = points_and_dq2_columns(qs, c.axes, c.points, c.R_M, c.p_M)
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
