"""The handshake before sample 0 and the end-of-run message (scorbot_drake/wire/handshake.py,
docs/hardware-interface.md).

Pinned, in one process: the hello's shared keys are those both sides read (a key only the
simulated arm reads, or only the controller, changes nothing), and a mismatch names each key
that differs with both values, the control period, the run's length (an arm may run fewer
periods than the controller, not more) and the protocol; a side hears the other's hello and end
message, passes over its own, answers a hello if it is the controller, and says once that it
could not check; the committed Python of the link's LCM types is lcm-gen's output. Across
processes in a private network: a mismatched control period is refused by both sides in one line
before sample 0; a driver without the handshake runs, `control` saying so in one line; when
either side stops (SIGTERM), the other ends by its end message naming the cause, not by a
watchdog; a station that vanishes (SIGKILL) still ends `control` by its timeout.
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import lcm
import numpy as np
import pytest
from test_lcm_processes import SCORBOT, TESTS, in_private_network

from scorbot_drake.scenario.schema import load_scenario, with_overrides
from scorbot_drake.wire.controller_loop import controller_loop
from scorbot_drake.wire.handshake import (
    HELLO_WAIT,
    Peer,
    end_line,
    end_message,
    fingerprint,
    hello_message,
    mismatch,
    say_end,
    shared_keys,
)
from scorbot_drake.wire.link import Link
from scorbot_drake.wire.messages import (
    Mismatch,
    PeerStopped,
    force_torque_message,
    status_message,
)

LCMTYPES = Path(__file__).resolve().parent.parent / "scorbot_drake" / "wire" / "lcmtypes"


def _hello(side, periods=300, *sets):
    return hello_message(with_overrides(load_scenario("hardware"), list(sets)), side, periods)


def test_the_fingerprint_covers_the_keys_both_sides_read_and_no_others():
    base = fingerprint(shared_keys(load_scenario("hardware")))
    for key in ("joint_friction.coulomb=[1, 1, 1, 1, 1]", "controller.neural.k_W=0.5", "hardware.watchdog=0.05",
                "tip.hunt_crossley_dissipation=20", "sensor.force_noise_std=0.5", "robot.mass_scale=1.1"):
        assert fingerprint(shared_keys(with_overrides(load_scenario("hardware"), [key]))) == base, key
    for key in ("task.laps=1", "task.path.radius=0.04", "table.top_z=0.01", "task.force_profile.force=12"):
        assert fingerprint(shared_keys(with_overrides(load_scenario("hardware"), [key]))) != base, key
    assert base.startswith("v1:") and len(base) == 3 + 16


def test_a_mismatch_names_each_key_that_differs_with_both_values():
    arm = _hello("arm")
    assert mismatch(arm, _hello("controller")) is None
    line = mismatch(arm, _hello("controller", 300, "task.laps=1", "task.path.radius=0.04"))
    assert "task.laps 1.0 (controller) against 2.0 (arm)" in line and "task.path.radius 0.04 (controller)" in line
    line = mismatch(_hello("controller"), _hello("arm", 300, "hardware.control_period=0.002"))
    assert line.startswith("hardware.control_period 0.002 s (arm) against 0.001 s (controller)"), line
    assert mismatch(_hello("arm", 200), _hello("controller", 300)) is None  # a shorter arm run: fine
    assert "the arm runs 300 periods, the controller answers 200" in mismatch(_hello("arm", 300),
                                                                             _hello("controller", 200))
    other = _hello("controller")
    other.protocol = 2
    assert mismatch(arm, other) == "the wire's protocol: 2 (controller) against 1 (arm)"
    with pytest.raises(ValueError, match="status 'done' is out of range"):
        end_message("arm", "done", "completed", "", 0)


def test_a_side_hears_the_others_hello_and_end_but_not_its_own_and_answers_a_hello_if_it_is_the_controller():
    lines = []
    with Link("memq://", "", reads=("hello", "end")) as link:
        controller = Peer(link, _hello("controller"), lines.append, answers=True)
        controller.hello()  # its own, back from the bus: passed over
        link.wait(0.0)
        assert controller.hear() is None and controller.theirs is None
        link.publish("hello", _hello("arm"))
        link.wait(0.0)
        assert controller.hear() is None and controller.theirs.side == "arm"
        link.wait(0.0)
        assert [m.side for m in map(type(controller.mine).decode, (d for _, d in link.inbox["hello"]))] == ["controller"]
        link.inbox["hello"].clear()
        say_end(link, end_message("arm", "failed", "watchdog", "watchdog: no valid command for 1.000 s", 2500))
        link.bus.publish(link.channels["end"], b"not an end message")
        link.wait(0.0)
        end = controller.hear()
        assert end_line(end) == "the station stopped at t = 0.003 s (failed: watchdog): watchdog: no valid command for 1.000 s"
        assert lines == ["end message refused: undecodable: not a scorbot.link_end_t (Decode error)"]
        link.publish("hello", _hello("arm", 300, "task.laps=1"))
        link.wait(0.0)
        with pytest.raises(Mismatch, match=r"the arm and this controller do not share their run: the scenario: "
                                           r"task.laps 1.0 \(arm\) against 2.0 \(controller\)"):
            controller.hear()
        arm = Peer(link, _hello("arm"), lines.append)
        arm.give_up()
        arm.give_up()
        assert lines[1:] == ["the controller did not say hello on SCORBOT_HELLO (one written from the arm's messages "
                             "alone?): the control period, the run's length and the scenario were not checked"]


class _Arm:
    """A controller's side whose answer to sample k makes the arm's next messages: sample k + 1,
    or at sample `end_at` the arm's end message (`end`: its status and cause)."""

    period = 0.001

    def __init__(self, link, end_at=None, end=("completed", "completed")):
        self.link, self.end_at, self.end, self.asked = link, end_at, end, []

    def sample(self, k):
        self.link.publish("force_torque", force_torque_message(k * 1e-3, np.zeros(6)))
        self.link.publish("status", status_message(k * 1e-3, [0.0, -0.06, -0.97, -0.54, 0.0], np.zeros(5),
                                                   np.zeros(5), np.zeros(5)))

    def answer(self, k, state, wrench):
        self.asked.append((k, time.perf_counter()))
        if k == self.end_at:
            say_end(self.link, end_message("arm", *self.end, "watchdog: no valid command", k * 1000))
        else:
            self.sample(k + 1)
        return np.zeros(5)


def test_the_controller_waits_for_the_arms_hello_before_sample_0_and_ends_by_its_end_message():
    lines = []
    with Link("memq://", "", reads=("status", "force_torque", "command", "hello", "end")) as link:
        arm = _Arm(link, end_at=4)
        peer = Peer(link, _hello("controller", 10), lines.append, answers=True)
        arm.sample(0)  # no hello: a driver without the handshake
        start = time.perf_counter()
        assert controller_loop(arm, link, 10, station_timeout=0.5, say=lines.append, peer=peer) == 5
    assert [k for k, _ in arm.asked] == [0, 1, 2, 3, 4]  # ended by the arm's end message, not by sample 9
    assert arm.asked[0][1] - start >= HELLO_WAIT  # sample 0 waited for a hello that might come
    assert lines == ["the arm did not say hello on SCORBOT_HELLO (one written from the arm's messages alone?): the "
                     "control period, the run's length and the scenario were not checked"]
    lines.clear()
    with Link("memq://", "", reads=("status", "force_torque", "command", "hello", "end")) as link:
        arm = _Arm(link, end_at=2, end=("failed", "watchdog"))
        peer = Peer(link, _hello("controller", 10), lines.append, answers=True)
        link.publish("hello", _hello("arm", 10))
        arm.sample(0)
        start = time.perf_counter()
        with pytest.raises(PeerStopped, match=r"^the station stopped at t = 0.002 s \(failed: watchdog\): watchdog: "
                                              r"no valid command$"):
            controller_loop(arm, link, 10, station_timeout=0.5, say=lines.append, peer=peer)
    assert arm.asked[0][1] - start < HELLO_WAIT and lines == []  # the hello came: checked, no wait


def test_the_committed_python_of_the_links_lcm_types_is_what_lcm_gen_makes_of_their_definition(tmp_path):
    r = subprocess.run([str(Path(lcm.LCM_BIN_DIR) / "lcm-gen"), "-p", "--ppath", str(tmp_path),
                        str(LCMTYPES / "scorbot_link.lcm")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr

    def text(path):
        return [line for line in path.read_text().splitlines() if not line.startswith("lcm-gen ")]

    made = sorted(p.name for p in (tmp_path / "scorbot").glob("*.py"))
    assert made == sorted(p.name for p in (LCMTYPES / "scorbot").glob("*.py")) == ["__init__.py", "link_end_t.py",
                                                                                   "link_hello_t.py"]
    for name in made:
        assert text(tmp_path / "scorbot" / name) == text(LCMTYPES / "scorbot" / name), f"run `make lcmtypes`: {name}"


def _pair(tmp_path, port, control_args="", station_args="", duration=0.3, then=""):
    """`control` and a lockstep `station` in a private network; `then`: shell run once both have
    started (C and S are their pids). (station's metrics.json or None, control's stderr, the
    CompletedProcess, whose code is the station's)."""
    url = f"udpm://239.255.76.67:{port}?ttl=0"
    control = " ".join(SCORBOT) + f" control --controller neural --duration {duration} --lcm '{url}' {control_args}"
    station = " ".join(SCORBOT) + (f" station --out {tmp_path}/station --duration {duration} --lcm '{url}' "
                                   f"--no-report {station_args}")
    r = in_private_network(f"T={tmp_path}; {control} > $T/control.out 2> $T/control.err & C=$!; "
                           f"{station} > $T/station.out 2> $T/station.err & S=$!; {then} "
                           "wait $S && SR=0 || SR=$?; wait $C && CR=0 || CR=$?; echo $CR > $T/control.rc; exit $SR",
                           timeout=300)
    metrics = tmp_path / "station" / "metrics.json"
    return json.loads(metrics.read_text()) if metrics.exists() else None, (tmp_path / "control.err").read_text(), r


UNDER_WAY = "while [ ! -s $T/station.out ]; do sleep 0.05; done; sleep 1.5;"
"""Shell: until the station has said that it waits, then 1.5 s (the run under way)."""


def test_a_mismatched_control_period_is_refused_by_both_sides_in_one_line_before_sample_0(tmp_path):
    m, err, r = _pair(tmp_path, 7761, control_args="--set hardware.control_period=0.002")
    assert r.returncode == 1 and (tmp_path / "control.rc").read_text().strip() == "1", r.stderr[-2000:]
    assert m is None and not (tmp_path / "station").exists()  # the run never started: no folder
    station_err = (tmp_path / "station.err").read_text().strip().splitlines()
    assert len(station_err) == 1 and station_err[0].startswith("scorbot-drake: station stopped: the controller and "
                                                               "this arm do not share their run: "), station_err
    assert "hardware.control_period 0.002 s (controller) against 0.001 s (arm)" in station_err[0]
    assert station_err[0].endswith("the run never started: nothing recorded"), station_err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("scorbot-drake: control stopped: the arm and this controller do not "
                                                   "share their run: hardware.control_period 0.001 s (arm) against "
                                                   "0.002 s (controller)"), err


def test_a_driver_without_the_handshake_runs_and_control_says_in_one_line_that_it_could_not_check(tmp_path):
    url = "udpm://239.255.76.67:7762?ttl=0"
    control = (" ".join(SCORBOT) + f" control --controller neural --duration 0.05 --lcm '{url}'"
               " --set checks.start_tolerance=10")  # the peer's arm stands where it likes
    arm = f"{sys.executable} {TESTS / 'lcm_peers.py'} arm '{url}' 50"
    r = in_private_network(f"{control} 2> {tmp_path}/control.err & C=$!; {arm} > {tmp_path}/arm.json; wait $C",
                           timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert len(json.loads((tmp_path / "arm.json").read_text())["applied"]) == 50
    assert (tmp_path / "control.err").read_text().strip().splitlines() == [
        "the arm did not say hello on SCORBOT_HELLO (one written from the arm's messages alone?): the control period, "
        "the run's length and the scenario were not checked"]


def test_a_controller_that_stops_tells_the_arm_which_names_its_cause_not_the_watchdog(tmp_path):
    m, err, r = _pair(tmp_path, 7763, duration=5, station_args="--set hardware.lockstep_watchdog=30",
                      then=f"{UNDER_WAY} kill -TERM $C;")
    assert r.returncode == 1 and m["status"] == "failed", (m, r.stderr[-2000:])
    assert m["reason"].startswith("the controller stopped at t = ") and \
        "(interrupted): interrupted by SIGTERM; the drive stopped with zero torque and the brakes on" in m["reason"], m
    assert m["wall_time"] < 20  # not the 30 s watchdog
    assert (tmp_path / "control.rc").read_text().strip() == "130"


def test_a_station_that_stops_ends_control_naming_its_cause_and_one_that_vanishes_by_its_timeout(tmp_path):
    (tmp_path / "term").mkdir()
    m, err, r = _pair(tmp_path / "term", 7764, duration=5, then=f"{UNDER_WAY} kill -TERM $S;",
                      control_args=f"--station-timeout 30 --out {tmp_path}/term/control --no-report")
    assert m["status"] == "interrupted", m
    assert err.strip().startswith("scorbot-drake: control stopped: the station stopped at t = ") and \
        err.strip().endswith("(interrupted): interrupted by SIGTERM"), err
    assert (tmp_path / "term" / "control.rc").read_text().strip() == "1"
    own = json.loads((tmp_path / "term" / "control" / "metrics.json").read_text())  # control --out kept its record
    assert own["status"] == "failed" and own["reason"].startswith("the station stopped at t = "), own
    assert abs(own["stopped_at"] - m["stopped_at"]) <= 0.002 and own["eps_s"] > 0
    (tmp_path / "kill").mkdir()
    m, err, r = _pair(tmp_path / "kill", 7765, duration=5, control_args="--station-timeout 0.5",
                      then=f"{UNDER_WAY} kill -KILL $S;")
    assert m is None  # killed: no folder, and no end message
    assert err.strip().startswith("scorbot-drake: control stopped: the station stopped: no status on SCORBOT_STATUS "
                                  "for 0.5 s after sample"), err


def _arm_waiting(link, lines):
    from scorbot_drake.wire.arm_loop import ArmStats, StationClock, _Waiting
    from scorbot_drake.wire.link import Recent
    from scorbot_drake.wire.messages import CommandGate

    stats = ArmStats()
    peer = Peer(link, _hello("arm", 10), lines.append)
    return _Waiting(link, CommandGate(np.full(5, 50.0)), Recent(), stats, lines.append, 1.0,
                    StationClock(0.25, stats.pauses), peer=peer), peer


def test_the_arm_checks_the_controllers_hello_before_its_first_command_and_stops_on_its_end_message():
    from scorbot_drake.wire.messages import command_message

    lines = []
    with Link("memq://", "", reads=("command", "hello", "end")) as link:
        wait, peer = _arm_waiting(link, lines)
        link.publish("command", command_message(0, np.full(5, 1.0)))  # a controller without the handshake
        tau, _ = wait.command(0, None, resend=lambda: None)
        start = time.perf_counter()
        wait.hello_heard()
        assert time.perf_counter() - start >= HELLO_WAIT and np.array_equal(tau, np.full(5, 1.0))
        assert lines == ["the controller did not say hello on SCORBOT_HELLO (one written from the arm's messages "
                         "alone?): the control period, the run's length and the scenario were not checked"]
        lines.clear()
        wait, peer = _arm_waiting(link, lines)
        link.publish("hello", _hello("controller", 10, "hardware.control_period=0.002"))
        link.publish("command", command_message(0, np.full(5, 1.0)))
        with pytest.raises(Mismatch, match=r"hardware.control_period 0.002 s \(controller\) against 0.001 s \(arm\)"):
            wait.command(0, None, resend=lambda: None)
        assert wait.gate.last_utime is None  # its command was never taken
        link.inbox["command"].clear()
        wait, peer = _arm_waiting(link, lines)
        link.publish("hello", _hello("controller", 10))
        link.publish("command", command_message(0, np.full(5, 1.0)))
        wait.command(0, None, resend=lambda: None)
        start = time.perf_counter()
        wait.hello_heard()
        assert time.perf_counter() - start < HELLO_WAIT and peer.theirs.side == "controller" and lines == []
        say_end(link, end_message("controller", "failed", "error", "ValueError: a NaN (raised in mine.py, line 3)", 0))
        with pytest.raises(PeerStopped, match=r"^the controller stopped at t = 0.000 s \(failed: error\): ValueError"):
            wait.command(1000, 0.0, resend=lambda: None)


class _Restarting(_Arm):
    """After sample 3 the arm's driver starts again: status 0, then 1 (or a new hello, then 0)."""

    def __init__(self, link, by_hello=False):
        super().__init__(link)
        self.by_hello = by_hello

    def answer(self, k, state, wrench):
        self.asked.append((k, time.perf_counter()))
        if k == 3:
            if self.by_hello:
                hello = _hello("arm", 10)
                hello.utime += 1  # made anew
                self.link.publish("hello", hello)
                self.sample(0)
            else:
                self.sample(0)
                self.sample(1)
        else:
            self.sample(k + 1)
        return np.zeros(5)


@pytest.mark.parametrize("by_hello", [False, True])
def test_a_driver_that_restarts_mid_run_ends_the_run_naming_it(by_hello):
    from scorbot_drake.wire.messages import DriverRestart

    lines = []
    with Link("memq://", "", reads=("status", "force_torque", "command", "hello", "end")) as link:
        arm = _Restarting(link, by_hello)
        peer = Peer(link, _hello("controller", 10), lines.append, answers=True)
        link.publish("hello", _hello("arm", 10))
        arm.sample(0)
        with pytest.raises(DriverRestart, match=r"^the arm's driver restarted( \(a new hello after sample 3\)|: utime 0, "
                                                r"then 1000 us, after sample 3); this run ends"):
            controller_loop(arm, link, 10, station_timeout=0.5, say=lines.append, peer=peer)
    assert [k for k, _ in arm.asked] == [0, 1, 2, 3]


def test_a_real_time_station_runs_with_a_controller_that_does_not_say_hello(tmp_path):
    """The arm waits 0.25 s for a hello that does not come, says so in one line, and the run
    completes in real time (the wait is not counted as the controller's silence)."""
    url = "udpm://239.255.76.67:7766?ttl=0"
    controller = f"{sys.executable} {TESTS / 'lcm_peers.py'} controller '{url}' 100000"
    station = " ".join(SCORBOT) + (f" station --realtime --rate 0.5 --duration 0.2 --lcm '{url}' --out {tmp_path}/station "
                                   "--no-report")
    r = in_private_network(f"{controller} > /dev/null & C=$!; S=0; {station} 2> {tmp_path}/station.err || S=$?; "
                           "kill $C; exit $S", timeout=300)
    m = json.loads((tmp_path / "station" / "metrics.json").read_text())
    assert r.returncode == 0 and m["status"] == "completed", (m.get("reason"), r.stderr[-2000:])
    err = (tmp_path / "station.err").read_text()
    assert "the controller did not say hello on SCORBOT_HELLO" in err, err
