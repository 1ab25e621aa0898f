"""The arm's wire interface (scorbot_drake/station/wire.py, docs/hardware-interface.md).

Pinned: the three messages carry the arm's signals exactly (encode, decode, the same numbers);
the channels take a suffix and refuse a malformed one; the command gate applies a good command
and refuses, in one line naming what was wrong, each malformed one (undecodable bytes, a wrong
joint count, another control mode, a NaN, a torque over the drive's limit, a repeated, stale or
unexpected utime), counting each by reason and applying none; a status and its command make the
round trip through Drake's LCM in one process (memq://).
"""

import math
import re

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from scorbot_drake.station.wire import (
    TORQUE_MODE,
    CommandGate,
    channels,
    command_message,
    force_torque_message,
    status_message,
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
    assert channels() == {"status": "SCORBOT_STATUS", "force_torque": "SCORBOT_FORCE_TORQUE", "command": "SCORBOT_COMMAND"}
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


def test_the_gate_applies_a_good_command_and_refuses_it_again_and_an_older_one():
    gate = CommandGate(LIMITS)
    tau, why = gate.check(_command(utime=2000), expected_utime=2000)
    assert why is None and np.array_equal(tau, [1.0, 2.0, 3.0, 0.5, 0.5]) and gate.last_utime == 2000
    assert gate.check(_command(utime=2000))[1] == "repeated utime: 2000 us is the last applied command's"
    assert gate.check(_command(utime=1000))[1] == "stale utime: 1000 us is older than the last applied command's 2000 us"
    assert gate.rejected == {"repeated utime": 1, "stale utime": 1} and gate.last_utime == 2000
    assert gate.check(_command(utime=3000), expected_utime=None)[1] is None  # realtime: the newest wins


def test_a_status_and_its_command_make_the_round_trip_through_lcm_in_one_process():
    lcm = DrakeLcm("memq://")
    ch = channels("_T")
    gate, applied, seen = CommandGate(LIMITS), [], []

    def controller(data):  # answers each status with a torque command stamped with its utime
        s = lcmt_panda_status.decode(data)
        seen.append(s.utime)
        lcm.Publish(ch["command"], command_message(s.utime, -0.5 * np.asarray(s.joint_position)).encode())

    lcm.Subscribe(ch["status"], controller)
    lcm.Subscribe(ch["command"], lambda data: applied.append(gate.check(data, expected_utime=seen[-1])))
    for k in range(5):
        q = np.full(5, 0.1 * k)
        lcm.Publish(ch["status"], status_message(k * 0.001, q, np.zeros(5), np.zeros(5), np.zeros(5)).encode())
        while len(applied) <= k:
            assert lcm.HandleSubscriptions(100) > 0
    assert seen == [0, 1000, 2000, 3000, 4000]
    assert [why for _, why in applied] == [None] * 5
    assert np.allclose(applied[-1][0], -0.5 * 0.4) and gate.last_utime == 4000
