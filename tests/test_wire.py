"""The arm's wire interface (scorbot_drake/wire/messages.py, docs/hardware-interface.md).

Pinned: the three messages carry the arm's signals exactly (encode, decode, the same numbers);
the channels take a suffix and refuse a malformed one; the command gate applies a good command
and refuses, in one line naming what was wrong, each malformed one (undecodable bytes, a wrong
joint count, another control mode, a NaN, a torque over the drive's limit, a repeated, stale,
unexpected or future utime), counting each by reason and applying none; the controller names a
status that is not one of the run's samples. In one process (memq://), the loops' own parts: the
controller's loop passes over a status without its wrench and refuses a malformed one, and tells
a twin controller sending its very bytes; the arm tells a second controller and its watchdog
counts from the status; a bad URL is one line; a Link is freed with its last user. The
simulated drive reports the torque it applied and its noisy, biased measurement.
"""

import math
import re
import time
import weakref

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.wire.controller_loop import controller_loop
from scorbot_drake.wire.link import Link
from scorbot_drake.wire.messages import (
    TORQUE_MODE,
    CommandGate,
    LinkFailure,
    Refusal,
    channels,
    command_message,
    force_torque_message,
    status_message,
    status_problem,
    utime_of,
    wrench_of,
)

LIMITS = np.array([67.0, 54.0, 54.0, 13.0, 13.0])


def test_the_messages_carry_the_signals_exactly():
    q, v = np.array([0.1, -0.2, 0.3, -0.4, 0.5]), np.array([1e-3, 2e-3, -3e-3, 4e-3, -5e-3])
    tau, tau_c = np.array([1.0, 2.0, 3.0, 0.1, 0.2]), np.array([1.5, 2.5, 3.5, 0.15, 0.25])
    s = lcmt_panda_status.decode(status_message(0.123, q, v, tau, tau_c).encode())
    assert s.utime == 123000 and s.num_joints == 5 and s.control_mode == TORQUE_MODE == 4
    assert np.array_equal(s.joint_position, q) and np.array_equal(s.joint_velocity, v)
    assert np.array_equal(s.joint_torque, tau) and np.array_equal(s.joint_torque_desired, tau_c)
    w = np.array([0.01, -0.02, 0.03, 1.5, -2.5, -10.0])  # [moment; force] in the tool frame
    f = lcmt_force_torque.decode(force_torque_message(0.123, w).encode())
    assert f.timestamp == 123000 and (f.fz, f.tx) == (-10.0, 0.01) and np.array_equal(wrench_of(f), w)
    c = lcmt_panda_command.decode(command_message(123000, tau).encode())
    assert c.utime == 123000 and c.num_joint_torque == 5 and c.control_mode_expected == 4
    assert np.array_equal(c.joint_torque, tau) and c.num_joint_position == 0 and c.num_joint_velocity == 0
    assert utime_of(20.999) == 20999000 and utime_of(0.0015) == 1500


def test_channels_take_a_suffix_and_refuse_a_malformed_one():
    assert channels() == {"status": "SCORBOT_STATUS", "force_torque": "SCORBOT_FORCE_TORQUE", "command": "SCORBOT_COMMAND",
                          "hello": "SCORBOT_HELLO", "end": "SCORBOT_END"}
    assert channels("_B")["command"] == "SCORBOT_COMMAND_B"
    with pytest.raises(ValueError, match=r"channel suffix 'a b' is out of range"):
        channels("a b")


def _command(utime=1000, tau=(1.0, 2.0, 3.0, 0.5, 0.5), n=5, mode=TORQUE_MODE) -> bytes:
    msg = command_message(utime, tau)
    msg.num_joint_torque, msg.control_mode_expected = n, mode
    return msg.encode()


@pytest.mark.parametrize("data, expected, why", [
    (b"\x00garbage", 1000, r"^undecodable: not an lcmt_panda_command"),
    (_command(tau=(1.0, 2.0, 3.0, 0.5), n=4), 1000, r"^joint count: 4 torques, allowed 5$"),
    (_command(mode=1), 1000, r"^control mode: 1, allowed 4 \(torque\)$"),
    (_command(tau=(1.0, math.nan, 3.0, 0.5, 0.5)), 1000, r"^not finite: joint_torque\[1\] \(shoulder\) is nan$"),
    (_command(tau=(1.0, 2.0, 3.0, 13.5, 0.5)), 1000,
     r"^over the limit: joint_torque\[3\] \(wrist_pitch\) = 13.500 N m, allowed \|tau\| <= 13.000 N m"),
    (_command(utime=3000), 2000, r"^unexpected utime: 3000 us, the arm waits for the command of 2000 us$"),
])
def test_the_gate_refuses_each_malformed_command_in_one_line_and_applies_none(data, expected, why):
    gate = CommandGate(LIMITS)
    tau, reason = gate.check(data, expected)
    assert tau is None and "\n" not in reason
    assert re.search(why, reason), reason
    assert sum(gate.rejected.values()) == 1 and gate.last_utime is None  # counted, nothing applied


def test_the_gate_applies_a_good_command_counts_it_sent_again_and_refuses_another_and_an_older_one():
    gate = CommandGate(LIMITS)
    tau, why = gate.check(_command(utime=2000), expected_utime=2000)
    assert why is None and np.array_equal(tau, [1.0, 2.0, 3.0, 0.5, 0.5]) and gate.last_utime == 2000
    tau, why = gate.check(_command(utime=2000))  # the same command again: a re-send, not a refusal
    assert tau is None and why.reason is Refusal.RESENT and gate.resent == 1 and gate.rejected == {}
    tau, why = gate.check(_command(utime=2000, tau=(0.0, 2.0, 3.0, 0.5, 0.5)))  # the same stamp, other torques
    assert why == "repeated utime: 2000 us is the last applied command's, with other torques (a second controller)"
    assert why.reason is Refusal.REPEATED_UTIME
    assert gate.check(_command(utime=1000))[1] == "stale utime: 1000 us is older than the last applied command's 2000 us"
    assert gate.rejected == {"repeated utime": 1, "stale utime": 1} and gate.last_utime == 2000 and gate.resent == 1
    assert gate.check(_command(utime=3000), expected_utime=None)[1] is None  # realtime: the newest wins


def test_the_gate_refuses_a_command_for_a_status_not_yet_published():
    gate = CommandGate(LIMITS)
    assert gate.check(_command(utime=3000), None, newest_utime=2000)[1] == (
        "future utime: 3000 us, the newest status is of 2000 us")
    assert gate.check(_command(utime=2000), None, newest_utime=2000)[1] is None


def _status(utime, q=(0.1, -0.2, 0.3, -0.4, 0.5), n=5):
    """A status of n joints (q padded with zeros past the fifth)."""
    q = list(q) + [0.0] * (n - 5)
    msg = status_message(utime / 1e6, q[:5], np.zeros(5), np.zeros(5), np.zeros(5))
    msg.utime, msg.num_joints = utime, n
    for name in ("joint_velocity", "joint_torque", "joint_torque_desired", "joint_position_desired",
                 "joint_velocity_desired", "joint_acceleration_desired", "joint_torque_external"):
        setattr(msg, name, [0.0] * n)
    msg.joint_position = q
    return msg


@pytest.mark.parametrize("msg, why", [
    (_status(1000, n=6), r"^joint count: 6 joints, allowed 5$"),
    (_status(1000, q=(0.1, math.nan, 0.3, -0.4, 0.5)), r"^not finite: joint_position\[1\] \(shoulder\) is nan$"),
    (_status(1500), r"^utime off the period's grid: 1500 us, allowed k \* 1000 us from 0"),
    (_status(1_766_000_000_000_000), r"^utime past the run's end: 1766000000000000 us, the last sample is of 99000 us$"),
])
def test_a_status_that_is_not_one_of_the_runs_samples_is_named(msg, why):
    reason = status_problem(msg, 1000, last=99)
    assert reason is not None and re.search(why, reason), reason
    assert status_problem(_status(99000), 1000, last=99) is None


class _CountingSide:
    """A controller's side of the wire that answers sample k with k everywhere (no plant: the
    loop's pairing, skipping and refusing are what is tested)."""

    period = 0.001

    def __init__(self):
        self.asked = []

    def answer(self, k, state, wrench_D):
        self.asked.append((k, np.asarray(state).copy(), np.asarray(wrench_D).copy()))
        return np.full(5, float(k))


def _arm_publishes(link, utime, wrench=True, **kw):
    if wrench:
        link.publish("force_torque", force_torque_message(utime / 1e6, [0, 0, 0, 0, 0, -float(utime)]))
    link.publish("status", _status(utime, **kw))


def test_the_controller_loop_passes_over_a_status_without_its_wrench_and_refuses_a_malformed_one():
    """Statuses 0 (without its force-torque message), bytes that are no status, a six-joint one
    and 1: the loop answers 1 with 1's wrench, says each bad one in one line, and its command is
    the only one."""
    side, said = _CountingSide(), []
    with Link("memq://", "_T", reads=("status", "force_torque", "command")) as link:
        commands = []
        link.bus.subscribe(link.channels["command"], lambda channel, data: commands.append(
            lcmt_panda_command.decode(data)))
        _arm_publishes(link, 0, wrench=False)
        link.bus.publish(link.channels["status"], b"\x00garbage")
        _arm_publishes(link, 1000, wrench=False, n=6)
        _arm_publishes(link, 1000)
        assert controller_loop(side, link, 2, station_timeout=0.5, say=said.append) == 2
        link.wait(0.0)
    assert [k for k, _, _ in side.asked] == [1]
    assert side.asked[0][2][5] == -1000.0  # status 1's own wrench
    assert [line.split(" (")[0] for line in said] == [
        "status refused: undecodable: not an lcmt_panda_status", "status refused: joint count: 6 joints, allowed 5"]
    assert [(c.utime, list(c.joint_torque)) for c in commands] == [(1000, [1.0] * 5)]


def test_the_controller_loop_tells_a_twin_sending_its_very_bytes():
    """A second controller that sends byte for byte what this one sends (two copies of one
    deterministic controller): refused, though each command is one this side also sent."""
    side = _CountingSide()
    with Link("memq://", "_T", reads=("status", "force_torque", "command")) as link:
        copied = []

        def twin(channel, data):  # sends once what the controller sent
            if not copied:
                copied.append(data)
                link.bus.publish(channel, data)

        link.bus.subscribe(link.channels["command"], twin)
        _arm_publishes(link, 0)
        _arm_publishes(link, 1000)
        with pytest.raises(LinkFailure, match="another controller publishes on SCORBOT_COMMAND_T"):
            controller_loop(side, link, 5, station_timeout=0.5)


def test_the_arm_tells_a_second_controller_by_two_commands_of_one_sample_with_other_torques():
    from scorbot_drake.wire.arm_loop import ArmStats, StationClock, _Waiting
    from scorbot_drake.wire.link import Recent

    with Link("memq://", "_T", reads=("command",)) as link:
        stats = ArmStats()
        wait = _Waiting(link, CommandGate(LIMITS), Recent(), stats, lambda line: None, 0.5, StationClock(0.1, []))
        link.publish("command", command_message(0, np.zeros(5)))
        link.publish("command", command_message(0, np.full(5, 0.5)))
        link.wait(0.0)
        tau, _ = wait.command(0, None, resend=lambda: None)
        assert np.array_equal(tau, np.zeros(5))
        with pytest.raises(LinkFailure, match="^a second controller: two commands stamped 0 us with other torques"):
            wait.command(1000, 0.0, resend=lambda: None)


def test_the_arms_watchdog_counts_from_the_status_and_ends_in_one_line():
    from scorbot_drake.wire.arm_loop import ArmStats, StationClock, _Waiting
    from scorbot_drake.wire.link import Recent

    with Link("memq://", "_T", reads=("command",)) as link:
        sent = Recent()
        wait = _Waiting(link, CommandGate(LIMITS), sent, ArmStats(), lambda line: None, 0.05, StationClock(0.1, []))
        sent[1000] = time.perf_counter()
        with pytest.raises(LinkFailure) as e:
            wait.command(1000, sent[1000] - 10.0, resend=lambda: None)  # the last good command long before: the status's time counts
        waited = time.perf_counter() - sent[1000]
    assert 0.05 <= waited < 0.5
    assert re.match(r"^watchdog: no valid command for 0\.0[5-9]\d s after the status of 1000 us went out "
                    r"\(hardware.watchdog = 0.05 s\)$", str(e.value)), str(e.value)


def test_a_bad_lcm_url_is_one_line_naming_the_key(tmp_path):
    from scorbot_drake.cli import main

    with pytest.raises(ScenarioError, match=r"^hardware.lcm_url = 'udpm://300.1.1.1:7667': LCM could not open it"):
        Link("udpm://300.1.1.1:7667", "", reads=("command",))
    out = tmp_path / "station"
    assert main(["station", "--duration", "0.01", "--lcm", "udpm://300.1.1.1:7667", "--out", str(out)]) == 2
    assert not out.exists()  # refused before it ran: no empty folder left


def test_the_controller_loop_answers_a_status_sent_again_once():
    side = _CountingSide()
    with Link("memq://", "_T", reads=("status", "force_torque", "command")) as link:
        for _ in range(3):  # the arm sends sample 0 again until a controller answers
            _arm_publishes(link, 0)
        assert controller_loop(side, link, 1, station_timeout=0.5) == 1
    assert [k for k, _, _ in side.asked] == [0] and side.asked[0][2][5] == 0.0


def test_a_link_goes_with_its_last_user():
    link = Link("memq://", "", reads=("status", "command"))
    ref = weakref.ref(link)
    del link
    assert ref() is None


def test_in_real_time_the_arm_takes_the_newest_command_and_counts_the_late_one():
    from scorbot_drake.wire.arm_loop import ArmStats, StationClock, _Waiting
    from scorbot_drake.wire.link import Recent

    with Link("memq://", "_T", reads=("command",)) as link:
        stats, sent = ArmStats(), Recent()
        wait = _Waiting(link, CommandGate(LIMITS), sent, stats, lambda line: None, 0.5, StationClock(0.1, []))
        now = time.perf_counter()
        sent[1000] = sent[2000] = now
        link.publish("command", command_message(1000, np.full(5, 1.0)))  # the last period's, come late
        link.publish("command", command_message(2000, np.full(5, 2.0)))  # this period's
        link.wait(0.0)
        tau, _ = wait.newest(2000, now + 0.05, now, np.zeros(5))
        assert np.array_equal(tau, np.full(5, 2.0)) and (stats.on_time, stats.late) == (1, 1)
        started = time.perf_counter()
        tau, _ = wait.newest(3000, started + 0.02, time.perf_counter(), tau)  # none comes: the last one held
        assert np.array_equal(tau, np.full(5, 2.0)) and 0.02 <= time.perf_counter() - started < 0.4
        assert (stats.on_time, stats.late) == (1, 1)


def test_the_simulated_drive_reports_its_torque_with_its_measurement_error():
    """The split arm's status: joint_torque_desired the torque applied, joint_torque its
    measurement, the applied plus hardware.torque_bias plus noise of hardware.torque_noise_std."""
    from scorbot_drake import load_scenario
    from scorbot_drake.wire.sides import ArmSide

    scenario = load_scenario("hardware")
    scenario.hardware.torque_noise_std = 0.05
    scenario.hardware.torque_bias = [0.1, 0.0, -0.2, 0.0, 0.0]
    arm = ArmSide(scenario)
    tau = np.array([0.5, -1.0, 0.25, 0.0, 0.0])  # small: the arm sags a little on its table
    applied, measured = [], []
    for _ in range(300):
        arm.step()
        arm.latch(tau)
        _, _, a, m = arm.status()
        applied.append(a)
        measured.append(m)
    applied, error = np.array(applied), np.array(measured) - tau
    assert np.array_equal(applied, np.tile(tau, (300, 1)))
    assert np.allclose(error.mean(axis=0), [0.1, 0.0, -0.2, 0.0, 0.0], atol=0.012)  # 4 sigma of the mean
    assert np.allclose(error.std(axis=0), 0.05, rtol=0.15)
