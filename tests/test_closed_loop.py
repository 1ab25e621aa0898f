"""The closed loop: the real Drake plant (hydroelastic table, joint friction, F/T sensor) under
the neural hybrid controller on the paper task (SPEC sections 4, 6, 7).

Pins the physics: weights bounded; the force error after the ramp bounded by what (P-29) says;
the friction ratio T/lambda = mu while sliding; the compensation takes over (Fig. 4b); with the
tuned preset it learns (second lap better than the first) and holds the force under 1 N; with
adaptation off (F_W = 0) the motion error is clearly larger. One full paper run and one full
tuned run are shared by the tests of this module (about a minute in all).
"""


import numpy as np
import pytest

from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario


def window(log, key, t0, t1):
    t = log["t"]
    return log[key][(t >= t0) & (t < t1)]


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x) ** 2)))


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    m = simulate(load_scenario("paper"), "neural", out_dir=out)
    return m, dict(np.load(out / "log.npz"))


@pytest.fixture(scope="module")
def tuned_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tuned")
    m = simulate(load_scenario("tuned"), "neural", out_dir=out)
    return m, dict(np.load(out / "log.npz"))


def test_paper_run_completes_with_every_signal_logged(paper_run):
    m, log = paper_run
    assert m["status"] == "completed" and m["stopped_at"] == pytest.approx(21.0)
    assert m["paper_figures_apply"] is True and "paper_figures_note" not in m  # the paper's task, whole
    assert log["t"].size == 21001  # every plant step
    for key in ("plant_state", "lambda", "F_E", "controller.compensator_state", "controller.f_hat", "controller.u_PD",
                "controller.u_F", "controller.nu", "controller.actuation", "controller.L_s_norm", "reference.q_d",
                "reference.lambda_d"):
        assert log[key].shape[0] == 21001, key


def test_paper_weights_bounded_and_friction_ratio(paper_run):
    m, log = paper_run
    W = log["controller.compensator_state"]
    assert np.all(np.isfinite(W))
    assert 0.1 < m["max_W_fro"] < 10.0  # it adapts, and stays bounded
    assert m["mean_T_over_lambda_sliding"] == pytest.approx(0.2, rel=0.05)
    assert m["saturated_fraction"] == 0.0


def test_paper_force_error_is_the_p29_bound(paper_run):
    """(P-29): the law cannot learn the part of f along J_h^T, and the steady force error is that
    part over (K_F + 1). Here that part is the normal force that gravity, less what f_hat
    carries, puts on the table: lambda_0 = J_h (G - f_hat) / (J_h J_h^T), with G from Drake's
    gravity forces on the controller's own plant. The measured error follows
    -lambda_0 / (K_F + 1) along the whole run (several newtons: the paper's bound at work)."""
    from scorbot_drake.model.kinematics import ConstraintKinematics

    m, log = paper_run
    s = load_scenario("paper")
    kin = ConstraintKinematics.from_scenario(s)
    plant = kin.plant
    ctx = plant.CreateDefaultContext()
    t = log["t"]
    checked = 0
    for k in np.flatnonzero(t >= 2.0)[::250]:
        q = log["plant_state"][k, :5]
        plant.SetPositions(ctx, q)
        G = -plant.CalcGravityGeneralizedForces(ctx)
        J_h = kin.evaluate(q).J_h[0]
        lambda_0 = J_h @ (G - log["controller.f_hat"][k]) / (J_h @ J_h)
        predicted = -lambda_0 / (s.controller.K_F + 1)
        assert log["controller.lambda_err"][k, 0] == pytest.approx(predicted, rel=0.10), t[k]
        checked += 1
    assert checked > 50
    assert -8.0 < m["mean_lambda_err_after_ramp"] < -4.0
    assert m["min_lambda_after_ramp"] > 5.0  # never lost contact


def test_paper_compensation_takes_over(paper_run):
    """Fig. 4b: u_PD of joint 2 shrinks from the first 5 s to the last 5 s while f_hat carries
    most of u."""
    m, log = paper_run
    u_PD2_first = rms(window(log, "controller.u_PD", 0.0, 5.0)[:, 1])
    u_PD2_last = rms(window(log, "controller.u_PD", 16.0, 21.0)[:, 1])
    assert u_PD2_last < u_PD2_first
    f_hat = window(log, "controller.f_hat", 16.0, 21.0)
    u_PD = window(log, "controller.u_PD", 16.0, 21.0)
    # Over the joints that move the arm in the table plane, the learned term dominates the PD term.
    for j in (0, 2, 3):
        assert rms(f_hat[:, j]) > 2 * rms(u_PD[:, j]), j


def test_tuned_learns_and_holds_the_force(tuned_run, paper_run):
    m, log = tuned_run
    assert m["status"] == "completed"
    lap1, lap2 = m["laps"]
    assert lap2["rms_L_s"] < lap1["rms_L_s"]
    assert m["eps_lambda"] < 1.0
    assert m["max_abs_lambda_err_after_ramp"] < 0.5
    assert m["eps_s"] < paper_run[0]["eps_s"]
    assert m["max_W_fro"] < 10.0
    assert m["mean_T_over_lambda_sliding"] == pytest.approx(0.2, rel=0.05)


def test_without_adaptation_the_motion_error_is_clearly_larger(paper_run):
    s = load_scenario("paper")
    s.controller.neural.F_W = 0.0
    m_off = simulate(s, "neural", duration=10.0)
    eps_on = rms(window(paper_run[1], "controller.L_s_norm", 0.0, 10.0))
    # Without (P-23) f_hat stays 0: the hybrid PD with the paper's gains, whose arm sags (about
    # 1.5 rad/s against 0.06 with learning, measured); it still runs to its end.
    assert m_off["status"] == "completed"
    assert m_off["eps_s"] > 5 * eps_on
