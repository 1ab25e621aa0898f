"""The task's inverse kinematics: D at a point, the tool's axis at a pitch in the arm's pitch plane.

From the DH lengths (SPEC section 1) read from the arm plant at q = 0, so that they cannot drift
from the URDF: the task's IK D at a point p, the tool's axis in the arm's pitch plane at the
pitch gamma = q2 + q3 + q4 (the axis is cos(gamma) e_r + sin(gamma) e_z, e_r the horizontal
direction of D from the base axis; -pi/2 points it down), elbow up (q3 < 0), roll q5; and its
exact time derivatives, in closed form for many samples at once (`task_motion_many`; the paper's
tool-down case on the table is `tool_down_motion_many`), held by the tests to the same through
the Jacobian of the task map (`task_motion_by_jacobian`). What the reference
(scorbot_drake/task/reference.py) turns a path into joints with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.arm import JOINT_NAMES


@dataclass(frozen=True)
class DHGeometry:
    """The DH lengths of SPEC section 1 [m], read from the plant at q = 0."""

    d1: float  # shoulder axis height above the base
    a1: float  # shoulder axis offset from the base axis
    a2: float  # upper arm
    a3: float  # forearm
    d5: float  # wrist axis to point D

    @classmethod
    def from_plant(cls, plant, frame_name: str) -> "DHGeometry":
        """The lengths from the joint origins and frame D (frame_name) of an arm plant at q = 0."""
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, np.zeros(5))

        def origin(joint_name):
            return plant.GetJointByName(joint_name).frame_on_child().CalcPoseInWorld(ctx).translation()

        p_shoulder, p_elbow, p_wrist = (origin(n) for n in JOINT_NAMES[1:4])
        p_D = plant.GetFrameByName(frame_name).CalcPoseInWorld(ctx).translation()
        return cls(
            d1=float(p_shoulder[2]),
            a1=float(p_shoulder[0]),
            a2=float(p_elbow[0] - p_shoulder[0]),
            a3=float(p_wrist[0] - p_elbow[0]),
            d5=float(p_D[0] - p_wrist[0]),
        )


def closed_form_ik(g: DHGeometry, p, gamma: float, q5: float) -> np.ndarray:
    """`TaskIK.task_ik` from the DH geometry g: q1 = atan2(y, x); the wrist sits d5 back along
    the tool's axis, and (q2, q3) is the planar two-link solution for it relative to the shoulder,
    elbow up. Raises ValueError naming the point when it is out of reach."""
    x, y, z = float(p[0]), float(p[1]), float(p[2])
    r = math.hypot(x, y)
    u = r - g.d5 * math.cos(gamma) - g.a1
    w = z - g.d5 * math.sin(gamma) - g.d1
    c3 = (u * u + w * w - g.a2**2 - g.a3**2) / (2 * g.a2 * g.a3)
    if not -1.0 <= c3 <= 1.0:
        raise ValueError(_out_of_reach(g, (x, y, z), gamma, u, w))
    q3 = -math.acos(c3)
    q2 = math.atan2(w, u) - math.atan2(g.a3 * math.sin(q3), g.a2 + g.a3 * math.cos(q3))
    q4 = gamma - q2 - q3
    return np.array([math.atan2(y, x), q2, q3, q4, float(q5)])


def _out_of_reach(g: DHGeometry, p, gamma: float, u: float, w: float) -> str:
    """Why point p is out of reach, measured from the shoulder joint (the wrist point sits d5 back
    along the tool's axis; the upper arm and the forearm reach |a2 - a3| to a2 + a3 from the
    shoulder), and the nearest point within reach at the same height, in the same direction from
    the base axis, with the same tool pitch (none when that height itself is out of reach)."""
    x, y, z = p
    near, far = abs(g.a2 - g.a3), g.a2 + g.a3
    why = (f"point (x, y, z) = ({x:.4f}, {y:.4f}, {z:.4f}) m is out of reach with the tool at pitch "
           f"{math.degrees(gamma):.1f} deg: its wrist point would be {math.hypot(u, w):.4f} m from the shoulder "
           f"joint ({g.a1:.3f} m out from the base axis, {g.d1:.3f} m above the base), and the arm reaches "
           f"{near:.4f} to {far:.4f} m from there")
    if abs(w) >= far:
        return why + f"; no point at z = {z:.4f} m is within reach with that pitch"
    margin = 1e-4  # inside the reach by 0.1 mm, so that the point printed is one the arm reaches
    u_n = math.sqrt(far**2 - w**2) - margin if math.hypot(u, w) > far else \
        math.copysign(math.sqrt(max(near**2 - w**2, 0.0)) + margin, u)
    r_n = u_n + g.d5 * math.cos(gamma) + g.a1
    q1 = math.atan2(y, x)
    return why + (f"; the nearest point within reach at that height is ({r_n * math.cos(q1):.4f}, "
                  f"{r_n * math.sin(q1):.4f}, {z:.4f}) m, {r_n:.4f} m from the base axis")


def closed_form_motion_many(g: DHGeometry, p, p_dot, p_ddot, gamma, q5):
    """`TaskIK.task_motion_many` from the DH geometry g: q by the planar two-link solution of the
    wrist, its rates by differentiating it (docs/kinematics.md); None if a point is out of reach."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    xd, yd, zd = p_dot[:, 0], p_dot[:, 1], p_dot[:, 2]
    xdd, ydd, zdd = p_ddot[:, 0], p_ddot[:, 1], p_ddot[:, 2]
    ga, ga_d, ga_dd = gamma
    cg, sg = np.cos(ga), np.sin(ga)
    r = np.hypot(x, y)
    u = r - g.d5 * cg - g.a1  # the wrist d5 back along the tool's axis
    w = z - g.d5 * sg - g.d1
    c3 = (u * u + w * w - g.a2**2 - g.a3**2) / (2 * g.a2 * g.a3)
    if not np.all((c3 >= -1.0) & (c3 <= 1.0)):
        return None
    q3 = -np.arccos(c3)
    q2 = np.arctan2(w, u) - np.arctan2(g.a3 * np.sin(q3), g.a2 + g.a3 * np.cos(q3))
    q = np.column_stack([np.arctan2(y, x), q2, q3, ga - q2 - q3, q5[0]])
    r2 = x * x + y * y
    r = np.sqrt(r2)
    q1d = (x * yd - y * xd) / r2
    rd = (x * xd + y * yd) / r
    q1dd = (x * ydd - y * xdd - 2.0 * r * rd * q1d) / r2
    rdd = (xd * xd + yd * yd + x * xdd + y * ydd - rd * rd) / r
    ud = rd + g.d5 * sg * ga_d
    wd = zd - g.d5 * cg * ga_d
    udd = rdd + g.d5 * (cg * ga_d**2 + sg * ga_dd)
    wdd = zdd + g.d5 * (sg * ga_d**2 - cg * ga_dd)
    s2, c2 = np.sin(q2), np.cos(q2)
    s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
    j11, j12 = -g.a2 * s2 - g.a3 * s23, -g.a3 * s23
    j21, j22 = g.a2 * c2 + g.a3 * c23, g.a3 * c23
    det = j11 * j22 - j12 * j21
    q2d, q3d = (j22 * ud - j12 * wd) / det, (-j21 * ud + j11 * wd) / det
    q23d = q2d + q3d
    b1 = udd + g.a2 * c2 * q2d**2 + g.a3 * c23 * q23d**2
    b2 = wdd + g.a2 * s2 * q2d**2 + g.a3 * s23 * q23d**2
    q2dd, q3dd = (j22 * b1 - j12 * b2) / det, (-j21 * b1 + j11 * b2) / det
    qdot = np.column_stack([q1d, q2d, q3d, ga_d - q23d, q5[1]])
    qddot = np.column_stack([q1dd, q2dd, q3dd, ga_dd - (q2dd + q3dd), q5[2]])
    return q, qdot, qddot


class TaskIK:
    """The task's IK on the arm of a ConstraintKinematics (its plant, point D and surface): the
    closed forms of its DH geometry (`closed_form_ik`, `closed_form_motion_many`), the table's
    tool-down case, and the same through the kinematics' Jacobians."""

    def __init__(self, kinematics):
        self._kin = kinematics
        self.dh = DHGeometry.from_plant(kinematics.plant, kinematics.frame_name)

    def task_ik(self, p, gamma: float, q5: float = 0.0) -> np.ndarray:
        """q with point D at p (3), the tool's axis at the pitch gamma = q2 + q3 + q4 in the
        arm's pitch plane (cos(gamma) e_r + sin(gamma) e_z; -pi/2 points down), elbow up
        (q3 < 0) and roll q5, in closed form (`closed_form_ik`). q1 is in (-pi, pi]: a path across
        the -x axis would jump by 2 pi, but it lies beyond the base's +-155 deg range anyway.
        Raises ValueError naming the point when it is out of reach."""
        return closed_form_ik(self.dh, p, gamma, q5)

    def tool_down_ik(self, x: float, y: float, q5: float = 0.0) -> np.ndarray:
        """q with point D at (x, y) on the horizontal plane surface (the paper's table), the tool
        pointing down (q2 + q3 + q4 = -pi/2), elbow up and roll q5 (`task_ik`)."""
        return self.task_ik((x, y, self._kin.table_z), -math.pi / 2, q5)

    def task_motion(self, p, p_dot, p_ddot, gamma, q5):
        """(q, qdot, qddot) of the task map F(q) = (p_D, q2 + q3 + q4, q5) at the desired
        p, gamma, q5 with their rates (each a triple (value, rate, second rate); p's entries
        3-vectors): one row of `task_motion_many`; a point out of reach raises, named by `task_ik`."""
        rows = [np.asarray(v, float).reshape(1, 3) for v in (p, p_dot, p_ddot)]
        motion = self.task_motion_many(*rows, tuple(np.array([float(v)]) for v in gamma),
                                       tuple(np.array([float(v)]) for v in q5))
        if motion is None:
            self.task_ik(rows[0][0], float(gamma[0]), float(q5[0]))  # raises ValueError, naming the point
            x, y, z = rows[0][0]
            raise ValueError(f"point (x, y, z) = ({x:.4f}, {y:.4f}, {z:.4f}) m is at the edge of the arm's reach")
        return tuple(a[0] for a in motion)

    def task_motion_by_jacobian(self, p, p_dot, p_ddot, gamma, q5):
        """`task_motion` through the kinematics' Jacobian instead of the closed form: F is held
        at its desired values along the path, so J_F qdot = (p_dot, gamma_dot, q5_dot) and
        J_F qddot = (p_ddot - Jdot_D qdot, gamma_ddot, q5_ddot), J_F = [J_D; 0 1 1 1 0; 0 0 0 0 1].
        What the tests hold the closed form to."""
        q = self.task_ik(p, gamma[0], q5[0])
        e = self._kin.evaluate(q)
        J_F = np.zeros((5, 5))
        J_F[:3] = e.J_D
        J_F[3, 1:4] = 1.0
        J_F[4, 4] = 1.0
        qdot = np.linalg.solve(J_F, np.array([p_dot[0], p_dot[1], p_dot[2], gamma[1], q5[1]]))
        a = self._kin.bias_D(e.q, qdot)
        qddot = np.linalg.solve(J_F, np.array([p_ddot[0] - a[0], p_ddot[1] - a[1], p_ddot[2] - a[2], gamma[2], q5[2]]))
        return q, qdot, qddot

    def tool_down_motion(self, p, p_dot, p_ddot, q5: float, q5_dot: float, q5_ddot: float):
        """(q, qdot, qddot) of the tool-down task at the tip point p = (x, y) on the table:
        `task_motion` on the table's plane with the pitch held at -pi/2 (`tool_down_motion_many`
        is the same at many points)."""
        z = self._kin.table_z
        return self.task_motion((p[0], p[1], z), (p_dot[0], p_dot[1], 0.0), (p_ddot[0], p_ddot[1], 0.0),
                                (-math.pi / 2, 0.0, 0.0), (q5, q5_dot, q5_ddot))

    def tool_down_motion_many(self, p, p_dot, p_ddot, q5, q5_dot, q5_ddot):
        """`task_motion_many` of the tool-down task at the tip points p (k x 2: x, y on the
        table) with their rates p_dot, p_ddot (k x 2) and the roll's (k each): D on the table's
        plane, the pitch held at -pi/2 (the wrist d5 above the tip). None if a point is out of
        reach. `tool_down_rates` is the same from the kinematics' Jacobians, and a test holds the
        two together."""
        k = p.shape[0]
        zero = np.zeros((k, 1))
        on_table = np.column_stack([p, np.full(k, self._kin.table_z)])
        down = (np.full(k, -math.pi / 2), np.zeros(k), np.zeros(k))
        return self.task_motion_many(on_table, np.hstack([p_dot, zero]), np.hstack([p_ddot, zero]), down,
                                     (q5, q5_dot, q5_ddot))

    def task_motion_many(self, p, p_dot, p_ddot, gamma, q5):
        """(q, qdot, qddot), each k x 5, of the task map at the points p (k x 3) of D with their
        rates p_dot, p_ddot (k x 3), the pitch gamma and the roll q5 (each a triple of k arrays:
        value, rate, second rate), in closed form from the DH geometry (`closed_form_motion_many`);
        None if a point is out of reach (`task_ik` names it). `task_motion_by_jacobian` is the
        same through the Jacobian, and a test holds the two together."""
        return closed_form_motion_many(self.dh, p, p_dot, p_ddot, gamma, q5)

    def tool_down_rates(self, q, p_dot, p_ddot, q5_dot: float, q5_ddot: float):
        """(qdot, qddot) of the tool-down task map at q on the table, exactly (`task_motion`'s
        rates with p_dot, p_ddot the tip's (xdot, ydot), (xddot, yddot) and gamma constant)."""
        e = self._kin.evaluate(q)
        p = e.p_WD
        _, qdot, qddot = self.task_motion_by_jacobian(
            (p[0], p[1], self._kin.table_z), (p_dot[0], p_dot[1], 0.0), (p_ddot[0], p_ddot[1], 0.0),
            (-math.pi / 2, 0.0, 0.0), (q[4], q5_dot, q5_ddot)
        )
        return qdot, qddot

