"""The adaptive model-based controller (SPEC section 5) and its regressor.

Pinned here:
- the parameter layout (5 links x 10, the roll group lumped on the flange, 5 viscous
  coefficients) and a_true read from the plant and the scenario;
- Y a_true + M_r qr_ddot equals Drake's inverse dynamics of the arm plant with its reflected
  inertia plus B qr_dot, against independent Drake calls (CalcInverseDynamics at qr_dot = qdot;
  CalcMassMatrix, a polarised CalcBiasTerm and CalcGravityGeneralizedForces at qr_dot != qdot);
- the C of Y is the Christoffel form: C(q, v) w = C(q, w) v, C(q, v) v is Drake's bias term,
  and Mdot - 2C is skew;
- Y is linear in the parameters: Y a equals the inverse dynamics of a plant holding a, for
  physical a1, a2 and a1 + 2 a2;
- the controller alone: state a_hat (55), a_hat(0) = initial_fraction a_true, outputs and time
  derivatives equal f_hat = Y a_hat + M_r qr_ddot, u of (P-17) (scorbot_drake/control/law.py) and
  Gamma Y^T L s from their parts;
- closed loop without dry friction: the true parameters track better than 0.2 of them.
"""

import copy

import numpy as np
import pytest
from conftest import distinct_gains, fix_controller_inputs
from numpy.testing import assert_allclose
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import MultibodyForces, SpatialInertia

from scorbot_drake.control import HybridForceController, law
from scorbot_drake.control.adaptive import AdaptiveCompensator, Regressor
from scorbot_drake.control.registry import controller_names, make_controller
from scorbot_drake.model.inertial import (
    LINK_BODIES,
    NUM_LINK_PARAMETERS,
    NUM_PARAMETERS,
    VISCOUS,
    link_parameters,
    parameter_names,
    parameters_of,
    set_link_parameters,
)
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.model.world import make_arm_plant
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.task.reference import initial_state

THETA1 = [0, 2, 3, 4]
GEAR = np.array([638.0, 511.0, 511.0, 126.0, 126.0])


@pytest.fixture(scope="module")
def setup():
    s = distinct_gains(load_scenario("paper"))
    s.controller.adaptive.Gamma = 0.7
    s.controller.adaptive.initial_fraction = 0.4
    kin = ConstraintKinematics.from_scenario(s)
    q0, _ = initial_state(s)
    return s, kin, q0


@pytest.fixture(scope="module")
def model(setup):
    """A float arm plant (the truth) and a regressor on its own copy."""
    s = setup[0]
    plant = make_arm_plant(s)
    reg = Regressor(make_arm_plant(s))
    return s, plant, reg, reg.true_parameters(s.joint_friction.viscous)


def random_state(rng):
    q = rng.uniform(-2.0, 2.0, 5)
    qdot, w, a = rng.normal(0.0, 1.0, (3, 5))
    return q, qdot, w, a


def inverse_dynamics(plant, context, q, v, vdot):
    """Drake's M vdot + C(q, v) v + G(q), reflected inertia included."""
    plant.SetPositions(context, q)
    plant.SetVelocities(context, v)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, forces)
    return plant.CalcInverseDynamics(context, vdot, forces)


def christoffel_times(plant, context, q, v, w):
    """C(q, v) w by polarisation of Drake's bias term, computed here on its own."""
    plant.SetPositions(context, q)

    def bias(x):
        plant.SetVelocities(context, x)
        return plant.CalcBiasTerm(context)

    return (bias(v + w) - bias(v - w)) / 4.0


def C_of_model(reg, a, q, v, w):
    """C(q, v) w out of the model: Y(q, v, w, 0) a - Y(q, v, 0, 0) a - B w."""
    zero = np.zeros(5)
    return reg.model_torque(a, q, v, w, zero) - reg.model_torque(a, q, v, zero, zero) - a[VISCOUS] * w


# --- the parameters ---------------------------------------------------------------------------


def test_parameter_layout_and_truth(model):
    s, plant, reg, a = model
    assert NUM_PARAMETERS == 55 == len(parameter_names()) == a.size
    names = parameter_names()
    assert names[0] == "turret.m" and names[10] == "upper_arm.m" and names[49] == "roll_flange.Iyz"
    assert names[50:] == ["b1", "b2", "b3", "b4", "b5"]
    masses = {body: plant.GetBodyByName(body).default_mass() for body in LINK_BODIES}
    assert_allclose(a[0:50:10], [masses["turret"], 1.6, 1.3, 0.5, masses["roll_flange"] + 0.05], rtol=1e-14)
    assert_allclose(a[VISCOUS], s.joint_friction.viscous, rtol=0)
    # The roll group about the flange origin: the tool (0.05 kg, com 0.135 m along the flange's
    # z axis) joins the flange (0.45 kg, com at 0.0925 m).
    group = a[40:50]
    assert group[3] == pytest.approx(0.45 * 0.0925 + 0.05 * 0.135, rel=1e-12)
    assert_allclose(group[1:3], 0.0, atol=1e-15)
    # The reflected rotor inertia is known: gear_ratio^2 x 2e-6 kg m^2.
    assert_allclose(reg.M_r, GEAR**2 * 2e-6, rtol=1e-12)


def test_lumped_roll_group_leaves_the_dynamics_unchanged(model):
    """The truth set back into a plant (group on the flange, a zero tool) gives the same
    inverse dynamics and mass matrix as the URDF's two bodies."""
    s, plant, reg, a = model
    ctx0 = plant.CreateDefaultContext()
    ctx1 = plant.CreateDefaultContext()
    set_link_parameters(plant, ctx1, a[:NUM_LINK_PARAMETERS])
    assert plant.GetBodyByName("tool").get_mass(ctx1) == 0.0
    rng = np.random.default_rng(11)
    for _ in range(3):
        q, v, _, vd = random_state(rng)
        assert_allclose(inverse_dynamics(plant, ctx1, q, v, vd), inverse_dynamics(plant, ctx0, q, v, vd), atol=1e-12)
        assert_allclose(plant.CalcMassMatrix(ctx1), plant.CalcMassMatrix(ctx0), atol=1e-14)
    assert_allclose(link_parameters(plant, ctx1), a[:NUM_LINK_PARAMETERS], atol=1e-15)


# --- the regressor against Drake ------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_Y_a_true_equals_inverse_dynamics_at_qr_dot_equal_qdot(model, seed):
    """Y a_true + M_r qddot = M qddot + C qdot + G + B qdot: Drake's inverse dynamics + B qdot."""
    s, plant, reg, a = model
    rng = np.random.default_rng(seed)
    q, qdot, _, qddot = random_state(rng)
    want = inverse_dynamics(plant, plant.CreateDefaultContext(), q, qdot, qddot) + a[VISCOUS] * qdot
    assert_allclose(reg.model_torque(a, q, qdot, qdot, qddot), want, rtol=0, atol=1e-9)


def test_compiled_regressor_equals_the_autodiff_one(model):
    """Y from the compiled Newton-Euler recursion against Y from Drake's AutoDiff inverse
    dynamics, column by column, at random states far from the task."""
    s, plant, reg, a = model
    rng = np.random.default_rng(42)
    for _ in range(30):
        q, qdot, qr_dot, qr_ddot = (rng.uniform(-3.0, 3.0, 5) for _ in range(4))
        assert_allclose(reg.links(q, qdot, qr_dot, qr_ddot), reg.links_autodiff(q, qdot, qr_dot, qr_ddot), rtol=0, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_Y_a_true_term_by_term(model, seed):
    """qr_dot != qdot: M qr_ddot (CalcMassMatrix, with the reflected inertia) + C(q, qdot) qr_dot
    (polarised CalcBiasTerm) + G (-CalcGravityGeneralizedForces) + B qr_dot."""
    s, plant, reg, a = model
    rng = np.random.default_rng(100 + seed)
    q, qdot, qr_dot, qr_ddot = random_state(rng)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    M = plant.CalcMassMatrix(ctx)
    G = -plant.CalcGravityGeneralizedForces(ctx)
    C_w = christoffel_times(plant, ctx, q, qdot, qr_dot)
    want = M @ qr_ddot + C_w + G + a[VISCOUS] * qr_dot
    assert_allclose(reg.model_torque(a, q, qdot, qr_dot, qr_ddot), want, rtol=0, atol=1e-9)
    # The reflected inertia is Drake's (in M) and the model's known part, not in Y.
    assert_allclose(np.diag(M) - np.diag(plant.CalcMassMatrix(_without_rotors(plant, ctx))), reg.M_r, rtol=1e-12)
    Y = reg.compute(q, qdot, qr_dot, qr_ddot)
    assert_allclose(Y @ a + reg.M_r * qr_ddot, want, atol=1e-9)


def _without_rotors(plant, ctx):
    ctx = ctx.Clone()
    for i in plant.GetJointActuatorIndices():
        plant.get_joint_actuator(i).SetRotorInertia(ctx, 0.0)
    return ctx


@pytest.mark.parametrize("seed", range(3))
def test_C_is_the_christoffel_form(model, seed):
    s, plant, reg, a = model
    rng = np.random.default_rng(200 + seed)
    q, v, w, _ = random_state(rng)
    ctx = plant.CreateDefaultContext()
    # Symmetric in its two velocities, and C(q, v) v is Drake's bias term.
    assert_allclose(C_of_model(reg, a, q, v, w), C_of_model(reg, a, q, w, v), atol=1e-12)
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    assert_allclose(C_of_model(reg, a, q, v, v), plant.CalcBiasTerm(ctx), atol=1e-11)
    # Mdot - 2 C(q, v) is skew (the property the Lyapunov argument of the adaptive law uses).
    C = np.column_stack([C_of_model(reg, a, q, v, e) for e in np.eye(5)])
    h = 1e-5
    plant.SetPositions(ctx, q + h * v)
    M_plus = plant.CalcMassMatrix(ctx)
    plant.SetPositions(ctx, q - h * v)
    Mdot = (M_plus - plant.CalcMassMatrix(ctx)) / (2 * h)
    N = Mdot - 2 * C
    assert_allclose(N + N.T, 0.0, atol=1e-8)
    assert np.max(np.abs(N)) > 1e-3  # not trivially zero


def random_physical_link(rng):
    """A solid box of random mass and size, rotated, its centre of mass off the body origin."""
    m = rng.uniform(0.2, 3.0)
    M = SpatialInertia.SolidBoxWithMass(m, *rng.uniform(0.02, 0.3, 3))
    M = M.ReExpress(RotationMatrix.MakeFromOneVector(rng.normal(size=3), 2))
    return parameters_of(M.Shift(-rng.uniform(-0.15, 0.15, 3)))  # about Bo: p_BcmBo = -p_BoBcm


def test_Y_is_linear_in_the_parameters(model):
    """Y a equals the inverse dynamics of a plant holding a, for a1, a2 and a1 + 2 a2."""
    s, plant, reg, a = model
    rng = np.random.default_rng(7)
    a1 = np.concatenate([random_physical_link(rng) for _ in LINK_BODIES])
    a2 = np.concatenate([random_physical_link(rng) for _ in LINK_BODIES])
    assert np.all(np.abs(a1) > 0)  # every parameter excited
    q, qdot, qr_dot, qr_ddot = random_state(rng)
    Y = reg.links(q, qdot, qr_dot, qr_ddot)
    ctx = _without_rotors(plant, plant.CreateDefaultContext())
    for ak in (a1, a2, a1 + 2 * a2):
        set_link_parameters(plant, ctx, ak)
        plant.SetPositions(ctx, q)
        want = plant.CalcMassMatrix(ctx) @ qr_ddot + christoffel_times(plant, ctx, q, qdot, qr_dot)
        want -= plant.CalcGravityGeneralizedForces(ctx)
        assert_allclose(Y @ ak, want, rtol=0, atol=1e-9)
    assert_allclose(Y @ (a1 + 2 * a2), Y @ a1 + 2 * (Y @ a2), atol=1e-12)
    full = reg.compute(q, qdot, qr_dot, qr_ddot)
    assert_allclose(full[:, :NUM_LINK_PARAMETERS], Y, atol=0)
    assert_allclose(full[:, VISCOUS], np.diag(qr_dot), atol=0)


# --- the controller alone --------------------------------------------------------------------


def make(setup, **adaptive):
    s, kin, q0 = setup
    s = copy.deepcopy(s)
    for k, v in adaptive.items():
        setattr(s.controller.adaptive, k, v)
    ctrl = make_controller(s, "adaptive", kinematics=kin)
    return s, ctrl, ctrl.CreateDefaultContext()


def fix_inputs(ctrl, ctx, rng, q, lam=7.0, lam_d=10.0):
    qdot = rng.normal(0, 0.1, 5)
    e, edot = rng.normal(0, 0.02, 4), rng.normal(0, 0.05, 4)
    values = dict(
        plant_state=np.concatenate([q, qdot]), theta1d=q[THETA1] + e, theta1d_dot=qdot[THETA1] + edot,
        theta1d_ddot=rng.normal(0, 0.3, 4), F_E=rng.normal(0, [0.01, 0.01, 0.01, 1.0, 1.0, 0.1]),
        **{"lambda": [lam], "lambda_d": [lam_d]},
    )
    fix_controller_inputs(ctrl, ctx, values)
    return values


def by_hand(s, kin, reg, values, a_hat):
    """The law (scorbot_drake/control/law.py) around f_hat = Y a_hat + M_r qr_ddot; Ldot from the full
    10-call `Ldot`, not `Ldot_times`."""
    q, qdot = values["plant_state"][:5], values["plant_state"][5:]
    k = kin.evaluate(q)
    c = s.controller
    sig = law.signals(q, qdot, values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"], values["lambda_d"][0],
                      values["lambda"][0], values["F_E"], k.L, k.J_h, k.J_b, np.array(c.Lambda), np.array(c.K_D), c.K_F)
    qr_dot = k.L @ sig["theta1r_dot"]
    qr_ddot = k.L @ sig["theta1r_ddot"] + kin.Ldot(q, qdot[THETA1]) @ sig["theta1r_dot"]
    Y = reg.compute(q, qdot, qr_dot, qr_ddot)
    want = law.control(sig, Y @ a_hat + reg.M_r * qr_ddot)
    want["a_dot"] = c.adaptive.Gamma * Y.T @ sig["L_s"]
    return want


def test_registered_with_the_parameters_as_state(setup):
    s, ctrl, ctx = make(setup)
    assert "adaptive" in controller_names()
    assert type(ctrl) is HybridForceController and isinstance(ctrl.compensator, AdaptiveCompensator)
    assert ctx.num_continuous_states() == NUM_PARAMETERS == ctrl.compensator.num_states
    ctrl.SetInitialState(ctx)
    a_true = ctrl.compensator.a_true
    assert_allclose(ctx.get_continuous_state_vector().CopyToVector(), 0.4 * a_true, rtol=0)
    assert_allclose(a_true[VISCOUS], s.joint_friction.viscous)
    s2, ctrl2, ctx2 = make(setup, initial_fraction=1.0)
    ctrl2.SetInitialState(ctx2)
    assert_allclose(ctx2.get_continuous_state_vector().CopyToVector(), a_true, rtol=0)


@pytest.mark.parametrize("seed", [0, 1])
def test_outputs_and_derivatives_equal_the_formulas(setup, seed):
    s, ctrl, ctx = make(setup)
    _, kin, q0 = setup
    reg = ctrl.compensator.regressor
    rng = np.random.default_rng(seed)
    values = fix_inputs(ctrl, ctx, rng, q0 + rng.normal(0, 0.02, 5))
    a_true = ctrl.compensator.a_true
    for a_hat in (a_true * rng.uniform(0.2, 1.8, NUM_PARAMETERS), 0.5 * a_true):  # the second reuses Y
        ctx.SetContinuousState(a_hat)
        want = by_hand(s, kin, reg, values, a_hat)
        for port in ("f_hat", "u_PD", "u_F", "nu", "L_s"):
            assert_allclose(ctrl.GetOutputPort(port).Eval(ctx), want[port], rtol=1e-10, atol=1e-12, err_msg=port)
        assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), want["u"], rtol=1e-10, atol=1e-12)
        assert_allclose(ctrl.GetOutputPort("compensator_state").Eval(ctx), a_hat, rtol=0)
        assert_allclose(ctrl.EvalTimeDerivatives(ctx).CopyToVector(), want["a_dot"], rtol=1e-10, atol=1e-13)


def test_gamma_zero_freezes_the_parameters(setup):
    s, ctrl, ctx = make(setup, Gamma=0.0)
    fix_inputs(ctrl, ctx, np.random.default_rng(3), setup[2])
    ctrl.SetInitialState(ctx)
    assert np.linalg.norm(ctrl.GetOutputPort("L_s").Eval(ctx)) > 0
    assert_allclose(ctrl.EvalTimeDerivatives(ctx).CopyToVector(), 0.0, atol=0)


# --- closed loop -----------------------------------------------------------------------------


def test_true_parameters_track_better_than_a_fifth_of_them():
    """Without dry friction and without adaptation (Gamma = 0), a_hat = a_true is the exact
    model; a_hat = 0.2 a_true leaves most of the dynamics to the PD term."""
    from scorbot_drake.runs.simulate import simulate

    s = load_scenario("paper")
    s.joint_friction.coulomb = [0.0] * 5
    s.controller.adaptive.Gamma = 0.0
    runs = {}
    for fraction in (1.0, 0.2):
        s.controller.adaptive.initial_fraction = fraction
        runs[fraction] = simulate(copy.deepcopy(s), controller="adaptive", duration=4.0)
        assert runs[fraction]["status"] == "completed", runs[fraction]["reason"]
    assert runs[1.0]["eps_s"] < 0.5 * runs[0.2]["eps_s"], {k: r["eps_s"] for k, r in runs.items()}


@pytest.mark.parametrize("k_lambda", [0.0, 0.4])
def test_adaptive_force_adapts_by_the_force_aware_signal(setup, k_lambda):
    """adaptive_force: a_hat_dot = Gamma Y^T (L s - k_lambda J_h^T lambda_err), f_hat and u the
    adaptive controller's; k_lambda = 0 is adaptive's own law to the bit."""
    s, kin, q0 = setup
    s = copy.deepcopy(s)
    s.controller.adaptive_force.k_lambda = k_lambda
    ctrl = make_controller(s, "adaptive_force", kinematics=kin)
    ctx = ctrl.CreateDefaultContext()
    rng = np.random.default_rng(5)
    values = fix_inputs(ctrl, ctx, rng, q0 + rng.normal(0, 0.02, 5), lam=6.5, lam_d=10.0)
    a_hat = ctrl.compensator.a_true * rng.uniform(0.2, 1.8, NUM_PARAMETERS)
    ctx.SetContinuousState(a_hat)
    want = by_hand(s, kin, ctrl.compensator.regressor, values, a_hat)
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), want["u"], rtol=1e-10, atol=1e-12)
    q = values["plant_state"][:5]
    J_h, lambda_err = kin.evaluate(q).J_h[0], values["lambda_d"][0] - values["lambda"][0]
    derivatives = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    plain = make_controller(s, "adaptive", kinematics=kin)
    plain_ctx = plain.CreateDefaultContext()
    fix_controller_inputs(plain, plain_ctx, values)
    plain_ctx.SetContinuousState(a_hat)
    Y = plain.compensator._features(plain.signals(plain_ctx), kin)[0]
    Gamma = s.controller.adaptive.Gamma
    assert_allclose(Gamma * Y.T @ want["L_s"], want["a_dot"], rtol=1e-10, atol=1e-12)  # the regressor's Y
    expected = Gamma * Y.T @ (want["L_s"] - k_lambda * J_h * lambda_err)
    assert_allclose(derivatives, expected, rtol=1e-10, atol=1e-12)
    if k_lambda == 0.0:
        np.testing.assert_array_equal(derivatives, plain.EvalTimeDerivatives(plain_ctx).CopyToVector())
    else:
        assert np.abs(derivatives - want["a_dot"]).max() > 1e-3
