"""The hybrid controller with the neural compensator (`neural`) alone: fixed inputs on a
context, outputs and time derivatives checked against the paper's formulas (P-17, P-19, P-23,
P-24) of scorbot_drake/control/law.py, computed from their parts one network at a time
(tests/test_law.py pins the kernels to the same law).

Gains are set apart from the paper's (and from each other) so that a swapped gain or sign shows.
"""

import copy
import dataclasses

import numpy as np
import pytest
from conftest import distinct_gains, fix_controller_inputs
from numpy.testing import assert_allclose

from scorbot_drake.control import law
from scorbot_drake.control.neural import NeuralCompensator
from scorbot_drake.control.registry import make_controller
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.task.reference import initial_state

THETA1 = [0, 2, 3, 4]


@pytest.fixture(scope="module")
def setup():
    from scorbot_drake.scenario.schema import load_scenario

    s = distinct_gains(load_scenario("paper"))
    s.controller.neural.F_W = 3.0
    s.controller.neural.k_W = 0.2
    kin = ConstraintKinematics.from_scenario(s)
    q0, _ = initial_state(s)
    return s, kin, q0


def make(setup, **changes):
    s, kin, q0 = setup
    s = copy.deepcopy(s)
    for k, v in changes.items():
        setattr(s.controller, k, v)
    ctrl = make_controller(s, "neural", kinematics=kin)
    return s, ctrl, ctrl.CreateDefaultContext()


def fix_inputs(ctrl, ctx, rng, q, qdot=None, e=None, edot=None, lam=7.0, lam_d=10.0, F_E=None):
    qdot = rng.normal(0, 0.1, 5) if qdot is None else qdot
    e = rng.normal(0, 0.02, 4) if e is None else e
    edot = rng.normal(0, 0.05, 4) if edot is None else edot
    theta1d = q[THETA1] + e
    theta1d_dot = qdot[THETA1] + edot
    theta1d_ddot = rng.normal(0, 0.3, 4)
    F_E = rng.normal(0, [0.01, 0.01, 0.01, 1.0, 1.0, 0.1]) if F_E is None else F_E
    values = dict(
        plant_state=np.concatenate([q, qdot]), theta1d=theta1d, theta1d_dot=theta1d_dot, theta1d_ddot=theta1d_ddot,
        F_E=F_E, **{"lambda": [lam], "lambda_d": [lam_d]},
    )
    fix_controller_inputs(ctrl, ctx, values)
    return values


def by_hand(s, kin, comp: NeuralCompensator, values, W):
    """The law (scorbot_drake/control/law.py), one network at a time."""
    q, qdot = values["plant_state"][:5], values["plant_state"][5:]
    k = kin.evaluate(q)
    c = s.controller
    sig = law.signals(q, qdot, values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"], values["lambda_d"][0],
                      values["lambda"][0], values["F_E"], k.L, k.J_h, k.J_b, np.array(c.Lambda), np.array(c.K_D), c.K_F)
    x = np.concatenate([sig["e"], sig["edot"], values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"]])
    f_hat, sigma = law.networks(comp.split(W), comp.D, comp.inputs, x)
    want = law.control(sig, f_hat)
    want["W_dot"] = law.weights_dot(comp.split(W), sigma, sig["L_s"], c.neural.F_W, c.neural.k_W)
    return want


def test_state_is_the_weights_with_the_paper_sizes(setup):
    s, ctrl, ctx = make(setup)
    comp = ctrl.compensator
    assert comp.input_sizes == [11, 10, 10, 12, 4]
    assert comp.hidden == [15, 15, 15, 15, 9]
    assert [D.shape for D in comp.D] == [(11, 15), (10, 15), (10, 15), (12, 15), (4, 9)]
    assert ctx.num_continuous_states() == 69 == sum(comp.hidden)
    assert all(np.all(np.abs(D) <= 1) for D in comp.D)
    full = NeuralCompensator(dataclasses.replace(s.controller.neural, inputs="full"))
    assert full.input_sizes == [21] * 5 and full.num_states == 69


def test_D_is_seeded(setup):
    s, _, _ = setup
    a = NeuralCompensator(s.controller.neural)
    b = NeuralCompensator(s.controller.neural)
    other = copy.deepcopy(s.controller.neural)
    other.seed = 1
    c = NeuralCompensator(other)
    assert all(np.array_equal(x, y) for x, y in zip(a.D, b.D))
    assert not np.array_equal(a.D[0], c.D[0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_outputs_and_derivatives_equal_the_formulas(setup, seed):
    s, ctrl, ctx = make(setup)
    _, kin, q0 = setup
    rng = np.random.default_rng(seed)
    q = q0 + rng.normal(0, 0.02, 5)
    values = fix_inputs(ctrl, ctx, rng, q)
    W = rng.normal(0, 0.5, 69)
    ctx.SetContinuousState(W)
    want = by_hand(s, kin, ctrl.compensator, values, W)
    for port in ("f_hat", "u_PD", "u_F", "nu", "L_s", "s", "e"):
        assert_allclose(ctrl.GetOutputPort(port).Eval(ctx), want[port], rtol=1e-12, atol=1e-14, err_msg=port)
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), want["u"], rtol=1e-12, atol=1e-14)
    assert ctrl.GetOutputPort("lambda_err").Eval(ctx)[0] == pytest.approx(want["lambda_err"])
    assert ctrl.GetOutputPort("L_s_norm").Eval(ctx)[0] == pytest.approx(np.linalg.norm(want["L_s"]))
    assert_allclose(ctrl.GetOutputPort("compensator_state").Eval(ctx), W)
    derivatives = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    assert_allclose(derivatives, want["W_dot"], rtol=1e-12, atol=1e-14)
    # The force term pushes down: with lambda below lambda_d, u_F is along J_h^T times more
    # than lambda_d (J_h = d z_D / dq, so -u_F drives the tip into the table).
    assert_allclose(want["u_F"], kin.evaluate(q).J_h[0] * (10.0 + 2.5 * 3.0))


def test_zero_weights_give_zero_f_hat(setup):
    s, ctrl, ctx = make(setup)
    rng = np.random.default_rng(5)
    fix_inputs(ctrl, ctx, rng, setup[2])
    ctx.SetContinuousState(np.zeros(69))
    assert_allclose(ctrl.GetOutputPort("f_hat").Eval(ctx), 0.0, atol=0)


def test_weights_of_a_joint_without_error_decay(setup):
    """(P-23): where (L s)_j = 0 and ||L s|| > 0, W_j_dot = -k_W F_W ||L s|| W_j (a pure decay);
    and with s = 0 everywhere, L s = 0 and the weights are frozen."""
    s, ctrl, ctx = make(setup)
    rng = np.random.default_rng(3)
    e = np.array([0.01, -0.02, 0.015, 0.0])
    edot = np.array([0.02, 0.01, -0.03, 0.0])  # roll q5 (network 5) on its reference
    fix_inputs(ctrl, ctx, rng, setup[2], e=e, edot=edot)
    W = rng.normal(0, 1, 69)
    ctx.SetContinuousState(W)
    Ls = ctrl.GetOutputPort("L_s").Eval(ctx)
    assert Ls[4] == 0.0 and np.linalg.norm(Ls) > 0
    W_dot = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    W5, W5_dot = W[60:], W_dot[60:]
    assert_allclose(W5_dot, -0.2 * 3.0 * np.linalg.norm(Ls) * W5, rtol=1e-12)
    assert np.all(W5_dot * W5 < 0)
    # s = 0: the weights stay.
    fix_inputs(ctrl, ctx, rng, setup[2], e=np.zeros(4), edot=np.zeros(4))
    assert_allclose(ctrl.EvalTimeDerivatives(ctx).CopyToVector(), 0.0, atol=0)


def test_force_integral_state(setup):
    s, ctrl, ctx = make(setup, K_I=20.0)
    assert ctx.num_continuous_states() == 70
    rng = np.random.default_rng(4)
    values = fix_inputs(ctrl, ctx, rng, setup[2], lam=6.0, lam_d=10.0)
    x = np.zeros(70)
    x[-1] = 0.3
    ctx.SetContinuousState(x)
    assert ctrl.EvalTimeDerivatives(ctx).CopyToVector()[-1] == pytest.approx(4.0)
    kin = setup[1]
    J_h = kin.evaluate(values["plant_state"][:5]).J_h[0]
    assert_allclose(ctrl.GetOutputPort("u_F").Eval(ctx), J_h * (10.0 + 2.5 * 4.0 + 20.0 * 0.3), rtol=1e-12)


def test_saturation_clamps_and_flags(setup):
    s, ctrl, ctx = make(setup, saturate=True)
    rng = np.random.default_rng(6)
    fix_inputs(ctrl, ctx, rng, setup[2], e=np.array([0, 0, 0, 30.0]), edot=np.zeros(4))
    u = ctrl.GetOutputPort("actuation").Eval(ctx)
    flags = ctrl.GetOutputPort("saturated").Eval(ctx)
    assert u[4] == pytest.approx(ctrl.effort_limits[4]) and flags[4] == 1.0
    assert np.all(np.abs(u) <= ctrl.effort_limits)
    assert flags[0] == 0.0


@pytest.mark.parametrize("signal, port", [("lambda", "sensor_reading"), ("F_E", "sensor_reading"),
                                          ("plant_state", "plant_state"), ("theta1d_dot", "reference")])
def test_non_finite_input_is_named_with_the_time(setup, signal, port):
    s, ctrl, ctx = make(setup)
    rng = np.random.default_rng(8)
    values = fix_inputs(ctrl, ctx, rng, setup[2])
    values[signal] = np.array(values[signal], float)
    values[signal][0] = np.nan
    fix_controller_inputs(ctrl, ctx, values)
    ctx.SetTime(1.234)
    named = f"'{port}'" if signal == port else f"'{port}' \\({signal}\\)"
    with pytest.raises(RuntimeError, match=rf"input {named} is not finite at t = 1.2340 s"):
        ctrl.GetOutputPort("actuation").Eval(ctx)


def test_output_has_no_direct_time_dependence(setup):
    s, ctrl, ctx = make(setup)
    rng = np.random.default_rng(9)
    fix_inputs(ctrl, ctx, rng, setup[2])
    u0 = ctrl.GetOutputPort("actuation").Eval(ctx).copy()
    ctx.SetTime(5.0)
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), u0, atol=0)
    # Feedthrough only from the inputs it reads; the reference inputs are what carry time.
    assert ctrl.HasDirectFeedthrough(ctrl.GetInputPort("sensor_reading").get_index(),
                                     ctrl.GetOutputPort("actuation").get_index())


def test_unknown_controller_name(setup):
    from scorbot_drake.common.checks import ScenarioError

    with pytest.raises(ScenarioError, match=r"unknown controller 'nueral': choose one of neural, adaptive, pd"):
        make_controller(setup[0], "nueral")


def test_force_integral_is_clamped_and_stops_winding_up(setup):
    """K_I_limit: |K_I int lambda_err| is clamped in u_F, and while clamped the integral stops
    growing; it integrates again as soon as lambda_err would bring it back."""
    s, ctrl, ctx = make(setup, K_I=50.0, K_I_limit=4.0)
    J_h = setup[1].evaluate(setup[2]).J_h[0]
    for lam, integral, moving in ((6.0, 0.2, False), (14.0, 0.2, True), (6.0, -0.2, True), (6.0, 0.01, True)):
        fix_inputs(ctrl, ctx, np.random.default_rng(5), setup[2], qdot=np.zeros(5), lam=lam, lam_d=10.0)
        x = np.zeros(70)
        x[-1] = integral
        ctx.SetContinuousState(x)
        err = 10.0 - lam
        clamped = float(np.clip(50.0 * integral, -4.0, 4.0))
        assert_allclose(ctrl.GetOutputPort("u_F").Eval(ctx), J_h * (10.0 + 2.5 * err + clamped), rtol=1e-12)
        xdot = ctrl.EvalTimeDerivatives(ctx).CopyToVector()[-1]
        assert xdot == (pytest.approx(err) if moving else 0.0), (lam, integral, xdot)
