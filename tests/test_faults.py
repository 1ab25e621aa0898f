"""Faults the closed loop must ride through (scenarios/fault_*.yaml, on the tuned preset), each
run for 4 s with the fault at t = 2 s, against the physics: the run completes, the weights stay
bounded, and the measured force is back within 10% of lambda_d within a stated time."""

import numpy as np
import pytest

from scorbot_drake import load_scenario, simulate

LAMBDA_D = 10.0
FAULTS = ("fault_sensor_dropout", "fault_sensor_freeze", "fault_push", "fault_mu035", "fault_payload")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for name in FAULTS:
        d = tmp_path_factory.mktemp(name)
        m = simulate(name, controller="neural", out_dir=d, duration=4.0)
        with np.load(d / "log.npz") as f:
            out[name] = (m, {k: f[k] for k in f.files})
    return out


def within_10_percent_from(log, t_from):
    t, lam = log["t"], log["lambda"].ravel()
    return bool(np.max(np.abs(lam[t >= t_from] - LAMBDA_D)) < 0.1 * LAMBDA_D)


@pytest.mark.parametrize("name", FAULTS)
def test_the_run_completes_with_bounded_weights(runs, name):
    m, log = runs[name]
    assert m["status"] == "completed", m["reason"]
    assert m["max_W_fro"] < 2.0  # the nominal tuned run peaks at 1.0
    assert np.all(np.isfinite(log["controller.compensator_state"]))


def test_sensor_dropout_is_held_flagged_and_frozen(runs):
    """NaN for 50 ms: the law holds the last finite reading (policy 'hold'), flags exactly those
    samples, adapts nothing meanwhile, and the force stays within 10% throughout."""
    m, log = runs["fault_sensor_dropout"]
    t = log["t"]
    fault = log["controller.sensor_fault"].ravel() > 0.5
    assert np.isnan(log["lambda"].ravel()[fault]).all()  # the sensor did drop out
    assert fault.sum() == 50 and t[fault][0] == pytest.approx(2.0) and t[fault][-1] == pytest.approx(2.049)
    W = log["controller.compensator_state"][fault]
    assert np.array_equal(W[0], W[-1])
    lam = log["lambda"].ravel()
    ok = ~fault & (t >= 1.5)
    assert np.max(np.abs(lam[ok] - LAMBDA_D)) < 0.1 * LAMBDA_D


def test_sensor_dropout_without_the_policy_stops_cleanly_naming_the_port(tmp_path):
    s = load_scenario("fault_sensor_dropout")
    s.controller.sensor_fault = "stop"
    m = simulate(s, controller="neural", out_dir=tmp_path, duration=2.5)
    assert m["status"] == "failed" and "'sensor_reading' (lambda)" in m["reason"] and "not finite" in m["reason"]
    assert 1.998 <= m["stopped_at"] <= 2.0
    with np.load(tmp_path / "log.npz") as log:
        assert log["t"][-1] > 1.99  # the log up to the fault is kept


def test_sensor_freeze_rides_through(runs):
    m, log = runs["fault_sensor_freeze"]
    t, lam = log["t"], log["lambda"].ravel()
    frozen = (t >= 2.0) & (t < 2.05)
    assert np.ptp(lam[frozen]) == 0.0  # the reading did freeze
    assert within_10_percent_from(log, 2.05)


def test_push_loses_the_contact_and_the_force_comes_back(runs):
    """100 N up on the wrist for 0.2 s: the pad is off the table the whole time, the landing is
    hard, and the force is within 10% from 0.5 s after the push, the weights bounded."""
    m, log = runs["fault_push"]
    t, lam = log["t"], log["lambda"].ravel()
    push = (t >= 2.0) & (t < 2.2)
    assert (lam[push] < 0.1).sum() >= 150  # at least 150 of the 200 ms without contact
    assert within_10_percent_from(log, 2.7)
    assert not within_10_percent_from(log, 1.5)  # the fault is visible in the force
    assert m["saturated_fraction"] < 0.01


def test_push_without_anti_windup_is_not_ridden_through(tmp_path):
    """The same push with the force integral unclamped (K_I_limit = 0): it winds up in the air,
    the landing saturates the joints and the loop does not recover: what K_I_limit is for."""
    s = load_scenario("fault_push")
    s.controller.K_I_limit = 0.0
    m = simulate(s, controller="neural", out_dir=tmp_path, duration=3.0)
    with np.load(tmp_path / "log.npz") as f:
        log = {k: f[k] for k in f.files}
    assert m["max_W_fro"] > 10.0 or not within_10_percent_from(log, 2.7)


def test_rougher_table_is_measured_and_cancelled(runs):
    """mu 0.2 -> 0.35 at t = 2 s: the measured T / lambda follows within 5%, the force stays
    within 10%, and the tracking is as good as the nominal run's (0.0154 over these 4 s)."""
    m, log = runs["fault_mu035"]
    t, lam = log["t"], log["lambda"].ravel()
    ratio = np.linalg.norm(log["F_E"][:, 3:], axis=1) / lam
    assert np.mean(ratio[(t > 1.5) & (t < 1.99)]) == pytest.approx(0.20, rel=0.05)
    assert np.mean(ratio[(t > 2.05) & (t < 4.0)]) == pytest.approx(0.35, rel=0.05)
    assert within_10_percent_from(log, 1.5)
    assert m["eps_s"] < 0.03


def test_tool_push_alone_acts_in_its_window_on_the_wrist():
    from scorbot_drake.common.arm import FLANGE_BODY
    from scorbot_drake.model.world import make_arm_plant
    from scorbot_drake.station.faults import ToolPush

    s = load_scenario("fault_push")
    plant = make_arm_plant(s)
    push = ToolPush(plant, s.faults)
    ctx = push.CreateDefaultContext()
    for t, on in ((1.999, False), (2.0, True), (2.1999, True), (2.2, False)):
        ctx.SetTime(t)
        forces = push.get_output_port().Eval(ctx)
        assert len(forces) == (1 if on else 0), t
        if on:
            f = forces[0]
            assert f.body_index == plant.GetBodyByName(FLANGE_BODY).index()
            assert np.allclose(f.F_Bq_W.translational(), [0, 0, 100.0]) and np.allclose(f.F_Bq_W.rotational(), 0)


@pytest.mark.parametrize("yaml, key", [
    ("sensor: {dropout_mode: flicker}\n", "sensor.dropout_mode"),
    ("sensor: {dropout_duration: -0.1}\n", "sensor.dropout_duration"),
    ("controller: {sensor_fault: ignore}\n", "controller.sensor_fault"),
    ("faults: {push_force: -5}\n", "faults.push_force"),
    ("faults: {mu_change: 3.0}\n", "faults.mu_change"),
])
def test_fault_settings_out_of_range_are_named(tmp_path, yaml, key):
    from scorbot_drake.common.checks import ScenarioError

    p = tmp_path / "bad.yaml"
    p.write_text(yaml)
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        load_scenario(p)


def test_payload_is_felt_by_the_tared_sensor_and_taken_up(runs):
    """0.5 kg at the tip at t = 2 s: the measured force drops by about its weight (4.9 N) at
    once, and is back within 10% of lambda_d within 0.1 s."""
    m, log = runs["fault_payload"]
    t, lam = log["t"], log["lambda"].ravel()
    dip = LAMBDA_D - lam[(t >= 2.0) & (t < 2.02)].min()
    assert 0.5 * 0.5 * 9.81 < dip < 1.5 * 0.5 * 9.81, dip
    assert within_10_percent_from(log, 2.1)


def test_add_payload_puts_a_point_mass_at_the_tip():
    from scorbot_drake.common.arm import TOOL_BODY, TOOL_TIP_FRAME
    from scorbot_drake.model.world import make_arm_plant
    from scorbot_drake.station.faults import add_payload

    plant = make_arm_plant(load_scenario("paper"))
    ctx = plant.CreateDefaultContext()
    tool = plant.GetBodyByName(TOOL_BODY)
    before = tool.CalcSpatialInertiaInBodyFrame(ctx)
    add_payload(plant, ctx, 0.5)
    after = tool.CalcSpatialInertiaInBodyFrame(ctx)
    p_D = plant.GetFrameByName(TOOL_TIP_FRAME).GetFixedPoseInBodyFrame().translation()
    assert after.get_mass() == pytest.approx(before.get_mass() + 0.5)
    assert np.allclose(after.CalcComMoment(), before.CalcComMoment() + 0.5 * p_D)
    assert plant.CalcTotalMass(ctx) == pytest.approx(plant.CalcTotalMass(plant.CreateDefaultContext()) + 0.5)


def test_bump_is_ridden_over_and_the_force_comes_back(tmp_path):
    """The 5 mm bump (scenarios/fault_bump.yaml) on the first 9 s: the pad climbs the step
    (up 4 mm or more), runs over the top and falls off; each edge disturbs the force beyond 10%,
    and within 0.5 s of each it is back within 10% of lambda_d."""
    from scorbot_drake.model.kinematics import ConstraintKinematics

    s = load_scenario("fault_bump")
    m = simulate(s, controller="neural", out_dir=tmp_path, duration=9.0)
    assert m["status"] == "completed", m["reason"]
    assert m["max_W_fro"] < 2.0 and m["saturated_fraction"] == 0.0
    with np.load(tmp_path / "log.npz") as f:
        log = {k: f[k] for k in f.files}
    t, lam = log["t"], log["lambda"].ravel()
    kin = ConstraintKinematics.from_scenario(s)
    z = np.array([kin.tool_pose(q).translation()[2] for q in log["plant_state"][::50, :5]])
    assert z.max() > 0.004  # it went over the bump, not through it
    err = np.abs(lam - LAMBDA_D)
    assert err[(t > 3.2) & (t < 3.7)].max() > 1.0 and err[(t > 7.4) & (t < 7.9)].max() > 1.0  # the edges bite
    for a, b in ((3.85, 4.7), (5.3, 7.4), (8.05, 9.0)):
        sel = (t >= a) & (t <= b)
        assert err[sel].max() < 0.1 * LAMBDA_D, (a, b, err[sel].max())
