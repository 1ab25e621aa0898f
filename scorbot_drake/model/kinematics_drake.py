"""Drake's own computation of point D's kinematics: the reference the closed form is pinned to.

`ConstraintKinematics.evaluate_with_drake` and `bias_D_with_drake` (scorbot_drake/model/kinematics.py)
call it; tests/test_kinematics.py holds the compiled screw chain to it at random q.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable


class DrakeKinematics:
    """Pose, Jacobians and bias acceleration of frame D from Drake's calls on a private context."""

    def __init__(self, plant: MultibodyPlant, frame_name: str):
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self.frame_D = plant.GetFrameByName(frame_name)
        self._world = plant.world_frame()
        self._origin = np.zeros(3)
        self._context_q: np.ndarray | None = None

    def _at(self, q: np.ndarray) -> None:
        """Sets the private context's positions to q (kept when q is the same)."""
        if self._context_q is None or not (self._context_q == q).all():
            self._plant.SetPositions(self._context, q)
            self._context_q = np.array(q, float)

    def pose_and_jacobians(self, q: np.ndarray):
        """(R_WD, p_WD, J_W, J_b) at q from CalcPoseInWorld and CalcJacobianSpatialVelocity:
        J_b in frame D, J_W the same in the world, [angular; translational]."""
        self._at(q)
        X_WD = self.frame_D.CalcPoseInWorld(self._context)
        J_b = self._plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self.frame_D, self._origin, self._world, self.frame_D
        )
        R_WD = X_WD.rotation().matrix()
        J_W = np.vstack([R_WD @ J_b[:3], R_WD @ J_b[3:]])
        return R_WD, X_WD.translation().copy(), J_W, J_b

    def bias_D(self, q, qdot) -> np.ndarray:
        """Jdot_D qdot (3, world) from CalcBiasTranslationalAcceleration."""
        self._at(np.asarray(q, float))
        self._plant.SetVelocities(self._context, np.asarray(qdot, float))
        a = self._plant.CalcBiasTranslationalAcceleration(
            self._context, JacobianWrtVariable.kV, self.frame_D, self._origin, self._world, self._world
        )
        return a[:, 0]
