"""The compiled kernels pinned to the readable law (scorbot_drake/control/law.py), at random inputs:
law_kernel.py's `law_signals` (P-11..P-14, P-24), `law_step` (P-17) and force integral, networks.py's
networks (P-19) and adaptation (P-23); and the Compensator base class, whose evaluate() is
derived from output() and derivative() and the other way round.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scorbot_drake.common.ports import DIAGNOSTICS, READING, REFERENCE
from scorbot_drake.control import (
    Compensator,
    ControlSignals,
    NoCompensator,
    law,
    law_kernel,
)
from scorbot_drake.control.law_kernel import SIGNALS
from scorbot_drake.control.networks import adaptation, hidden_layer, segment_dot
from scorbot_drake.control.neural import NeuralCompensator, NeuralForceCompensator
from scorbot_drake.scenario.schema import load_scenario

TIGHT = dict(rtol=1e-12, atol=1e-13)


def random_sample(rng):
    """Random inputs of the law: the ports' packed vectors, the kinematics at q and the gains."""
    x = rng.normal(0, 1, 10)
    reading = READING.pack(**{"lambda": rng.normal(8, 2), "F_E": rng.normal(0, 1, 6), "wrench_D_W": rng.normal(0, 1, 6)})
    reference = REFERENCE.pack(**{name: rng.normal(0, 1, size) for name, size in REFERENCE})
    kin = dict(L=rng.normal(0, 1, (5, 4)), J_h=rng.normal(0, 1, 5), J_b=rng.normal(0, 1, (6, 5)))
    gains = dict(Lambda=rng.uniform(0.5, 3, 4), K_D=rng.uniform(0.5, 3, 5), K_F=float(rng.uniform(1, 4)))
    return x, reading, reference, kin, gains


def law_signals(x, reading, reference, kin, gains):
    r, ref = READING.split(reading), REFERENCE.split(reference)
    return law.signals(x[:5], x[5:], ref["theta1d"], ref["theta1d_dot"], ref["theta1d_ddot"], ref["lambda_d"][0],
                       r["lambda"][0], r["F_E"], **kin, **gains)


def kernel_signals(x, reading, reference, kin, gains):
    p = np.full(SIGNALS.size, np.nan)
    law_kernel.law_signals(x, reading, reference, law_kernel.INPUT_OFFSETS, law_kernel.THETA1, kin["L"], kin["J_h"],
                           kin["J_b"], gains["Lambda"], gains["K_D"], gains["K_F"], p)
    return p


@pytest.mark.parametrize("seed", range(5))
def test_law_signals_kernel_equals_the_law(seed):
    sample = random_sample(np.random.default_rng(seed))
    want = law_signals(*sample)
    got = SIGNALS.split(kernel_signals(*sample))
    ref = REFERENCE.split(sample[2])
    for name in ("theta1d", "theta1d_dot", "theta1d_ddot"):
        assert_allclose(got[name], ref[name], rtol=0, atol=0, err_msg=name)
    for name in ("e", "edot", "s", "theta1r_dot", "theta1r_ddot", "L_s", "L_s_norm", "lambda_err", "force", "u_PD", "nu"):
        assert_allclose(got[name], np.atleast_1d(want[name]), **TIGHT, err_msg=name)
    # u_known: all of u but f_hat and the force integral.
    assert_allclose(got["u_known"], law.control(want, np.zeros(5))["u"], **TIGHT)
    assert np.linalg.norm(want["u_PD"]) > 0.1 and np.linalg.norm(want["nu"]) > 0.1 and abs(want["lambda_err"]) > 0


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("integral", [0.0, 1.7])
@pytest.mark.parametrize("saturate", [False, True])
def test_law_step_kernel_equals_the_law(seed, integral, saturate):
    rng = np.random.default_rng(seed)
    sample = random_sample(rng)
    p = kernel_signals(*sample)
    f_hat = rng.normal(0, 2, 5)
    limits = np.abs(law.control(law_signals(*sample), f_hat, integral)["u"]) * [0.5, 2.0, 0.5, 2.0, 0.9]
    out = np.full(DIAGNOSTICS.size, np.nan)
    law_kernel.law_step(p, f_hat, sample[3]["J_h"], integral, limits, saturate, seed % 2 == 1, out)
    want = law.control(law_signals(*sample), f_hat, integral, limits if saturate else None)
    got = DIAGNOSTICS.split(out)
    assert_allclose(got["actuation"], want["u"], **TIGHT)
    for name in ("e", "s", "L_s", "L_s_norm", "f_hat", "u_PD", "u_F", "nu", "lambda_err"):
        assert_allclose(got[name], np.atleast_1d(want[name]), **TIGHT, err_msg=name)
    assert_allclose(got["saturated"], want["saturated"], rtol=0, atol=0)
    assert got["sensor_fault"][0] == float(seed % 2 == 1)
    if saturate:
        assert want["saturated"].tolist() == [1.0, 0.0, 1.0, 0.0, 1.0]
        assert np.all(np.abs(got["actuation"]) <= limits)


def test_law_step_lets_a_nan_through():
    """Unclamped, for the plant's checks to name it (and flagged, NaN != NaN)."""
    sample = random_sample(np.random.default_rng(9))
    f_hat = np.array([np.nan, 0.0, 0.0, 0.0, 1e6])
    limits = np.nan_to_num(np.abs(law.control(law_signals(*sample), np.zeros(5))["u"])) + 1.0
    out = np.empty(DIAGNOSTICS.size)
    law_kernel.law_step(kernel_signals(*sample), f_hat, sample[3]["J_h"], 0.0, limits, True, False, out)
    want = law.control(law_signals(*sample), f_hat, 0.0, limits)
    assert np.isnan(out[DIAGNOSTICS["actuation"]][0]) and np.isnan(want["u"][0])
    assert_allclose(out[DIAGNOSTICS["saturated"]], want["saturated"], atol=0)
    assert want["saturated"].tolist() == [1.0, 0.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize("state, lambda_err, fault", [
    (0.02, 3.0, False), (0.3, 3.0, False), (0.3, -3.0, False), (-0.3, -3.0, False), (-0.3, 3.0, False),
    (0.02, 3.0, True), (0.3, -3.0, True), (0.1, 0.0, False),
])
@pytest.mark.parametrize("limit", [0.0, 4.0])
def test_force_integral_equals_the_law(state, lambda_err, fault, limit):
    """K_I = 20: K_I x = 0.4 (not clamped), +-6 (clamped at +-4 when limit = 4), 2."""
    got = law_kernel.integral_term(20.0, limit, state, lambda_err, fault)
    term, rate = law.force_integral(state, lambda_err, 20.0, limit, fault)
    assert got[0] == term
    assert (lambda_err if got[1] else 0.0) == rate


# --- the networks ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def neural_config():
    return load_scenario("paper").controller.neural


@pytest.mark.parametrize("inputs", ["paper", "full"])
@pytest.mark.parametrize("seed", range(3))
def test_network_kernels_equal_the_law(neural_config, inputs, seed):
    import dataclasses

    comp = NeuralCompensator(dataclasses.replace(neural_config, inputs=inputs, F_W=2.5, k_W=0.3))
    rng = np.random.default_rng(seed)
    x = rng.normal(0, 1, 20)
    W = rng.normal(0, 1, comp.num_states)
    f_hat, sigma = law.networks(comp.split(W), comp.D, comp.inputs, x)
    assert_allclose(comp.hidden_outputs(x), np.concatenate(sigma), **TIGHT)
    assert_allclose(comp.f_hat(W, x), f_hat, **TIGHT)
    joint = np.repeat(np.arange(5), comp.hidden)
    assert_allclose(segment_dot(W, hidden_layer(x, comp._D_x, comp._b), joint, 5), f_hat, **TIGHT)
    L_s = rng.normal(0, 1, 5)
    want = law.weights_dot(comp.split(W), sigma, L_s, 2.5, 0.3)
    assert_allclose(adaptation(W, np.concatenate(sigma), L_s, joint, 2.5, 0.3, np.linalg.norm(L_s)), want, **TIGHT)


def control_signals(rng):
    """ControlSignals of a random sample (the kinematics a stand-in with L, J_h and J_b)."""
    x, reading, reference, kin, gains = random_sample(rng)

    class Kin:
        L, J_h, J_b = kin["L"], kin["J_h"][None, :], kin["J_b"]

    return ControlSignals.compute(0.0, x, reading, reference, Kin, gains["Lambda"], gains["K_D"], gains["K_F"]), \
        law_signals(x, reading, reference, kin, gains)


@pytest.mark.parametrize("seed", range(3))
def test_compensators_of_the_paper_equal_the_law(neural_config, seed):
    """NeuralCompensator's output() and derivative() on ControlSignals: (P-19) and (P-23) of the
    law's L s; NeuralForceCompensator's: (P-23) with r = L s - k_lambda J_h^T lambda_err."""
    rng = np.random.default_rng(seed)
    sig, want = control_signals(rng)
    comp = NeuralCompensator(neural_config)
    W = rng.normal(0, 1, comp.num_states)
    sig.features = comp.features(sig, None)
    f_hat, sigma = law.networks(comp.split(W), comp.D, comp.inputs, np.concatenate(
        [want[name] for name in ("e", "edot")] + [sig.view(name) for name in ("theta1d", "theta1d_dot", "theta1d_ddot")]))
    assert_allclose(comp.output(W, sig, None), f_hat, **TIGHT)
    F_W, k_W = neural_config.F_W, neural_config.k_W
    assert_allclose(comp.derivative(W, sig, None), law.weights_dot(comp.split(W), sigma, want["L_s"], F_W, k_W), **TIGHT)
    force = NeuralForceCompensator(neural_config, k_lambda=1.3)
    r = want["L_s"] - 1.3 * want["J_h"] * want["lambda_err"]
    assert_allclose(force.derivative(W, sig, None), law.weights_dot(comp.split(W), sigma, r, F_W, k_W), **TIGHT)


# --- the Compensator base class ----------------------------------------------------------------


class OutputAndDerivative(Compensator):
    num_states = 2

    def output(self, state, sig, kinematics):
        return np.full(5, state[0])

    def derivative(self, state, sig, kinematics):
        return np.array([state[1], -state[0]])


class EvaluateOnly(Compensator):
    num_states = 2

    def evaluate(self, state, sig, kinematics):
        return np.full(5, state[0]), np.array([state[1], -state[0]])


class Neither(Compensator):
    num_states = 2


@pytest.mark.parametrize("cls", [OutputAndDerivative, EvaluateOnly])
def test_compensator_either_way(cls):
    comp, state = cls(), np.array([0.5, 2.0])
    f_hat, state_dot = comp.evaluate(state, None, None)
    assert_allclose(f_hat, 0.5, atol=0)
    assert_allclose(state_dot, [2.0, -0.5], atol=0)
    assert_allclose(comp.output(state, None, None), 0.5, atol=0)
    assert_allclose(comp.derivative(state, None, None), [2.0, -0.5], atol=0)
    assert_allclose(NoCompensator().output(np.zeros(0), None, None), 0.0, atol=0)


@pytest.mark.parametrize("method", ["evaluate", "output", "derivative"])
def test_a_compensator_with_neither_is_told_what_to_write(method):
    with pytest.raises(NotImplementedError, match=r"Neither is a Compensator: implement output\(.*\) .*and "
                                                  r"derivative\(.*\).*or evaluate\("):
        getattr(Neither(), method)(np.zeros(2), None, None)


def test_a_compensator_with_output_alone_still_says_derivative_is_missing():
    class OutputOnly(Compensator):
        def output(self, state, sig, kinematics):
            return np.zeros(5)

    assert_allclose(OutputOnly().output(None, None, None), 0.0, atol=0)
    for method in ("evaluate", "derivative"):
        with pytest.raises(NotImplementedError, match="derivative"):
            getattr(OutputOnly(), method)(None, None, None)


@pytest.mark.parametrize("cls", [OutputAndDerivative, EvaluateOnly])
def test_a_controller_around_either_way(cls):
    """In the controller: f_hat in u and the state's derivative, the law's, both ways."""
    from conftest import distinct_gains, fix_controller_inputs

    from scorbot_drake.control import HybridForceController, effort_limits
    from scorbot_drake.model.kinematics import ConstraintKinematics
    from scorbot_drake.task.reference import initial_state

    s = distinct_gains(load_scenario("paper"))
    kin = ConstraintKinematics.from_scenario(s)
    ctrl = HybridForceController(kin, s.controller, cls(), effort_limits(kin.plant))
    ctx = ctrl.CreateDefaultContext()
    rng = np.random.default_rng(4)
    q, qdot = initial_state(s)[0], rng.normal(0, 0.1, 5)
    values = dict(plant_state=np.concatenate([q, qdot]), theta1d=q[[0, 2, 3, 4]] + 0.01, theta1d_dot=rng.normal(0, 0.1, 4),
                  theta1d_ddot=rng.normal(0, 0.3, 4), F_E=rng.normal(0, 0.5, 6), **{"lambda": [7.0], "lambda_d": [10.0]})
    fix_controller_inputs(ctrl, ctx, values)
    ctx.SetContinuousState([0.5, 2.0])
    k = kin.evaluate(q)
    c = s.controller
    want = law.control(law.signals(q, qdot, values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"], 10.0, 7.0,
                                   values["F_E"], k.L, k.J_h, k.J_b, np.array(c.Lambda), np.array(c.K_D), c.K_F),
                       np.full(5, 0.5))
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), want["u"], **TIGHT)
    assert_allclose(ctrl.EvalTimeDerivatives(ctx).CopyToVector(), [2.0, -0.5], atol=0)
