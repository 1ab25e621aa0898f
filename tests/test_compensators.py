"""The rbf and two_layer compensators (scorbot_drake/control/compensators.py), each alone: at fixed inputs
the controller's outputs and time derivatives equal their formulas computed here from their
parts; the RBF centres and widths follow the placement rule; the two-layer V(0) is seeded; the
scenario refuses their bad keys by name; and a short closed loop on the paper preset completes
with bounded weights, eps_s within a factor of the paper network's, and the force held where
the paper network holds it (the (P-29) bound: their laws, too, learn only what L^T sees).
"""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import distinct_gains, fix_controller_inputs
from numpy.testing import assert_allclose

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.control import law
from scorbot_drake.control.compensators import (
    RBFCompensator,
    TwoLayerCompensator,
    reference_ranges,
)
from scorbot_drake.control.neural import PAPER_INPUTS
from scorbot_drake.control.registry import (
    FORCE_AWARE,
    ControllerConfig,
    controller_names,
    make_controller,
)
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.runs.compare import SEEDED_CONTROLLERS, make_jobs
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario, scenario_from_text
from scorbot_drake.task.reference import TaskReference, initial_state

THETA1 = [0, 2, 3, 4]
ONE = 20  # the constant 1 after the 20 entries of x in PAPER_INPUTS


def sigmoid(z):
    return 1 / (1 + np.exp(-z))


@pytest.fixture(scope="module")
def setup():
    s = distinct_gains(load_scenario("paper"))
    s.controller.rbf.F_W = 3.0
    s.controller.rbf.k_W = 0.2
    s.controller.rbf.centres = [7, 6, 5, 8, 4]
    s.controller.two_layer.hidden = 6
    s.controller.two_layer.F = 3.0
    s.controller.two_layer.G = 1.7
    s.controller.two_layer.kappa = 0.3
    kin = ConstraintKinematics.from_scenario(s)
    q0, _ = initial_state(s)
    return s, kin, q0


def fix_inputs(ctrl, ctx, rng, q, lam=7.0, lam_d=10.0):
    qdot = rng.normal(0, 0.1, 5)
    e, edot = rng.normal(0, 0.02, 4), rng.normal(0, 0.05, 4)
    values = dict(plant_state=np.concatenate([q, qdot]), theta1d=q[THETA1] + e, theta1d_dot=qdot[THETA1] + edot,
                  theta1d_ddot=rng.normal(0, 0.3, 4), F_E=rng.normal(0, [0.01, 0.01, 0.01, 1.0, 1.0, 0.1]),
                  **{"lambda": [lam], "lambda_d": [lam_d]})
    fix_controller_inputs(ctrl, ctx, values)
    return values


def law_by_hand(s, kin, values, f_hat):
    """The rest of (P-17) by the law (scorbot_drake/control/law.py), and x and L s."""
    q, qdot = values["plant_state"][:5], values["plant_state"][5:]
    k = kin.evaluate(q)
    c = s.controller
    sig = law.signals(q, qdot, values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"], values["lambda_d"][0],
                      values["lambda"][0], values["F_E"], k.L, k.J_h, k.J_b, np.array(c.Lambda), np.array(c.K_D), c.K_F)
    x = np.concatenate([sig["e"], sig["edot"], values["theta1d"], values["theta1d_dot"], values["theta1d_ddot"]])
    want = law.control(sig, f_hat)
    return x, sig["L_s"], want["u"], want["u_F"]


# --- rbf ---------------------------------------------------------------------------------------


def rbf_by_hand(comp, cfg, x, W):
    """phi of each network from the box, centres and width; f_hat_j = W_j^T phi_j."""
    f_hat, phis = [], []
    for j, Wj in enumerate(comp.split(W)):
        ix = [i for i in PAPER_INPUTS[j] if i != ONE]
        u = (x[ix] - comp.lo[ix]) / (comp.hi[ix] - comp.lo[ix])
        c, w = comp.centres[j], comp.widths[j]
        phi = np.array([np.exp(-np.sum((u - ck) ** 2) / (2 * w**2)) for ck in c] + ([1.0] if cfg.bias else []))
        phis.append(phi)
        f_hat.append(Wj @ phi)
    return np.array(f_hat), phis


@pytest.mark.parametrize("seed", [0, 1])
def test_rbf_outputs_and_derivatives_equal_the_formulas(setup, seed):
    s, kin, q0 = setup
    ctrl = make_controller(s, "rbf", kinematics=kin)
    ctx = ctrl.CreateDefaultContext()
    comp, cfg = ctrl.compensator, s.controller.rbf
    assert comp.num_states == ctx.num_continuous_states() == sum(cfg.centres) + 5
    rng = np.random.default_rng(seed)
    values = fix_inputs(ctrl, ctx, rng, q0 + rng.normal(0, 0.02, 5))
    W = rng.normal(0, 0.5, comp.num_states)
    ctx.SetContinuousState(W)
    x0, Ls, _, _ = law_by_hand(s, kin, values, np.zeros(5))
    f_hat, phis = rbf_by_hand(comp, cfg, x0, W)
    _, _, u, u_F = law_by_hand(s, kin, values, f_hat)
    assert_allclose(ctrl.GetOutputPort("f_hat").Eval(ctx), f_hat, rtol=1e-12, atol=1e-14)
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), u, rtol=1e-12, atol=1e-14)
    assert_allclose(ctrl.GetOutputPort("u_F").Eval(ctx), u_F, rtol=1e-12, atol=1e-14)
    W_dot = law.weights_dot(comp.split(W), phis, Ls, 3.0, 0.2)  # (P-23) with phi for sigma
    assert_allclose(ctrl.EvalTimeDerivatives(ctx).CopyToVector(), W_dot, rtol=1e-12, atol=1e-14)
    assert all(0 < p.min() and p.max() <= 1 for p in phis)


def test_rbf_centres_widths_and_box_follow_the_rule(setup):
    s, kin, _ = setup
    cfg = s.controller.rbf
    lo, hi = reference_ranges(s, kin)
    # The reference's range: every sample of the task (on another grid) within it, its ends reached.
    ref = TaskReference(s, kin)
    smp = ref.sample(np.linspace(0, ref.duration, 157))
    parts = np.hstack([smp["theta1d"], smp["theta1d_dot"], smp["theta1d_ddot"]])
    assert np.all(parts >= lo - 1e-3) and np.all(parts <= hi + 1e-3)
    assert np.all(parts.max(0) - parts.min(0) > 0.9 * (hi - lo))
    comp = RBFCompensator(cfg, lo, hi)
    assert_allclose(comp.lo[:4], -cfg.e_range)
    assert_allclose(comp.hi[4:8], cfg.edot_range)
    m = cfg.margin * (hi - lo)
    assert_allclose(comp.lo[8:], lo - m) and assert_allclose(comp.hi[8:], hi + m)
    for j, (c, w) in enumerate(zip(comp.centres, comp.widths)):
        d = len([i for i in PAPER_INPUTS[j] if i != ONE])
        assert c.shape == (cfg.centres[j], d) and np.all((0 <= c) & (c < 1))
        # R_d: c_n = frac(1/2 + n g^-i), g^(d+1) = g + 1.
        step = (c[1] - c[0]) % 1.0
        g = 1 / step[0]
        assert g ** (d + 1) == pytest.approx(g + 1, rel=1e-9)
        assert_allclose(step, g ** -np.arange(1.0, d + 1), rtol=1e-9)
        assert_allclose(c[0], (0.5 + step) % 1.0, atol=1e-12)
        nearest = [min(np.linalg.norm(a - b) for k, b in enumerate(c) if k != i) for i, a in enumerate(c)]
        assert w == pytest.approx(cfg.width_scale * np.mean(nearest), rel=1e-12)


def test_rbf_input_that_does_not_move_is_left_out(setup):
    s, kin, _ = setup
    lo, hi = reference_ranges(s, kin)
    lo, hi = lo.copy(), hi.copy()
    hi[11 - 8] = lo[11 - 8]  # theta1d of q5 (an input of network 4 only) held still
    comp = RBFCompensator(s.controller.rbf, lo, hi)
    assert comp.centres[3].shape[1] == 10 and comp.centres[0].shape[1] == 10
    x = np.random.default_rng(2).normal(0, 0.1, 20)
    y = x.copy()
    y[11] += 5.0
    assert_allclose(comp.basis(x), comp.basis(y), rtol=0, atol=0)


def test_the_registry_places_rbf_over_the_task_reference(setup):
    """The rbf controller is the hybrid law around RBFCompensator, its box from the task's
    reference (reference_ranges), which make_controller computes."""
    from scorbot_drake.control import HybridForceController

    s, kin, _ = setup
    ctrl = make_controller(s, "rbf", kinematics=kin)
    want = RBFCompensator(s.controller.rbf, *reference_ranges(s, kin))
    assert type(ctrl) is HybridForceController and isinstance(ctrl.compensator, RBFCompensator)
    assert_allclose(ctrl.compensator.lo, want.lo, rtol=0, atol=0)
    assert_allclose(ctrl.compensator.hi, want.hi, rtol=0, atol=0)


# --- two_layer ---------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
def test_two_layer_outputs_and_derivatives_equal_lewis_law(setup, seed):
    s, kin, q0 = setup
    ctrl = make_controller(s, "two_layer", kinematics=kin)
    ctx = ctrl.CreateDefaultContext()
    N2 = 6
    sel = sorted({i for ix in PAPER_INPUTS for i in ix if i != ONE})
    assert len(sel) == 19 and 8 not in sel  # all of x but theta1d of the base
    nW, nV = (N2 + 1) * 5, (len(sel) + 1) * N2
    assert ctx.num_continuous_states() == nW + nV
    rng = np.random.default_rng(seed)
    values = fix_inputs(ctrl, ctx, rng, q0 + rng.normal(0, 0.02, 5))
    state = rng.normal(0, 0.5, nW + nV)
    ctx.SetContinuousState(state)
    W, V = state[:nW].reshape(N2 + 1, 5), state[nW:].reshape(len(sel) + 1, N2)
    x, r, _, _ = law_by_hand(s, kin, values, np.zeros(5))
    xbar = np.append(x[sel], 1.0)
    z = V.T @ xbar
    sig_hat = np.concatenate([[1.0], sigmoid(z)])
    dsig_hat = np.vstack([np.zeros(N2), np.diag(sigmoid(z) * (1 - sigmoid(z)))])  # d sig_hat / dz
    # dsig_hat is the Jacobian of sig_hat (central differences)
    h = 1e-6
    fd = np.column_stack([(np.concatenate([[1.0], sigmoid(z + h * ek)]) - np.concatenate([[1.0], sigmoid(z - h * ek)]))
                          / (2 * h) for ek in np.eye(N2)])
    assert_allclose(fd, dsig_hat, atol=1e-9)
    f_hat = W.T @ sig_hat
    _, _, u, _ = law_by_hand(s, kin, values, f_hat)
    assert_allclose(ctrl.GetOutputPort("f_hat").Eval(ctx), f_hat, rtol=1e-12, atol=1e-14)
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), u, rtol=1e-12, atol=1e-14)
    F, G, kappa, nr = 3.0, 1.7, 0.3, np.linalg.norm(r)
    W_dot = F * np.outer(sig_hat, r) - F * np.outer(dsig_hat @ V.T @ xbar, r) - kappa * F * nr * W
    V_dot = G * np.outer(xbar, dsig_hat.T @ W @ r) - kappa * G * nr * V
    derivatives = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    assert_allclose(derivatives[:nW], W_dot.ravel(), rtol=1e-12, atol=1e-14)
    assert_allclose(derivatives[nW:], V_dot.ravel(), rtol=1e-12, atol=1e-14)
    assert_allclose(ctrl.GetOutputPort("compensator_state").Eval(ctx), state)


def test_two_layer_starts_at_zero_W_and_seeded_V(setup):
    s, kin, _ = setup
    cfg = s.controller.two_layer
    ctrl = make_controller(s, "two_layer", kinematics=kin)
    x0 = ctrl.CreateDefaultContext().get_continuous_state_vector().CopyToVector()
    comp = ctrl.compensator
    nW = (cfg.hidden + 1) * 5
    assert np.all(x0[:nW] == 0) and np.all(np.abs(x0[nW:]) <= cfg.V_init) and np.abs(x0[nW:]).max() > 0.5 * cfg.V_init
    assert_allclose(x0[nW:], TwoLayerCompensator(cfg, cfg.seed).V0.ravel(), atol=0)
    other = copy.deepcopy(s)
    other.controller.two_layer.seed = 1
    assert not np.array_equal(make_controller(other, "two_layer", kinematics=kin).compensator.V0, comp.V0)
    # compare's seed sweep steps controller.two_layer.seed: each run draws its own V(0)
    assert "two_layer" in SEEDED_CONTROLLERS and {"rbf", "two_layer"} <= set(controller_names())
    jobs = make_jobs(s, Path("unused"), ["two_layer"], 3, 1.0)
    V0s = [make_controller(scenario_from_text(j.scenario_text), "two_layer", kinematics=kin).compensator.V0 for j in jobs]
    assert len(jobs) == 3 and not np.array_equal(V0s[0], V0s[1]) and not np.array_equal(V0s[1], V0s[2])
    assert [scenario_from_text(j.scenario_text).controller.two_layer.seed for j in jobs] == [cfg.seed + k for k in range(3)]


# --- scenario keys -----------------------------------------------------------------------------


@pytest.mark.parametrize("text, key, allowed", [
    ("controller: {rbf: {F_W: -1}}", "controller.rbf.F_W", ">= 0"),
    ("controller: {rbf: {width_scale: 0}}", "controller.rbf.width_scale", "> 0"),
    ("controller: {rbf: {e_range: .nan}}", "controller.rbf.e_range", "> 0"),
    ("controller: {rbf: {centres: [4, 4, 4]}}", "controller.rbf.centres", "5 integers"),
    ("controller: {rbf: {centres: [4, 4, 0, 4, 4]}}", r"controller.rbf.centres\[2\]", "1 to 1000"),
    ("controller: {two_layer: {hidden: 0}}", "controller.two_layer.hidden", "1 to 1000"),
    ("controller: {two_layer: {seed: -2}}", "controller.two_layer.seed", ">= 0"),
    ("controller: {two_layer: {V_init: 0}}", "controller.two_layer.V_init", "> 0"),
    ("controller: {two_layer: {kappa: -0.1}}", "controller.two_layer.kappa", ">= 0"),
    ("controller: {two_layer: {G: .inf}}", "controller.two_layer.G", ">= 0"),
])
def test_bad_keys_are_refused_by_name(tmp_path, text, key, allowed):
    p = tmp_path / "s.yaml"
    p.write_text(text + "\n")
    with pytest.raises(ScenarioError, match=f"{key}.*out of range.*{allowed}"):
        load_scenario(p)


def test_wrong_types_are_refused(tmp_path):
    p = tmp_path / "s.yaml"
    for text, key in (("controller: {rbf: {bias: maybe}}", "controller.rbf.bias"),
                      ("controller: {two_layer: {hidden: 2.5}}", "controller.two_layer.hidden")):
        p.write_text(text + "\n")
        with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
            load_scenario(p)


# --- closed loop -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper_runs():
    s = load_scenario("paper")
    return {name: simulate(s, controller=name, duration=4.0) for name in ("neural", "rbf", "two_layer")}


@pytest.mark.parametrize("name, max_state_norm", [("rbf", 5.0), ("two_layer", 20.0)])
def test_closed_loop_on_the_paper_preset(paper_runs, name, max_state_norm):
    """two_layer's state holds V (norm about 12 at V(0)) beside W."""
    m, paper = paper_runs[name], paper_runs["neural"]
    assert m["status"] == "completed", m["reason"]
    assert m["max_W_fro"] < max_state_norm
    assert m["eps_s"] < 1.5 * paper["eps_s"]
    # The force: held in contact and where the paper network holds it ((P-29): lambda_err about
    # -lambda_0 / (K_F + 1), the weight along J_h^T that no L s-driven law learns).
    assert m["min_lambda_after_ramp"] > 5.0
    assert m["mean_lambda_err_after_ramp"] == pytest.approx(paper["mean_lambda_err_after_ramp"], rel=0.1)
    assert m["max_abs_lambda_err_after_ramp"] < 1.2 * paper["max_abs_lambda_err_after_ramp"]


# --- the force-aware signal --------------------------------------------------------------------


def force_aware_r(kin, values, L_s, k_lambda):
    """r = L s - k_lambda J_h^T lambda_err at the fixed inputs."""
    J_h = kin.evaluate(values["plant_state"][:5]).J_h[0]
    return L_s - k_lambda * J_h * (values["lambda_d"][0] - values["lambda"][0])


@pytest.mark.parametrize("k_lambda", [0.0, 0.05])
def test_rbf_force_adapts_by_the_force_aware_signal(setup, k_lambda):
    """rbf_force: (P-23)'s kernel with r for L s; f_hat and u are rbf's; k_lambda = 0 is rbf."""
    s, kin, q0 = setup
    s = copy.deepcopy(s)
    s.controller.rbf_force.k_lambda = k_lambda
    ctrl, plain = make_controller(s, "rbf_force", kinematics=kin), make_controller(s, "rbf", kinematics=kin)
    ctx, plain_ctx = ctrl.CreateDefaultContext(), plain.CreateDefaultContext()
    rng = np.random.default_rng(4)
    values = fix_inputs(ctrl, ctx, rng, q0 + rng.normal(0, 0.02, 5), lam=6.0)
    fix_controller_inputs(plain, plain_ctx, values)
    W = rng.normal(0, 0.5, ctrl.compensator.num_states)
    ctx.SetContinuousState(W)
    plain_ctx.SetContinuousState(W)
    x0, L_s, _, _ = law_by_hand(s, kin, values, np.zeros(5))
    f_hat, phis = rbf_by_hand(ctrl.compensator, s.controller.rbf, x0, W)
    assert_allclose(ctrl.GetOutputPort("f_hat").Eval(ctx), f_hat, rtol=1e-12, atol=1e-14)
    r = force_aware_r(kin, values, L_s, k_lambda)
    W_dot = law.weights_dot(ctrl.compensator.split(W), phis, r, 3.0, 0.2)
    derivatives = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    assert_allclose(derivatives, W_dot, rtol=1e-12, atol=1e-14)
    plain_dot = plain.EvalTimeDerivatives(plain_ctx).CopyToVector()
    if k_lambda == 0.0:
        np.testing.assert_array_equal(derivatives, plain_dot)
    else:
        assert np.abs(derivatives - plain_dot).max() > 1e-4


@pytest.mark.parametrize("k_lambda", [0.0, 0.3])
def test_two_layer_force_tunes_both_layers_with_the_force_aware_signal(setup, k_lambda):
    """two_layer_force: Lewis's law with r for L s, its e-modification on ||r||."""
    s, kin, q0 = setup
    s = copy.deepcopy(s)
    s.controller.two_layer_force.k_lambda = k_lambda
    ctrl, plain = make_controller(s, "two_layer_force", kinematics=kin), make_controller(s, "two_layer", kinematics=kin)
    ctx, plain_ctx = ctrl.CreateDefaultContext(), plain.CreateDefaultContext()
    rng = np.random.default_rng(6)
    values = fix_inputs(ctrl, ctx, rng, q0 + rng.normal(0, 0.02, 5), lam=6.0)
    fix_controller_inputs(plain, plain_ctx, values)
    N2, n_in = 6, 20
    nW = (N2 + 1) * 5
    state = rng.normal(0, 0.5, nW + n_in * N2)
    ctx.SetContinuousState(state)
    plain_ctx.SetContinuousState(state)
    W, V = state[:nW].reshape(N2 + 1, 5), state[nW:].reshape(n_in, N2)
    x, L_s, _, _ = law_by_hand(s, kin, values, np.zeros(5))
    sel = sorted({i for ix in PAPER_INPUTS for i in ix if i != ONE})
    xbar = np.append(x[sel], 1.0)
    z = V.T @ xbar
    sig_hat = np.concatenate([[1.0], sigmoid(z)])
    dsig_hat = np.vstack([np.zeros(N2), np.diag(sigmoid(z) * (1 - sigmoid(z)))])
    r = force_aware_r(kin, values, L_s, k_lambda)
    F, G, kappa, nr = 3.0, 1.7, 0.3, np.linalg.norm(r)
    W_dot = F * np.outer(sig_hat, r) - F * np.outer(dsig_hat @ V.T @ xbar, r) - kappa * F * nr * W
    V_dot = G * np.outer(xbar, dsig_hat.T @ W @ r) - kappa * G * nr * V
    derivatives = ctrl.EvalTimeDerivatives(ctx).CopyToVector()
    assert_allclose(derivatives, np.concatenate([W_dot.ravel(), V_dot.ravel()]), rtol=1e-12, atol=1e-14)
    assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), plain.GetOutputPort("actuation").Eval(plain_ctx),
                    rtol=0, atol=0)
    plain_dot = plain.EvalTimeDerivatives(plain_ctx).CopyToVector()
    if k_lambda == 0.0:
        np.testing.assert_array_equal(derivatives, plain_dot)
    else:
        assert np.abs(derivatives - plain_dot).max() > 1e-4


@pytest.mark.parametrize("name, section", [("rbf_force", "rbf_force"), ("two_layer_force", "two_layer_force"),
                                           ("adaptive_force", "adaptive_force"), ("neural_force", "neural_force")])
def test_k_lambda_is_refused_below_zero_and_warned_above_the_stable_range(name, section):
    from scorbot_drake.scenario.schema import validate

    s = load_scenario("paper")
    cfg = getattr(s.controller, section)
    cfg.k_lambda = -0.1
    with pytest.raises(ScenarioError, match=f"controller.{section}.k_lambda = -0.1 is out of range"):
        validate(s)
    bound = FORCE_AWARE[section].stable_k_lambda
    cfg.k_lambda = 2 * bound if math.isfinite(bound) else 1e9
    with pytest.warns(UserWarning, match=f"controller.{section}.k_lambda = .* is above .*the learning may diverge"):
        validate(s)


def test_each_force_aware_section_keeps_its_default_bound_and_page():
    """One config class (ForceAwareConfig) for the four sections, each with its own k_lambda
    default, its own largest stable value and its own page in the warning."""
    c = ControllerConfig()
    got = {name: (type(getattr(c, name)).__name__, getattr(c, name).k_lambda, FORCE_AWARE[name].stable_k_lambda,
                  FORCE_AWARE[name].measured) for name in FORCE_AWARE}
    assert got == {"neural_force": ("ForceAwareConfig", 5.0, 7.0, "docs/neural.md"),
                   "rbf_force": ("ForceAwareConfig", 0.1, 0.8, "docs/compensators.md"),
                   "two_layer_force": ("ForceAwareConfig", 0.3, 2.0, "docs/compensators.md"),
                   "adaptive_force": ("ForceAwareConfig", 0.1, 0.3, "docs/adaptive.md")}
    c.two_layer_force.k_lambda = 2.5
    with pytest.warns(UserWarning, match=r"^controller.two_layer_force.k_lambda = 2.5 is above 2, the largest found "
                      r"stable on the paper preset \(less on the tuned one: docs/compensators.md\): the learning"):
        c.check()
