"""Constraint-space kinematics of the tool on a contact surface (SPEC section 3).

Everything comes from an arm plant from `world.make_arm_plant`: the pose, the Jacobians and the
bias acceleration of D in closed form from the plant's own joint axes (scorbot_drake/model/screw.py,
compiled), held by the tests to Drake's own calls (scorbot_drake/model/kinematics_drake.py). None of it
can drift from the URDF. `ConstraintKinematics` composes:

- the evaluation at q (scorbot_drake/model/constraint_eval.py): h(q) = phi(p_D(q)) = 0 (m1 = 1), phi the
  signed distance of the surface D runs on (scorbot_drake/model/surfaces/; the table's plane in the
  paper, h = z_D - z_table), J_h = g^T J_D, L with J_h L = 0 and qdot = L theta1dot (P-7), J_b;
  a plane by its fast path;
- the second order (scorbot_drake/model/constraint_rates.py): Jdot_h, Ldot and Ldot w for
  qddot = L theta1ddot + Ldot theta1dot (P-8), the surface's curvature included;
- the dependent coordinate theta2 = q2 = Omega(theta1) by Newton on h = 0 (`newton_omega`). The
  shoulder stays the dependent joint on every surface: `validate_reference` refuses a task where
  |dh/dq2| falls below MIN_DH_DQ2;
- the task's IK (scorbot_drake/model/task_ik.py, `kinematics.task`; the methods of the same names here
  forward to it).

L is evaluated at whatever q it is given (a measured q slightly off the surface as well).
Derivations: docs/kinematics.md. What each call costs: `python benchmarks/call_costs.py`.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from ..common.arm import TOOL_TIP_FRAME
from .constraint_eval import (
    ConstraintEval,
    ConstraintEvaluator,
    q_of,
)
from .constraint_rates import (
    curvature_term,
    jdot_h,
    ldot_of,
    ldot_times,
    ldot_times_plane,
    point_biases,
)
from .surfaces.base import Surface, point_D_surface
from .world import tip_frame_name

MIN_DH_DQ2 = 0.05
"""[m]: the smallest |dh/dq2| a task may reach (the shoulder's lever to the tip along the
surface normal; about 0.3 m on the paper's circle). Below it Omega and L are ill-conditioned."""


def newton_omega(h_and_dh_dq2, theta1: np.ndarray, q2: float, tol: float, max_iterations: int,
                 surface_kind: str) -> float:
    """The q2 with |h(q_of(theta1, q2))| <= tol by Newton from q2 (steps clipped to 0.5 rad);
    h_and_dh_dq2(q) gives (h, dh/dq2). Raises ValueError naming theta1 when it finds none."""
    start = q2
    h = math.nan
    for _ in range(max_iterations):
        h, dh = h_and_dh_dq2(q_of(theta1, q2))
        if abs(h) <= tol:
            return q2
        if abs(dh) < 1e-9:
            break
        q2 += float(np.clip(-h / dh, -0.5, 0.5))
    raise ValueError(
        f"Omega(theta1 = {np.array2string(theta1, precision=4)} rad): no shoulder angle q2 puts the "
        f"tool tip on the {surface_kind} (Newton from q2 = {start:.4f} rad stopped at "
        f"q2 = {q2:.4f} rad with h = {h:.3g} m); the surface is out of reach for this theta1"
    )


class ConstraintKinematics(ConstraintEvaluator):
    """h, J_h, Omega, L, Ldot, J_b and the tool pose on a private context of an arm plant.

    `surface` is the surface point D runs on (a Surface, or a number: the horizontal plane at that
    height, the paper's table). The evaluation at q (h, J_h, L, J_b, the pose, kept for the last q)
    is `ConstraintEvaluator`'s; this adds the second order (P-8), Omega and the task's IK.
    """

    def __init__(self, plant: MultibodyPlant, surface: Surface | float, frame_name: str = TOOL_TIP_FRAME):
        super().__init__(plant, surface, frame_name)
        self._last_q2 = 0.0  # Omega's last solution: Newton's next start
        self._ldot_key = None  # the (q, theta1dot) of _ldot
        self._ldot = None
        self._task = None

    @classmethod
    def from_scenario(cls, scenario) -> "ConstraintKinematics":
        """The kinematics of the scenario's task: its surface, offset by a ball tip's radius, and
        its point D (the pad's face centre or the ball's centre)."""
        from .world import make_arm_plant

        return cls(make_arm_plant(scenario), point_D_surface(scenario), tip_frame_name(scenario))

    @property
    def plane_normal(self) -> np.ndarray | None:
        """The unit normal of the surface when it is a plane (read-only), None on a curved one."""
        return self._plane_normal

    # --- the second order (constraint_rates.py) --------------------------------------------------

    def bias_D(self, q, qdot) -> np.ndarray:
        """Jdot_D qdot, the acceleration of point D when qddot = 0 (3, world frame)."""
        return point_biases(self.evaluate(q), qdot)[0]

    def bias_D_with_drake(self, q, qdot) -> np.ndarray:
        """bias_D(q, qdot) from Drake's CalcBiasTranslationalAcceleration (the reference)."""
        return self._drake.bias_D(q, qdot)

    def _curvature_term(self, e: ConstraintEval, v: np.ndarray, W: np.ndarray) -> np.ndarray:
        """The surface's share of Jdot_h w for each column w of W (zero on a plane)."""
        if self._plane_normal is not None:
            return np.zeros(W.shape[1])
        return curvature_term(self.surface, e, v, W)

    def Jdot_h(self, q, qdot) -> np.ndarray:
        """d/dt J_h along qdot, 1x5: (H J_D qdot)^T J_D + g^T Jdot_D."""
        v = np.asarray(qdot, float)
        if not np.any(v):
            return np.zeros((1, 5))
        return jdot_h(self.evaluate(q), v, self._curvature_term)

    def Ldot(self, q, theta1dot) -> np.ndarray:
        """dL/dt (5x4) along the motion qdot = L(q) theta1dot; enters (P-8). Cached for a
        repeated (q, theta1dot)."""
        q = np.asarray(q, float)
        theta1dot = np.asarray(theta1dot, float)
        key = (q.tobytes(), theta1dot.tobytes())
        if key != self._ldot_key:
            e = self.evaluate(q)
            jdot = self.Jdot_h(q, e.L @ theta1dot)[0]
            self._ldot_key, self._ldot = key, ldot_of(e.J_h[0], jdot)
        return self._ldot

    def Ldot_times(self, q, theta1dot, w) -> np.ndarray:
        """Ldot(q, theta1dot) @ w (5,) with 4 bias calls instead of 10, e.g. Ldot theta1r_dot."""
        e = self.evaluate(q)
        if self._plane_normal is not None:  # the hot path of the adaptive loop on a plane, compiled
            return ldot_times_plane(e.p_WD, e.J_W, e.L, e.J_h[0], e.g, np.asarray(theta1dot, float),
                                    np.asarray(w, float))
        return ldot_times(e, theta1dot, w, self._curvature_term)

    # --- the dependent coordinate --------------------------------------------------------------

    def omega(self, theta1, q2_guess: float | None = None, tol: float = 1e-13, max_iterations: int = 30) -> float:
        """theta2 = q2 = Omega(theta1): the shoulder angle that puts D on the surface (h = 0), by
        `newton_omega` from q2_guess (the nearest solution, by default the last one found). Raises
        ValueError naming theta1 when the surface is out of reach or Newton does not converge."""
        theta1 = np.asarray(theta1, float).reshape(4)
        q2 = self._last_q2 if q2_guess is None else float(q2_guess)
        self._last_q2 = newton_omega(self._h_and_dh_dq2, theta1, q2, tol, max_iterations, self.surface.kind)
        return self._last_q2

    def q_of_theta1(self, theta1, q2_guess: float | None = None) -> np.ndarray:
        """The full q on the surface: (theta1, Omega(theta1))."""
        return q_of(theta1, self.omega(theta1, q2_guess))

    # --- the task's IK (scorbot_drake/model/task_ik.py; these forward to it) ----------------------------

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
