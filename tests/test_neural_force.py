"""The neural_force controller (scorbot_drake/control/neural.py, NeuralForceCompensator): the paper's
networks with a law that also learns from the force error,

    W_j_dot = F_W sigma_j r_j - k_W F_W ||r|| W_j,   r = L s - k_lambda J_h^T lambda_err.

Pinned: at fixed inputs its time derivatives equal that formula built by hand (and, with
k_lambda = 0, the paper's (P-23)); f_hat and u are the paper's law's; and on the paper preset
(its gains, no force integral) it removes the (P-29) force error the paper's law leaves: after
the ramp the mean force error is under 0.1 N where the paper network's is about 6 N, with the
weights bounded and the motion error within 20% of the paper network's.
"""

import copy

import numpy as np
import pytest
from numpy.testing import assert_allclose
from test_neural import by_hand, fix_inputs, setup  # noqa: F401 (the module's fixture)

from scorbot_drake.control.registry import make_controller
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario


@pytest.mark.parametrize("k_lambda", [0.0, 5.0])
def test_derivatives_are_the_force_learning_law(setup, k_lambda):  # noqa: F811
    s, kin, q0 = setup
    s = copy.deepcopy(s)
    s.controller.neural_force.k_lambda = k_lambda
    ctrl = make_controller(s, "neural_force", kinematics=kin)
    ctx = ctrl.CreateDefaultContext()
    rng = np.random.default_rng(3)
    q = q0 + rng.normal(0, 0.02, 5)
    values = fix_inputs(ctrl, ctx, rng, q, lam=6.0, lam_d=10.0)
    W = rng.normal(0, 0.5, 69)
    ctx.SetContinuousState(W)
    want = by_hand(s, kin, ctrl.compensator, values, W)  # the paper's law (P-23), f_hat and u
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), want["u"], rtol=1e-12, atol=1e-14)
    comp = ctrl.compensator
    J_h = kin.evaluate(q).J_h[0]
    r = want["L_s"] - k_lambda * J_h * want["lambda_err"]
    x = np.concatenate([values["theta1d"] - q[[0, 2, 3, 4]], values["theta1d_dot"] - values["plant_state"][5:][[0, 2, 3, 4]],
                        values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"], [1.0]])
    Ws = comp.split(W)
    F_W, k_W = s.controller.neural.F_W, s.controller.neural.k_W
    W_dot = np.concatenate([F_W * (1 / (1 + np.exp(-(comp.D[j].T @ x[comp.inputs[j]])))) * r[j]
                            - k_W * F_W * np.linalg.norm(r) * Ws[j] for j in range(5)])
    derivatives = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    assert_allclose(derivatives, W_dot, rtol=1e-12, atol=1e-14)
    if k_lambda == 0.0:
        assert_allclose(derivatives, want["W_dot"], rtol=1e-12, atol=1e-14)
    else:  # lambda below lambda_d: the force term is alive and moves the weights
        assert np.abs(derivatives - want["W_dot"]).max() > 1e-3


def test_it_learns_the_force_error_the_paper_law_leaves():
    s = load_scenario("paper")
    paper = simulate(s, controller="neural", duration=6.0)
    force = simulate(s, controller="neural_force", duration=6.0)
    assert paper["mean_lambda_err_after_ramp"] < -4.0  # (P-29) at work
    assert abs(force["mean_lambda_err_after_ramp"]) < 0.1
    assert force["rms_lambda_err_after_ramps"] < 0.3 < paper["rms_lambda_err_after_ramps"]
    assert force["eps_s"] < 1.2 * paper["eps_s"]
    assert force["max_W_fro"] < 10.0
    assert force["status"] == "completed"
