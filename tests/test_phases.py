"""The whole task (scorbot_drake/task/schedule.py, control/mode_switch.py): approach, guarded
touchdown, tracking, lift-off.

Pinned: the mode switch on a context with fixed inputs, both directions, with its hysteresis (a
bounce shorter than RELEASE_TIME keeps the contact mode, the schedule frees it at t_lift); the
free-space law against its closed form, and the blend of the hand-over; the reference's phases
(D above the surface along the normal by the elevation, lambda_d held at the guard's force, the
tracking shifted by the approach); a task without phases is today's, sample for sample; and one
short closed loop through the touchdown (free space first, one switch to contact, the force
held near the guard's, no contact loss).
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.control.mode_switch import (
    BLEND_TIME,
    CONTACT,
    FREE,
    RELEASE_FRACTION,
    RELEASE_TIME,
    FreeSpaceConfig,
    FreeSpaceLaw,
    ModeSwitch,
)
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario, with_overrides
from scorbot_drake.task.reference import TaskReference
from scorbot_drake.task.schedule import Schedule, schedule

PLAN = Schedule(approach=3.0, tracking=21.0, release=1.0, lift=2.0, approach_height=0.02, retract_height=0.02,
                touchdown_force=1.0)


class _Stepped:
    """The switch alone in a Simulator: its own periodic update, one plant step at a time."""

    def __init__(self, switch):
        from pydrake.systems.analysis import Simulator

        self.switch, self.sim = switch, Simulator(switch)
        self.ctx = self.sim.get_mutable_context()

    def __call__(self, t, lam):
        """The mode after the update at t (the first step at or after t) with lambda on the input."""
        self.switch.get_input_port().FixValue(self.ctx, [lam])
        k = int(np.ceil(t / 0.001 - 1e-9))
        self.sim.AdvanceTo(k * 0.001 + 1e-6)  # the update at k h has happened
        return self.switch.GetOutputPort("mode").Eval(self.ctx)[0]


def test_the_mode_switches_to_contact_above_the_guard_and_back_with_hysteresis():
    switch = ModeSwitch(PLAN, period=0.001, landing_until=4.0)
    stepped = _Stepped(switch)
    ctx = stepped.ctx

    def _updated(_switch, _ctx, t, lam):  # the mode after the update at t
        return stepped(t, lam)

    assert switch.GetOutputPort("mode").Eval(ctx)[0] == FREE  # an approach starts in free space
    assert _updated(switch, ctx, 1.0, 0.9) == FREE  # below the guard
    assert _updated(switch, ctx, 1.001, 1.1) == CONTACT  # above it: touchdown
    assert switch.GetOutputPort("blend").Eval(ctx)[0] == pytest.approx(0.001 / BLEND_TIME)
    # a bounce: lambda below a quarter of the guard, but shorter than RELEASE_TIME
    t = 1.002
    for _ in range(int(RELEASE_TIME / 0.001) - 2):
        assert _updated(switch, ctx, t, 0.5 * RELEASE_FRACTION) == CONTACT
        t += 0.001
    assert _updated(switch, ctx, t, 5.0) == CONTACT  # back on: the low time starts over
    # staying off for RELEASE_TIME during the landing: free again
    modes = [_updated(switch, ctx, t + 0.001 * (k + 1), 0.0) for k in range(int(RELEASE_TIME / 0.001) + 1)]
    assert modes[0] == CONTACT and modes[-1] == FREE
    # after the landing a loss of contact is the checks' to judge, not the switch's
    assert _updated(switch, ctx, 4.5, 2.0) == CONTACT
    assert _updated(switch, ctx, 4.6, 0.0) == CONTACT and _updated(switch, ctx, 4.7, 0.0) == CONTACT
    assert _updated(switch, ctx, PLAN.t_lift, 10.0) == FREE  # the schedule frees it at t_lift
    assert _updated(switch, ctx, PLAN.t_lift + 0.5, 10.0) == FREE  # and keeps it free while lifting


def test_a_task_without_an_approach_starts_in_contact():
    plan = Schedule(approach=0.0, tracking=21.0, release=1.0, lift=2.0, retract_height=0.02, touchdown_force=1.0)
    switch = ModeSwitch(plan, period=0.001, landing_until=1.0)
    ctx = switch.CreateDefaultContext()
    assert switch.GetOutputPort("mode").Eval(ctx)[0] == CONTACT
    assert switch.GetOutputPort("blend").Eval(ctx)[0] == 1.0


def test_the_free_space_law_is_its_closed_form_and_hands_over_by_the_blend():
    free = FreeSpaceConfig(K_D=[200.0, 400.0, 200.0, 20.0, 10.0], Lambda=[20.0, 10.0, 20.0, 5.0, 5.0])
    limits = np.array([8.0, 8.0, 8.0, 1.0, 1.0])
    law = FreeSpaceLaw(free, limits, saturate=True)
    ctx = law.CreateDefaultContext()
    rng = np.random.default_rng(2)
    x, q_d, qdot_d = rng.normal(0, 0.3, 10), rng.normal(0, 0.3, 5), rng.normal(0, 0.2, 5)
    x[:5] = q_d - rng.normal(0, 0.002, 5)  # near the reference: no clamping on the big joints
    f_hat, contact = rng.normal(0, 1.0, 5), rng.normal(0, 2.0, 5)
    for name, value in (("plant_state", x), ("q_d", q_d), ("qdot_d", qdot_d), ("f_hat", f_hat),
                        ("contact_actuation", contact)):
        law.GetInputPort(name).FixValue(ctx, value)
    u_free = f_hat + np.array(free.K_D) * ((qdot_d - x[5:]) + np.array(free.Lambda) * (q_d - x[:5]))
    u_free = np.clip(u_free, -limits, limits)
    for blend, want in ((0.0, u_free), (1.0, contact), (0.3, 0.3 * contact + 0.7 * u_free)):
        law.GetInputPort("blend").FixValue(ctx, [blend])
        assert_allclose(law.get_output_port().Eval(ctx), want, rtol=1e-12, atol=1e-12)


def test_the_reference_lays_out_the_phases_along_the_normal():
    s = load_scenario("touchdown")
    ref = TaskReference(s)
    plan = ref.plan
    assert plan.phased and plan.end == pytest.approx(plan.t_lift + 2.0)
    plain = TaskReference(load_scenario("tuned"))
    start, end = ref.at(0.0), ref.at(plan.end)
    assert start.elevation == pytest.approx(0.02) and end.elevation == pytest.approx(0.02)
    assert_allclose(start.p_D_d, plain.at(0.0).p_D_d + [0.0, 0.0, 0.02], atol=1e-12)  # up along the table's normal
    assert start.lambda_d == s.task.touchdown_force and end.lambda_d == 0.0
    h = ref.kinematics.evaluate(start.q_d).h
    assert h == pytest.approx(0.02, abs=1e-9)  # the IK puts D there
    for tau in (0.5, 5.0, 12.3):  # the tracking is the task without phases, shifted
        a, b = ref.at(plan.t_touch + tau), plain.at(tau)
        assert_allclose(a.q_d, b.q_d, rtol=0, atol=1e-12)
        assert a.lambda_d == pytest.approx(max(b.lambda_d, s.task.touchdown_force if tau < 1.0 else 0.0))
    stacked = ref.stacked_every()
    k = np.searchsorted(stacked["t"], plan.t_touch + 5.0)
    assert_allclose(stacked["q_d"][k], ref.at(stacked["t"][k]).q_d, atol=1e-12)  # at once = one by one
    assert np.all(np.diff(stacked["elevation"][stacked["t"] < plan.t_touch]) <= 1e-12)  # coming down
    assert stacked["elevation"][stacked["t"] < plan.t_touch][-1] == pytest.approx(-0.001)  # pressing 1 mm in


def test_without_phases_the_task_is_todays_sample_for_sample():
    s = load_scenario("tuned")
    plan = schedule(TaskReference.timed(s), 21.0)
    assert not plan.phased and plan.end == 21.0
    stacked = TaskReference(s).stacked_every()
    assert stacked["t"][-1] == pytest.approx(21.0) and not np.any(stacked["elevation"])


def test_bad_phase_keys_are_refused_by_name():
    with pytest.raises(ScenarioError, match="task.approach_speed = 0.0 is out of range"):
        with_overrides(load_scenario("touchdown"), ["task.approach_speed=0"])
    with pytest.raises(ScenarioError, match="task.approach_height = -0.01 is out of range"):
        with_overrides(load_scenario("tuned"), ["task.approach_height=-0.01"])


def test_a_closed_loop_through_the_touchdown(tmp_path):
    """From 20 mm above the table, held 2 s, down at 10 mm/s: free space first (the tip off the
    table, no force), one switch to contact at the guard, the force then held near the guard's
    1 N until the tracking starts, its overshoot small, the compensator's state bounded."""
    from scorbot_drake.runs.run_folder import load_run

    s = load_scenario("touchdown")
    plan = TaskReference(s).plan
    m = simulate(s, duration=plan.t_touch + 0.5, out_dir=tmp_path)
    assert m["status"] == "completed", m["reason"]
    log = load_run(tmp_path)
    t, lam, mode = log["t"], log["lambda"].ravel(), log["controller.mode"].ravel()
    switches = np.flatnonzero(np.diff(mode))
    assert len(switches) == 1 and mode[0] == FREE and mode[-1] == CONTACT  # one touchdown, no chatter
    t_switch = t[switches[0] + 1]
    assert 2.0 < t_switch < plan.t_touch  # after the hold, before the tracking's start
    assert np.all(np.abs(lam[t < 2.0]) < 0.6)  # in the air: the tool's own inertia at most
    held = (t > t_switch + 0.3) & (t < plan.t_touch)
    assert held.any() and 0.5 < lam[held].mean() < 1.5  # the guard's force held
    # The touch's excess over lambda_d within 20% of the 10 N held force (0.77 N measured, over the
    # guard's 1 N target at the first contact: touchdown_overshoot 0.77).
    assert m["touchdown_target_force"] == pytest.approx(1.0) and m["touchdown_excess_force"] < 2.0
    assert m["touchdown_overshoot"] == pytest.approx(m["touchdown_excess_force"] / m["touchdown_target_force"])
    assert m["max_W_fro"] < 10.0
    tip = log["plant_state"][0, :5]
    from scorbot_drake.model.kinematics import ConstraintKinematics

    assert ConstraintKinematics.from_scenario(s).evaluate(tip).h > 0.015  # it started 20 mm above the table


def test_the_touchdown_scenario_meets_its_targets_from_approach_to_lift_off(tmp_path):
    """The whole `touchdown` task (36.8 s): the touch's excess force within 20% of the held lambda_d, the
    tracking at the surface scenarios' targets with no contact lost, then no force and the tip
    more than 15 mm above the table."""
    from scorbot_drake.runs.run_folder import load_run

    m = simulate(load_scenario("touchdown"), out_dir=tmp_path)
    assert m["status"] == "completed", m["reason"]  # a contact loss in the tracking would have failed it
    assert m["touchdown_excess_force"] <= 0.2 * 10.0 and m["touchdown_peak_force"] < 4.0  # the touch, not the ramp
    assert m["tip_error_rms_after_ramps"] <= 0.002
    assert m["rms_lambda_err_after_ramps"] <= 0.3 and m["max_abs_lambda_err_after_ramps"] <= 1.0
    assert abs(m["mean_T_over_lambda_sliding"] - 0.2) <= 0.02
    assert m["final_tip_height"] >= 0.015
    log = load_run(tmp_path)
    t, lam = log["t"], log["lambda"].ravel()
    assert np.all(np.abs(lam[t > t[-1] - 1.0]) < 0.1)  # the last second: off the table
    assert np.diff(log["controller.mode"].ravel()).nonzero()[0].size == 2  # down once, up once
