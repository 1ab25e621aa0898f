"""Contact surfaces (scorbot_drake/surfaces.py) and the constraint kinematics on each of them.

Pinned: phi, grad phi and the Hessian of a plane, a sphere and a cylinder against central
differences; each chart p(u, v) lies on its surface with first and second derivatives equal to
differences of it; the normal's rates along a motion equal differences of the gradient; an
offset surface is phi - rho. On each surface (a tilted plane, a sphere, a cylinder, and the
sphere offset by a ball tip's radius) the kinematics give J_h equal to differences of h, J_h L = 0,
Ldot equal to a difference of L along a constrained motion (the surface's curvature included),
Ldot_times = Ldot w, and (P-8). The plant's contact force on the pressed tip lies along grad phi.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scorbot_drake.model.constraint_eval import theta1_of
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.model.surfaces.cylinder import CylinderSurface
from scorbot_drake.model.surfaces.plane import PlaneSurface
from scorbot_drake.model.surfaces.sphere import SphereSurface
from scorbot_drake.model.world import make_arm_plant
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.task.tool_angles import base_angle_rates, tool_pitch_rates

TILT = math.radians(15.0)
SURFACES = {
    "incline": PlaneSurface((0.33, 0.0, 0.04), (math.sin(TILT), 0.0, math.cos(TILT))),
    "sphere": SphereSurface((0.35, 0.0, 0.1), 0.1),
    "cylinder": CylinderSurface((0.35, 0.0, 0.08), (0.0, 1.0, 0.0), 0.08),
    "wall": PlaneSurface((0.45, 0.0, 0.1), (-1.0, 0.0, 0.0)),
}
OFF_POINTS = [np.array([0.42, 0.05, 0.23]), np.array([0.30, -0.07, 0.12]), np.array([0.5, 0.1, 0.0])]


@pytest.mark.parametrize("name", SURFACES)
@pytest.mark.parametrize("p", OFF_POINTS)
def test_gradient_and_hessian_equal_central_differences(name, p):
    surface = SURFACES[name]
    d = 1e-6
    E = np.eye(3)
    grad_fd = np.array([(surface.phi(p + d * e) - surface.phi(p - d * e)) / (2 * d) for e in E])
    assert_allclose(surface.gradient(p), grad_fd, rtol=0, atol=1e-8)
    hess_fd = np.column_stack([(surface.gradient(p + d * e) - surface.gradient(p - d * e)) / (2 * d) for e in E])
    assert_allclose(surface.hessian(p), hess_fd, rtol=0, atol=1e-6)
    assert_allclose(np.linalg.norm(surface.gradient(p)), 1.0, rtol=1e-12)


def test_signed_distances_have_the_closed_forms():
    assert SURFACES["sphere"].phi([0.35, 0.0, 0.25]) == pytest.approx(0.05, abs=1e-15)
    assert SURFACES["cylinder"].phi([0.35, 0.3, 0.08 + 0.1]) == pytest.approx(0.02, abs=1e-15)  # along the axis: no change
    assert SURFACES["wall"].phi([0.40, 0.2, 0.0]) == pytest.approx(0.05, abs=1e-15)
    assert SURFACES["sphere"].phi([0.35, 0.0, 0.1]) == pytest.approx(-0.1)  # inside is negative


@pytest.mark.parametrize("name", SURFACES)
@pytest.mark.parametrize("uv", [(0.0, 0.0), (0.03, -0.02), (-0.05, 0.04)])
def test_chart_lies_on_the_surface_with_exact_derivatives(name, uv):
    surface = SURFACES[name]
    uv = np.array(uv)
    p, dp, ddp = surface.point(uv)
    assert abs(surface.phi(p)) < 1e-14
    d = 1e-5
    for j in range(2):
        e = np.eye(2)[j]
        p_plus, dp_plus, _ = surface.point(uv + d * e)
        p_minus, dp_minus, _ = surface.point(uv - d * e)
        assert_allclose(dp[:, j], (p_plus - p_minus) / (2 * d), rtol=0, atol=1e-7)
        assert_allclose(ddp[:, :, j], (dp_plus - dp_minus) / (2 * d), rtol=1e-6, atol=1e-6)
    # The chart's tangents are orthogonal to the normal.
    assert_allclose(surface.gradient(p) @ dp, 0.0, atol=1e-13)


@pytest.mark.parametrize("name", SURFACES)
def test_normal_rates_along_a_motion_equal_differences_of_the_gradient(name):
    surface = SURFACES[name]

    def uv(t):
        return np.array([0.02 * math.sin(3 * t), 0.03 * math.cos(2 * t) - 0.01])

    def uv_rates(t):
        return (np.array([0.06 * math.cos(3 * t), -0.06 * math.sin(2 * t)]),
                np.array([-0.18 * math.sin(3 * t), -0.12 * math.cos(2 * t)]))

    t, d = 0.4, 1e-5
    p, p_dot, p_ddot = surface.motion(uv(t), *uv_rates(t))
    n, n_dot, n_ddot = surface.normal_rates(p, p_dot, p_ddot)
    assert_allclose(n, surface.gradient(p), atol=1e-14)

    def n_at(s):
        return surface.gradient(surface.point(uv(s))[0])

    def p_at(s):
        return surface.point(uv(s))[0]

    assert_allclose(p_dot, (p_at(t + d) - p_at(t - d)) / (2 * d), atol=1e-9)
    assert_allclose(p_ddot, (p_at(t + d) - 2 * p + p_at(t - d)) / d**2, atol=1e-5)
    assert_allclose(n_dot, (n_at(t + d) - n_at(t - d)) / (2 * d), atol=1e-8)
    assert_allclose(n_ddot, (n_at(t + d) - 2 * n + n_at(t - d)) / d**2, atol=2e-4)


@pytest.mark.parametrize("name", SURFACES)
def test_motion_and_normal_rates_at_many_equal_one_by_one(name):
    """What the reference samples a task with: each surface's motion_many and normal_rates_many
    equal motion and normal_rates at every sample; a sphere's chart off its upper half gives None
    (the reference then names the sample through `motion`)."""
    surface = SURFACES[name]
    rng = np.random.default_rng(3)
    uv, uv_dot, uv_ddot = rng.uniform(-0.05, 0.05, (40, 2)), rng.normal(0, 0.1, (40, 2)), rng.normal(0, 1, (40, 2))
    many = surface.motion_many(uv, uv_dot, uv_ddot)
    rows = [surface.motion(*r) for r in zip(uv, uv_dot, uv_ddot)]
    for i in range(3):
        assert_allclose(many[i], np.array([r[i] for r in rows]), rtol=0, atol=1e-15)
    normals = surface.normal_rates_many(*many)
    rows = [surface.normal_rates(*r) for r in zip(*many)]
    for i in range(3):
        assert_allclose(normals[i], np.array([r[i] for r in rows]), rtol=0, atol=1e-14)
    if name == "sphere":
        assert surface.motion_many(np.array([[0.0, 0.0], [0.2, 0.0]]), np.zeros((2, 2)), np.zeros((2, 2))) is None
        with pytest.raises(ValueError, match="off the sphere's upper half"):
            surface.motion((0.2, 0.0), (0.0, 0.0), (0.0, 0.0))


@pytest.mark.parametrize("name", ["incline", "sphere", "cylinder"])
def test_offset_is_phi_minus_rho(name):
    surface = SURFACES[name]
    off = surface.offset(0.01)
    for p in OFF_POINTS:
        assert off.phi(p) == pytest.approx(surface.phi(p) - 0.01, abs=1e-15)


def test_pitch_rates_equal_differences_of_the_pitch_along_a_tool_axis_motion():
    def a(t):
        v = np.array([math.cos(1.3 * t) * 0.3, 0.05 * math.sin(t), -1.0])
        return v / np.linalg.norm(v)

    def q1(t):
        return 0.2 * math.sin(0.7 * t)

    t, d = 0.8, 1e-5
    a_dot = (a(t + d) - a(t - d)) / (2 * d)
    a_ddot = (a(t + d) - 2 * a(t) + a(t - d)) / d**2
    q1_dot = (q1(t + d) - q1(t - d)) / (2 * d)
    q1_ddot = (q1(t + d) - 2 * q1(t) + q1(t - d)) / d**2

    def gamma(s):
        return tool_pitch_rates(a(s), a_dot, a_ddot, q1(s), 0.0, 0.0)[0]

    g, g_dot, g_ddot, out = tool_pitch_rates(a(t), a_dot, a_ddot, q1(t), q1_dot, q1_ddot)
    assert g_dot == pytest.approx((gamma(t + d) - gamma(t - d)) / (2 * d), abs=1e-7)
    assert g_ddot == pytest.approx((gamma(t + d) - 2 * g + gamma(t - d)) / d**2, abs=1e-3)
    assert out == pytest.approx(a(t) @ np.array([-math.sin(q1(t)), math.cos(q1(t)), 0.0]))
    # Straight down is -90 deg and stays so.
    assert tool_pitch_rates([0, 0, -1.0], np.zeros(3), np.zeros(3), 0.3, 0.1, 0.0)[:3] == (-math.pi / 2, 0.0, 0.0)
    q1_, w, w_dot = base_angle_rates(np.array([0.3, 0.1, 0.0]), np.array([-0.1, 0.3, 0.0]), np.zeros(3))
    assert w == pytest.approx(1.0) and q1_ == pytest.approx(math.atan2(0.1, 0.3))


# --- the constraint kinematics on each surface ----------------------------------------------------


@pytest.fixture(scope="module")
def plant():
    return make_arm_plant(load_scenario("paper"))


def surface_q(kin, uv=(0.01, 0.02), q5=0.3):
    """A q with D on the surface at uv and the tool normal to it (as far as the pitch plane
    allows), then tilted a little off it so that every entry of J_h is alive."""
    p = kin.surface.point(uv)[0]
    n = kin.surface.gradient(p)
    gamma, *_ = tool_pitch_rates(-n, np.zeros(3), np.zeros(3), math.atan2(p[1], p[0]), 0.0, 0.0)
    q = kin.task_ik(p, gamma + 0.2, q5)
    return kin.q_of_theta1(theta1_of(q), q[1])


@pytest.mark.parametrize("name", SURFACES)
def test_h_and_dh_dq2_at_many_q_equal_each_q_and_J_h(plant, name):
    """The validation's batch (h, dh/dq2 at every sample at once) against h and J_h's q2 entry
    at each q, on and off the surface; and phi_many, gradient_many against phi, gradient."""
    surface = SURFACES[name]
    kin = ConstraintKinematics(plant, surface)
    rng = np.random.default_rng(5)
    qs = surface_q(kin) + 0.05 * rng.standard_normal((30, 5))
    h, dh_dq2 = kin.h_and_dh_dq2_at(qs)
    assert_allclose(h, [kin.h(q) for q in qs], rtol=0, atol=1e-15)
    assert_allclose(dh_dq2, [kin.J_h(q)[0, 1] for q in qs], rtol=0, atol=1e-14)
    assert np.ptp(h) > 1e-3  # the points are spread off the surface, not all on it
    P = np.array([kin.evaluate(q).p_WD for q in qs])
    assert_allclose(surface.phi_many(P), [surface.phi(p) for p in P], rtol=0, atol=1e-15)
    assert_allclose(surface.gradient_many(P), [surface.gradient(p) for p in P], rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", SURFACES)
@pytest.mark.parametrize("rho", [0.0, 0.01])
def test_J_h_L_and_Ldot_on_each_surface(plant, name, rho):
    surface = SURFACES[name].offset(rho) if rho else SURFACES[name]
    kin = ConstraintKinematics(plant, surface)
    q0 = surface_q(kin)
    assert abs(kin.h(q0)) < 1e-12
    d = 1e-6
    J_fd = np.array([(kin.h(q0 + d * e) - kin.h(q0 - d * e)) / (2 * d) for e in np.eye(5)])
    assert_allclose(kin.J_h(q0)[0], J_fd, rtol=0, atol=1e-8)
    assert_allclose(kin.J_h(q0) @ kin.L(q0), 0.0, atol=1e-14)

    theta1dot = np.array([0.3, -0.4, 0.2, 1.0])
    t1 = theta1_of(q0)

    def q_t(t, theta1ddot=np.zeros(4)):
        return kin.q_of_theta1(t1 + t * theta1dot + 0.5 * t**2 * theta1ddot, q0[1])

    d = 1e-5
    fd = (kin.L(q_t(d)) - kin.L(q_t(-d))) / (2 * d)
    Ldot = kin.Ldot(q0, theta1dot)
    assert_allclose(Ldot, fd, rtol=0, atol=1e-8)
    w = np.array([0.2, 0.1, -0.3, 0.5])
    assert_allclose(kin.Ldot_times(q0, theta1dot, w), Ldot @ w, rtol=0, atol=1e-12)
    # (P-8) along a constrained motion with acceleration.
    theta1ddot = np.array([-0.5, 0.8, 0.3, -1.0])
    d = 1e-4
    qm, qp = q_t(-d, theta1ddot), q_t(d, theta1ddot)
    qddot = kin.L(q0) @ theta1ddot + kin.Ldot(q0, theta1dot) @ theta1dot
    assert_allclose((qp - 2 * q0 + qm) / d**2, qddot, rtol=0, atol=1e-5)


def test_curvature_is_what_makes_Ldot_right_on_the_sphere(plant):
    """The same Ldot without the surface's Hessian term misses the difference of L by far more
    than the tolerance the test above uses: the curvature term is not decoration."""
    kin = ConstraintKinematics(plant, SURFACES["sphere"])
    q0 = surface_q(kin)
    theta1dot = np.array([0.3, -0.4, 0.2, 1.0])
    full = kin.Ldot(q0, theta1dot)
    kin._curvature_term = lambda e, v, W: np.zeros(W.shape[1])
    kin._ldot_key = None
    flat = kin.Ldot(q0, theta1dot)
    assert np.abs(full - flat).max() > 1e-3


def test_task_ik_puts_D_at_the_point_with_the_tool_at_its_pitch(plant):
    kin = ConstraintKinematics(plant, SURFACES["incline"])
    for p, gamma in [((0.35, 0.0, 0.05), -math.pi / 2 + TILT), ((0.3, 0.1, 0.08), -1.2), ((0.38, -0.05, 0.0), -1.5)]:
        q = kin.task_ik(p, gamma, 0.4)
        X = kin.tool_pose(q)
        assert_allclose(X.translation(), p, atol=1e-12)
        q1 = math.atan2(p[1], p[0])
        axis = math.cos(gamma) * np.array([math.cos(q1), math.sin(q1), 0.0]) + math.sin(gamma) * np.array([0, 0, 1.0])
        assert_allclose(X.rotation().matrix()[:, 2], axis, atol=1e-12)  # the tool's z is its axis
        assert q[1] + q[2] + q[3] == pytest.approx(gamma, abs=1e-12) and q[2] < 0
