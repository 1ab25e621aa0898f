"""Constraint kinematics (SPEC section 3) and the tool-down IK, against Drake's own kinematics.

Pinned: the DH lengths read from the plant are the SPEC's; the closed-form IK puts point D on
the table to 1e-9 m with the tool down, elbow up, and the SPEC's angles at radius 0.35 m; out of
reach raises a ValueError naming the point. J_h equals central differences of h; J_h L = 0 to
1e-10; L's q2 row is dOmega/dtheta1; h(Omega(theta1)) = 0; Omega without a solution raises a
ValueError naming theta1; Ldot equals a finite difference of L along a motion (on and off the
table) and gives qddot = L theta1ddot + Ldot theta1dot (P-8); J_b equals central differences of
the tool pose (angular part by R^T dR); evaluate() caches per q without going stale; the
closed-form product of exponentials equals Drake's pose and Jacobians at random q to 1e-12.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scorbot_drake.common.arm import THETA1_INDEX
from scorbot_drake.model.constraint_eval import q_of, theta1_of
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.model.world import make_arm_plant
from scorbot_drake.scenario.schema import load_scenario

# Generic poses (not tool down, so every entry of J_h is alive), inside the joint ranges.
GENERIC_Q = [
    np.array([0.3, 0.2, -0.8, -0.4, 0.7]),
    np.array([-0.5, -0.3, -1.2, 0.6, -2.0]),
    np.array([1.1, 0.6, -0.4, -1.3, 4.0]),
]


@pytest.fixture(scope="module")
def kin():
    return ConstraintKinematics.from_scenario(load_scenario("paper"))


def unskew(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2


def task_q(kin, x=0.38, y=0.03, q5=0.2):
    return kin.tool_down_ik(x, y, q5)


# --- IK -------------------------------------------------------------------------------------------


def test_dh_lengths_read_from_the_plant_are_the_spec_table(kin):
    g = kin.dh
    assert_allclose([g.d1, g.a1, g.a2, g.a3, g.d5], [0.349, 0.016, 0.221, 0.221, 0.145], rtol=0, atol=1e-12)


@pytest.mark.parametrize("table_z", [0.0, 0.05, -0.01])
@pytest.mark.parametrize(
    "x, y, q5", [(0.40, 0.0, 0.0), (0.35, 0.05, 0.5), (0.30, 0.0, -0.5), (0.2, -0.25, 3.0), (-0.1, 0.3, 0.0)]
)
def test_ik_puts_the_tip_on_the_table_with_the_tool_down(table_z, x, y, q5):
    kin = ConstraintKinematics(make_arm_plant(load_scenario("paper")), table_z)
    q = kin.tool_down_ik(x, y, q5)
    X = kin.tool_pose(q)
    assert_allclose(X.translation(), [x, y, table_z], rtol=0, atol=1e-9)
    assert_allclose(X.rotation().matrix()[:, 2], [0, 0, -1], rtol=0, atol=1e-12)
    assert_allclose(q[1] + q[2] + q[3], -math.pi / 2, rtol=0, atol=1e-14)
    assert q[2] < 0  # elbow up
    assert q[4] == q5
    assert abs(kin.h(q)) < 1e-12


def test_ik_at_the_circle_centre_gives_the_spec_angles(kin):
    q = np.degrees(kin.tool_down_ik(0.35, 0.0, 0.0))
    assert_allclose(q[1:4], [-3.7, -55.4, -30.9], rtol=0, atol=0.05)


@pytest.mark.parametrize("x, y", [(0.7, 0.0), (0.0, 0.45), (0.42, 0.0)])
def test_ik_out_of_reach_names_the_point(kin, x, y):
    with pytest.raises(ValueError, match=rf"\({x:.4f}, {y:.4f}, 0.0000\) m is out of reach"):
        kin.tool_down_ik(x, y, 0.0)


# --- h, J_h, L ---------------------------------------------------------------------------------


@pytest.mark.parametrize("q", GENERIC_Q)
def test_J_h_equals_central_differences_of_h(kin, q):
    d = 1e-6
    fd = np.array([(kin.h(q + d * e) - kin.h(q - d * e)) / (2 * d) for e in np.eye(5)])
    assert_allclose(kin.J_h(q)[0], fd, rtol=0, atol=1e-9)


@pytest.mark.parametrize("q", GENERIC_Q + [np.array([0.0, -0.0646, -0.9669, -0.5393, 0.0])])
def test_L_has_identity_rows_and_annihilates_J_h(kin, q):
    e = kin.evaluate(q)
    assert e.J_h.shape == (1, 5) and e.L.shape == (5, 4)
    assert_allclose(e.L[THETA1_INDEX], np.eye(4), rtol=0, atol=0)
    assert_allclose(e.J_h @ e.L, np.zeros((1, 4)), rtol=0, atol=1e-10)


def test_omega_solves_h_and_recovers_the_ik_shoulder(kin):
    q = task_q(kin)
    for guess in (q[1] - 0.2, q[1], q[1] + 0.1):
        q2 = kin.omega(theta1_of(q), guess)
        assert_allclose(q2, q[1], rtol=0, atol=1e-10)
    for theta1 in (theta1_of(q) + [0.1, 0.05, -0.1, 0.3], theta1_of(GENERIC_Q[0])):
        q_on = kin.q_of_theta1(theta1, q[1])
        assert abs(kin.h(q_on)) < 1e-12
        assert_allclose(q_on[THETA1_INDEX], theta1, rtol=0, atol=0)


def test_omega_without_solution_names_theta1(kin):
    # Folded elbow: the tip sweeps a circle of radius 0.30 m about the shoulder 0.349 m up.
    theta1 = np.array([0.0, -2.2, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"Omega\(theta1 = \[ 0\.  +-2\.2 .*out of reach"):
        kin.omega(theta1, -0.5)


def test_L_row_is_the_derivative_of_omega(kin):
    q = task_q(kin)
    t1 = theta1_of(q)
    d = 1e-6
    fd = [(kin.omega(t1 + d * e, q[1]) - kin.omega(t1 - d * e, q[1])) / (2 * d) for e in np.eye(4)]
    assert_allclose(kin.L(q)[1], fd, rtol=0, atol=1e-8)


# --- Ldot and (P-8) -----------------------------------------------------------------------------


def constrained_motion(kin, q0, theta1dot, theta1ddot=np.zeros(4)):
    t1 = theta1_of(q0)
    return lambda t: kin.q_of_theta1(t1 + t * theta1dot + 0.5 * t**2 * theta1ddot, q0[1])


@pytest.mark.parametrize("theta1dot", [np.array([0.3, -0.4, 0.2, 1.0]), np.array([-0.1, 0.7, -0.5, 0.0])])
def test_Ldot_equals_a_finite_difference_of_L_along_a_motion_on_the_table(kin, theta1dot):
    q0 = task_q(kin)
    q_t = constrained_motion(kin, q0, theta1dot)
    d = 1e-5
    fd = (kin.L(q_t(d)) - kin.L(q_t(-d))) / (2 * d)
    assert_allclose(kin.Ldot(q0, theta1dot), fd, rtol=0, atol=1e-9)
    w = np.array([0.2, 0.1, -0.3, 0.5])
    assert_allclose(kin.Ldot_times(q0, theta1dot, w), kin.Ldot(q0, theta1dot) @ w, rtol=0, atol=1e-13)


@pytest.mark.parametrize("q", GENERIC_Q)
def test_Ldot_off_the_table_is_the_derivative_along_qdot_equal_L_theta1dot(kin, q):
    theta1dot = np.array([0.3, -0.4, 0.2, 1.0])
    qdot = kin.L(q) @ theta1dot
    d = 1e-6
    fd = (kin.L(q + d * qdot) - kin.L(q - d * qdot)) / (2 * d)
    assert_allclose(kin.Ldot(q, theta1dot), fd, rtol=0, atol=1e-9)


def test_qddot_is_L_theta1ddot_plus_Ldot_theta1dot(kin):
    q0 = task_q(kin)
    theta1dot = np.array([0.3, -0.4, 0.2, 1.0])
    theta1ddot = np.array([-0.5, 0.8, 0.3, -1.0])
    q_t = constrained_motion(kin, q0, theta1dot, theta1ddot)
    d = 1e-4
    qm, q_0, qp = q_t(-d), q_t(0.0), q_t(d)
    assert_allclose((qp - qm) / (2 * d), kin.L(q_0) @ theta1dot, rtol=0, atol=1e-8)  # (P-7)
    qddot = kin.L(q_0) @ theta1ddot + kin.Ldot(q_0, theta1dot) @ theta1dot  # (P-8)
    assert_allclose((qp - 2 * q_0 + qm) / d**2, qddot, rtol=0, atol=1e-6)


# --- J_b and the pose ---------------------------------------------------------------------------


@pytest.mark.parametrize("q", GENERIC_Q)
def test_J_b_equals_central_differences_of_the_tool_pose(kin, q):
    X = kin.tool_pose(q)
    R = X.rotation().matrix()
    d = 1e-6
    fd = np.zeros((6, 5))
    for j, e in enumerate(np.eye(5)):
        Xp, Xm = kin.tool_pose(q + d * e), kin.tool_pose(q - d * e)
        dR = (Xp.rotation().matrix() - Xm.rotation().matrix()) / (2 * d)
        fd[:3, j] = unskew(R.T @ dR)
        fd[3:, j] = R.T @ (Xp.translation() - Xm.translation()) / (2 * d)
    J_b = kin.J_b(q)
    assert J_b.shape == (6, 5)
    assert_allclose(J_b, fd, rtol=0, atol=1e-9)
    # J_h is the world-z row of J_b's translational part.
    assert_allclose((R @ J_b[3:])[2], kin.J_h(q)[0], rtol=0, atol=1e-15)


def test_evaluate_caches_per_q_and_never_goes_stale(kin):
    q_a, q_b = GENERIC_Q[0], GENERIC_Q[1]
    e_a = kin.evaluate(q_a)
    assert kin.evaluate(q_a.copy()) is e_a
    h_a = e_a.h
    kin.evaluate(q_b)
    kin.omega(theta1_of(task_q(kin)), -0.3)  # Newton moves the private context
    kin.Ldot(q_b, np.ones(4))  # bias calls set its velocities
    assert kin.evaluate(q_a).h == h_a
    assert_allclose(kin.bias_D(q_a, np.zeros(5)), np.zeros(3), rtol=0, atol=0)


def test_q_of_and_theta1_of_are_inverse():
    q = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert_allclose(theta1_of(q), [1, 3, 4, 5])
    assert_allclose(q_of(theta1_of(q), q[1]), q)


@pytest.mark.parametrize("seed", range(6))
def test_closed_form_tool_down_motion_equals_drakes(kin, seed):
    """The reference's closed-form (q, qdot, qddot) against `tool_down_rates` (Drake's J_D and
    its bias acceleration) at random points, velocities and accelerations of the tip."""
    rng = np.random.default_rng(seed)
    p = np.array([rng.uniform(0.2, 0.33), rng.uniform(-0.15, 0.15)])
    p_dot, p_ddot = rng.normal(0, 0.2, 2), rng.normal(0, 1.0, 2)
    q5, q5_dot, q5_ddot = rng.normal(0, 1.0, 3)
    q, qdot, qddot = kin.tool_down_motion(p, p_dot, p_ddot, q5, q5_dot, q5_ddot)
    assert_allclose(q, kin.tool_down_ik(p[0], p[1], q5), atol=0)
    qdot_drake, qddot_drake = kin.tool_down_rates(q, p_dot, p_ddot, q5_dot, q5_ddot)
    assert_allclose(qdot, qdot_drake, rtol=0, atol=1e-12)
    assert_allclose(qddot, qddot_drake, rtol=0, atol=1e-10)
    assert np.max(np.abs(qddot)) > 0.1  # a real motion, not zeros on both sides


@pytest.mark.parametrize("seed", range(6))
def test_closed_form_task_motion_equals_the_jacobians(kin, seed):
    """The general task map's closed form (D anywhere in reach, the pitch and the roll moving)
    against the same through the kinematics' J_D and its bias acceleration, at random points,
    pitches and rates; and `task_motion` is one row of `task_motion_many`."""
    rng = np.random.default_rng(100 + seed)
    p = np.array([rng.uniform(0.2, 0.33), rng.uniform(-0.15, 0.15), rng.uniform(0.0, 0.15)])
    p_dot, p_ddot = rng.normal(0, 0.2, 3), rng.normal(0, 1.0, 3)
    gamma = (rng.uniform(-2.0, -1.0), rng.normal(0, 0.5), rng.normal(0, 2.0))
    q5 = tuple(rng.normal(0, 1.0, 3))
    q, qdot, qddot = kin.task.task_motion(p, p_dot, p_ddot, gamma, q5)
    assert_allclose(q, kin.task_ik(p, gamma[0], q5[0]), rtol=0, atol=1e-14)
    q_j, qdot_j, qddot_j = kin.task.task_motion_by_jacobian(p, p_dot, p_ddot, gamma, q5)
    assert_allclose(qdot, qdot_j, rtol=0, atol=1e-12)
    assert_allclose(qddot, qddot_j, rtol=0, atol=1e-10)
    assert abs(qdot[3] - (gamma[1] - qdot[1] - qdot[2])) < 1e-14 and np.max(np.abs(qddot)) > 0.1
    many = kin.task.task_motion_many(p[None], p_dot[None], p_ddot[None], tuple(np.array([g]) for g in gamma),
                                     tuple(np.array([v]) for v in q5))
    for a, b in zip(many, (q, qdot, qddot)):
        assert_allclose(a[0], b, rtol=0, atol=0)


def test_task_motion_refuses_a_point_out_of_reach_by_name(kin):
    with pytest.raises(ValueError, match=r"point \(x, y, z\) = \(0\.9000.*out of reach"):
        kin.task.task_motion((0.9, 0.0, 0.1), np.zeros(3), np.zeros(3), (-1.5, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert kin.task.task_motion_many(np.array([[0.3, 0.0, 0.1], [0.9, 0.0, 0.1]]), np.zeros((2, 3)), np.zeros((2, 3)),
                                     (np.full(2, -1.5), np.zeros(2), np.zeros(2)),
                                     (np.zeros(2), np.zeros(2), np.zeros(2))) is None


# --- the closed form against Drake -----------------------------------------------------------------


def test_closed_form_kinematics_equal_drakes_at_random_q(kin):
    """evaluate() (screw axes read from the plant, numba) against Drake's CalcPoseInWorld and
    CalcJacobianSpatialVelocity, everywhere in the joint ranges and beyond (L relatively: its q2
    row divides by dh/dq2)."""
    rng = np.random.default_rng(7)
    for q in rng.uniform(-3.0, 3.0, size=(200, 5)):
        fast, drake = kin.evaluate(q), kin.evaluate_with_drake(q)
        assert fast is not drake
        for name in ("J_b", "J_D", "J_h", "L", "R_WD", "p_WD"):
            assert_allclose(getattr(fast, name), getattr(drake, name), rtol=1e-11, atol=1e-12, err_msg=name)
        assert fast.h == pytest.approx(drake.h, abs=1e-13)
    # And the pose it hands out is a Drake RigidTransform.
    X = kin.evaluate(GENERIC_Q[0]).X_WD
    assert_allclose(X.GetAsMatrix4(), kin.evaluate_with_drake(GENERIC_Q[0]).X_WD.GetAsMatrix4(), rtol=0, atol=1e-12)


def test_closed_form_bias_acceleration_equals_drakes(kin):
    """Jdot_D v (the acceleration of D at qddot = 0, behind Jdot_h, Ldot and the reference's
    qddot_d) against Drake's CalcBiasTranslationalAcceleration at random (q, v)."""
    rng = np.random.default_rng(11)
    for _ in range(100):
        q, v = rng.uniform(-3.0, 3.0, 5), rng.uniform(-2.0, 2.0, 5)
        assert_allclose(kin.bias_D(q, v), kin.bias_D_with_drake(q, v), rtol=0, atol=1e-12)
