"""A link that survives what a busy machine and a real network do (wire/arm_loop.py,
wire/controller_loop.py, docs/hardware-interface.md), each case across processes in a private
network of its own (`unshare -rn`).

Pinned: through a relay that drops 1% of the datagrams each way (seeded), and through one that
also duplicates 1% and reorders 1%, a lockstep split run still equals the run of one process to
1e-9 (the arm sends a sample again when its command has not come, the controller answers a
sample it answered with the same command, the arm takes it once and counts it); in real time
the run completes with the lost commands counted as missing. A 100 ms pause of the controller
(SIGSTOP, SIGCONT) does not end a lockstep run: its watchdog guards against a controller that
is gone, not a paused one. In one process: a status with a torque that is not finite is refused
like one with a bad position; the controller answers a status of the sample it answered again
with the very same bytes, and names an older one and a restart without answering them.
"""

import json
import math
import sys

import numpy as np
from test_lcm_processes import (
    SCORBOT,
    TESTS,
    _equal_to_in_process,
    _in_process,
    in_private_network,
)

from scorbot_drake.wire.controller_loop import controller_loop
from scorbot_drake.wire.link import Link
from scorbot_drake.wire.messages import (
    Refusal,
    force_torque_message,
    status_message,
    status_problem,
)

ARM, CONTROLLER = "udpm://239.255.76.67:{}?ttl=0", "udpm://239.255.76.68:{}?ttl=0"


def _relayed_run(tmp_path, port, mode, station_args="", duration=0.3):
    """A station on one bus, `control` (neural) on another, the relay between them. (station's
    metrics.json, the relay's counts, the CompletedProcess)."""
    arm, controller = ARM.format(port), CONTROLLER.format(port)
    relay = f"{sys.executable} {TESTS / 'lcm_peers.py'} relay '{arm}' '{controller}' {mode} 7"
    control = " ".join(SCORBOT) + f" control --controller neural --duration {duration} --lcm '{controller}'"
    station = " ".join(SCORBOT) + (f" station --out {tmp_path}/station --duration {duration} --lcm '{arm}' "
                                   f"--no-report {station_args}")
    r = in_private_network(f"{relay} > {tmp_path}/relay.json & R=$!; {control} 2> {tmp_path}/control.err & C=$!; "
                           f"S=0; {station} || S=$?; wait $C || true; wait $R || true; exit $S", timeout=300)
    m = json.loads((tmp_path / "station" / "metrics.json").read_text())
    return m, json.loads((tmp_path / "relay.json").read_text()), r


def test_through_a_relay_that_drops_a_datagram_in_a_hundred_lockstep_equals_one_process(tmp_path):
    m, relay, r = _relayed_run(tmp_path, 7741, "lossy")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert relay["dropped to the controller"] > 0 and relay["dropped to the arm"] > 0, relay
    assert m["status"] == "completed" and m["link"]["commands_on_time"] == 300
    assert m["link"]["statuses_resent"] >= relay["dropped to the arm"]  # each lost command asked for again
    _equal_to_in_process(tmp_path / "station", _in_process("hardware", "neural", 0.3))


def test_through_a_relay_that_also_duplicates_and_reorders_lockstep_equals_one_process(tmp_path):
    m, relay, r = _relayed_run(tmp_path, 7742, "chaos")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert relay.get("duplicated to the arm", 0) + relay.get("duplicated to the controller", 0) > 0, relay
    assert relay.get("held back to the arm", 0) + relay.get("held back to the controller", 0) > 0, relay
    assert m["status"] == "completed" and m["link"]["commands_refused"] == {}
    assert m["link"]["commands_resent"] > 0  # duplicates and answers to a sample sent again, each taken once
    _equal_to_in_process(tmp_path / "station", _in_process("hardware", "neural", 0.3))


def test_in_real_time_a_lossy_link_completes_with_its_losses_counted(tmp_path):
    m, relay, r = _relayed_run(tmp_path, 7743, "lossy", "--realtime --rate 0.25", duration=0.5)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    assert m["status"] == "completed", m["reason"]
    lost = relay.get("dropped to the arm", 0) + relay.get("dropped to the controller", 0)
    assert lost > 0, relay
    assert m["link"]["commands_missing"] + m["link"]["commands_late"] >= 1
    assert m["link"]["commands_missing"] <= lost + m["link"]["commands_late"] + 50  # not every command lost


def test_a_pause_of_the_controller_does_not_end_a_lockstep_run(tmp_path):
    url = ARM.format(7744)
    control = " ".join(SCORBOT) + f" control --controller neural --duration 0.5 --lcm '{url}'"
    station = " ".join(SCORBOT) + f" station --out {tmp_path}/station --duration 0.5 --lcm '{url}' --no-report"
    pause = ("while [ ! -s $T/station.out ]; do sleep 0.05; done; sleep 0.3; "  # the run under way
             "kill -STOP $C; sleep 0.1; kill -CONT $C")
    r = in_private_network(f"T={tmp_path}; {control} & C=$!; ({station} > $T/station.out 2>&1; echo $? > $T/rc) & S=$!; "
                           f"{pause}; wait $S; wait $C || true; exit $(cat $T/rc)", timeout=300)
    m = json.loads((tmp_path / "station" / "metrics.json").read_text())
    assert r.returncode == 0 and m["status"] == "completed", m["reason"] + r.stderr[-2000:]
    assert m["link"]["commands_on_time"] == 500


def _status(k, tau=(0.0,) * 5):
    msg = status_message(k * 1e-3, [0.0, -0.06, -0.97, -0.54, 0.0], np.zeros(5), list(tau), np.zeros(5))
    return msg


def test_a_status_with_a_torque_that_is_not_finite_is_refused_as_a_bad_position_is():
    why = status_problem(_status(3, tau=(0.0, math.nan, 0.0, 0.0, 0.0)), 1000, last=99)
    assert why == "not finite: joint_torque[1] (shoulder) is nan" and why.reason is Refusal.NOT_FINITE


class _Arm:
    """A controller's side whose answers make the arm's next messages: after sample 0 the arm
    sends status 0 again (it lost the answer) and then sample 1; after sample 1 a late copy of
    status 0 (a restart, as a driver restarted would send it) and sample 2."""

    period = 0.001

    def __init__(self, link):
        self.link, self.asked = link, []

    def _sample(self, k):
        self.link.publish("force_torque", force_torque_message(k * 1e-3, np.zeros(6)))
        self.link.publish("status", _status(k))

    def answer(self, k, state, wrench):
        self.asked.append(k)
        if k == 0:
            self.link.publish("status", _status(0))
            self._sample(1)
        if k == 1:
            self.link.publish("status", _status(0))
            self._sample(2)
        return np.full(5, 0.1 * k)


def test_the_controller_answers_a_sample_sent_again_with_the_same_bytes_and_names_a_restart():
    from collections import Counter

    lines, counts = [], Counter()
    with Link("memq://", "_T", reads=("status", "force_torque", "command")) as link:
        heard = []
        link.bus.subscribe(link.channels["command"], lambda channel, data: heard.append(data))
        arm = _Arm(link)
        arm._sample(0)
        assert controller_loop(arm, link, 3, station_timeout=0.5, say=lines.append, counts=counts) == 3
        link.wait(0.0)
    assert arm.asked == [0, 1, 2]  # each sample computed once
    assert len(heard) == 4 and heard[0] == heard[1]  # the answer to sample 0 sent again: the very same bytes
    assert counts[Refusal.RESENT.value] == 1 and counts[Refusal.RESTART.value] == 1
    assert lines == ["status refused: a driver restart: utime 0 after sample 1: not answered"]
