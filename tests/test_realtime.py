"""Real time over the wire (scorbot_drake/wire/arm_loop.py, programs.py, docs/hardware-interface.md).

Pinned, by behaviour rather than by timing: the arm's clock takes out a gap in which its own
process did not run (a pause of the machine) but not a wait it asked for, and a wake-up past its
sample's time moves the clock on instead of catching up; a pause of the machine during the wait
for a command does not trip the watchdog, while silence of the controller still does; a command
that came while the arm stepped is read before the deadline passes it over; the link's figures
count the missing and late commands and say whether a real-time run kept up (not in lockstep);
the report says it. The arm's step runs before its command comes and the latch after it equals
the hold's own latch to the bit. Across two processes (a private network, a slow pace): a
controller that never answers some samples and answers others a period late is counted exactly
so, and the station says in one line that the run did not keep up.
"""

import json
import sys
import time

import numpy as np
import pytest
from test_lcm_processes import SCORBOT, TESTS, in_private_network

from scorbot_drake.wire.arm_loop import ArmStats, StationClock, _Waiting
from scorbot_drake.wire.link import Link, Recent
from scorbot_drake.wire.messages import CommandGate, LinkFailure, command_message
from scorbot_drake.wire.programs import KEPT_UP, kept_up_line, link_figures

LIMITS = np.array([67.0, 54.0, 54.0, 13.0, 13.0])


def test_the_arms_clock_takes_out_a_pause_of_its_own_process_but_not_a_wait_it_asked_for():
    pauses = []
    clock = StationClock(0.005, pauses)
    t0 = clock.now()
    clock.allow(0.03)
    time.sleep(0.03)  # a wait the loop asked for
    t1 = clock.now()
    assert pauses == [] and t1 - t0 >= 0.03
    time.sleep(0.04)  # the process did not run: nothing asked for it
    t2 = clock.now()
    assert len(pauses) == 1 and 0.035 <= pauses[0] < 0.5
    assert t2 - t1 < 0.005  # the clock moved on by the pause's excess only
    assert clock.shifted == pytest.approx(pauses[0])


def test_a_period_that_ran_past_the_samples_time_moves_the_clock_on_instead_of_catching_up():
    pauses, slips = [], []
    clock = StationClock(1.0, pauses, slips)  # no gap counts: only the sample's lateness
    due = clock.now() - 0.010  # the arm's own work ran 10 ms past its sample's time
    clock.sleep_until(due, late=0.0005)
    assert len(slips) == 1 and slips[0] >= 0.010 and pauses == []  # a slip of its clock, no pause
    assert clock.now() - due < 0.002  # on time again: the next periods are whole
    clock.sleep_until(clock.now() - 0.0001, late=0.0005)  # a little late: not a slip
    assert len(slips) == 1


def test_a_wake_up_far_past_the_samples_time_is_a_pause_of_the_machine(monkeypatch):
    pauses, slips = [], []
    clock = StationClock(1.0, pauses, slips)
    asleep = time.sleep
    monkeypatch.setattr(time, "sleep", lambda seconds: asleep(seconds + 0.02))  # the machine stops 20 ms
    due = clock.now() + 0.001
    clock.sleep_until(due, late=0.0005)
    assert len(pauses) == 1 and pauses[0] >= 0.019 and slips == []
    assert clock.now() - due < 0.002


def _waiting(link, watchdog, pause=0.005):
    stats = ArmStats()
    clock = StationClock(pause, stats.pauses)
    return _Waiting(link, CommandGate(LIMITS), Recent(), stats, lambda line: None, watchdog, clock), stats, clock


def test_a_pause_of_the_machine_during_the_wait_is_not_blamed_on_the_controller():
    with Link("memq://", "_T", reads=("command",)) as link:
        wait, stats, clock = _waiting(link, watchdog=0.02)
        t_good = clock.now()
        time.sleep(0.06)  # the whole machine paused: this side did not run for 3 watchdogs
        link.publish("command", command_message(1000, np.full(5, 1.0)))  # the controller, resumed, answers
        tau, _ = wait.newest(1000, clock.now() + 0.01, t_good, np.zeros(5))
        assert np.array_equal(tau, np.full(5, 1.0)) and stats.on_time == 1
        assert len(stats.pauses) == 1 and stats.pauses[0] >= 0.05
        with pytest.raises(LinkFailure, match=r"^watchdog: no valid command for 0\.0[2-9]\d s"):
            wait.newest(2000, clock.now() + 1.0, clock.now(), tau)  # a controller that fell silent still trips it


def test_a_command_that_came_while_the_arm_stepped_is_read_before_the_deadline_passes_it_over():
    with Link("memq://", "_T", reads=("command",)) as link:
        wait, stats, clock = _waiting(link, watchdog=0.5)
        link.publish("command", command_message(1000, np.full(5, 2.0)))  # in the socket, not yet read
        tau, _ = wait.newest(1000, clock.now() - 1e-4, clock.now(), np.zeros(5))  # the deadline already passed
        assert np.array_equal(tau, np.full(5, 2.0)) and (stats.on_time, stats.late) == (1, 0)
        tau, _ = wait.newest(2000, clock.now() - 1e-4, clock.now(), tau)  # nothing came: the last one held
        assert np.array_equal(tau, np.full(5, 2.0)) and stats.on_time == 1


def test_in_lockstep_a_command_in_the_socket_when_the_watchdogs_time_ran_out_is_still_taken():
    with Link("memq://", "_T", reads=("command",)) as link:
        wait, stats, clock = _waiting(link, watchdog=1e-6)  # the time runs out before the first look
        link.publish("command", command_message(1000, np.full(5, 3.0)))  # in the socket, not yet read
        tau, _ = wait.command(1000, clock.now() - 1.0, resend=lambda: None)
        assert np.array_equal(tau, np.full(5, 3.0))
        with pytest.raises(LinkFailure, match=r"^watchdog: no valid command"):
            wait.command(2000, clock.now() - 1.0, resend=lambda: None)  # nothing there: the watchdog


def _stats(published, on_time, late, round_trips, deadline_misses=0, pauses=()):
    return ArmStats(round_trip=list(round_trips), published=published, on_time=on_time, late=late,
                    deadline_misses=deadline_misses, step=[0.0004] * published, pauses=list(pauses))


def test_the_link_figures_count_the_missing_and_late_commands_and_say_whether_real_time_kept_up():
    period = 0.001
    # 200 samples: sample 0 waited for, 159 answers within a period, 20 late (2 ms), 20 never
    stats = _stats(200, 180, 20, [0.0005] * 159 + [0.002] * 20, pauses=[0.03, 0.04])
    link = link_figures(stats, True, 1.0, period)
    assert (link["commands_on_time"], link["commands_late"], link["commands_missing"]) == (180, 20, 0)
    stats.on_time = 160
    link = link_figures(stats, True, 1.0, period)
    assert link["commands_missing"] == 20 and link["within_one_period"] == pytest.approx(160 / 200)
    assert link["kept_up"] is False and link["machine_pauses"] == 2
    assert link["machine_paused_ms"] == pytest.approx(70.0) and link["machine_pause_max_ms"] == pytest.approx(40.0)
    line = kept_up_line(link)
    assert line.startswith("the link did not keep up at x1: 80.0% of commands within one period") and "\n" not in line
    good = link_figures(_stats(1000, 1000, 0, [0.0005] * 999), True, 1.0, period)
    assert good["within_one_period"] == 1.0 and good["kept_up"] is True and kept_up_line(good) is None
    overran = link_figures(_stats(1000, 1000, 0, [0.0005] * 999, deadline_misses=11), True, 1.0, period)
    assert overran["kept_up"] is False  # 1.1% of the periods overran: more than 1 - KEPT_UP
    assert KEPT_UP == 0.99
    slow = link_figures(_stats(100, 100, 0, [0.0015] * 99), True, 0.5, period)  # 2 ms of wall per period at x0.5
    assert slow["within_one_period"] == 1.0 and slow["kept_up"] is True
    lockstep = link_figures(_stats(100, 100, 0, [0.0015] * 99), False, 1.0, period)
    assert lockstep["kept_up"] is None and kept_up_line(lockstep) is None  # lockstep waits: no pace to keep


def test_the_report_says_whether_the_link_kept_up():
    from scorbot_drake.views.report import _link_rows

    stats = _stats(200, 160, 20, [0.0005] * 159 + [0.002] * 20)
    rows = "".join(_link_rows(link_figures(stats, True, 1.0, 0.001), None))
    assert "kept up with real time" in rows and "<b>no</b>" in rows and "the arm's step p50" in rows
    rows = "".join(_link_rows(link_figures(_stats(10, 10, 0, [0.0005] * 9), False, 1.0, 0.001), None))
    assert "kept up with real time" not in rows


def test_the_arm_steps_before_its_command_and_the_latch_after_equals_the_holds_own():
    """ArmSide.step then ArmSide.latch against the command set before the step, which the
    torque's hold latches at t_k itself: the same plant to the bit."""
    from pydrake.systems.framework import BasicVector

    from scorbot_drake import load_scenario
    from scorbot_drake.wire.sides import ArmSide

    scenario = load_scenario("hardware")
    pipelined, held = ArmSide(scenario), ArmSide(scenario)
    rng = np.random.default_rng(3)
    for k in range(200):
        for a, b in zip(pipelined.status(), held.status()):
            assert np.array_equal(a, b), k
        tau = np.array([0.0, -4.0, -2.0, -0.3, 0.0]) + rng.normal(0.0, 0.5, 5)
        held._command.GetMutableData().set_value(BasicVector(tau))  # the hold latches it at t_k
        held.measured_torque = held._measure(tau)
        held.k += 1
        held.simulator.AdvanceTo(held.t)
        pipelined.step()
        pipelined.latch(tau)
    a, b = pipelined.log(), held.log()
    assert np.array_equal(a["plant_state"], b["plant_state"]) and np.array_equal(a["lambda"], b["lambda"])
    assert np.ptp(a["plant_state"][:, 1]) > 1e-4  # the torques moved the arm


def test_a_controller_that_skips_and_lags_is_counted_so_and_the_station_says_it_did_not_keep_up(tmp_path):
    """A station in real time at a tenth of the pace (10 ms of wall per period), 200 samples, and a
    controller that never answers the samples k = 3 (mod 10) and answers k = 7 (mod 10) only
    once status k + 1 came: 20 commands missing, 20 or more late, a completed run that did not
    keep up, said in one line."""
    url = "udpm://239.255.76.67:7731?ttl=0"
    peer = f"{sys.executable} {TESTS / 'lcm_peers.py'} patchy '{url}' 200"
    station = " ".join(SCORBOT) + (f" station --realtime --rate 0.1 --duration 0.2 --out {tmp_path}/station "
                                   f"--lcm '{url}' --no-report --set hardware.watchdog=0.5")
    r = in_private_network(f"{peer} > {tmp_path}/peer.json & P=$!; S=0; {station} || S=$?; wait $P || true; exit $S",
                           timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    m = json.loads((tmp_path / "station" / "metrics.json").read_text())
    link = m["link"]
    assert m["status"] == "completed" and link["samples_published"] == 200, m["reason"]
    assert link["commands_missing"] == 20  # never sent: no delay makes one come
    assert link["commands_late"] >= 20 and link["commands_on_time"] <= 160
    assert link["kept_up"] is False and link["within_one_period"] <= 0.8
    lines = [line for line in r.stderr.splitlines() if "did not keep up" in line]
    assert len(lines) == 1 and lines[0].startswith("scorbot-drake: station: the link did not keep up at x0.1: ")
