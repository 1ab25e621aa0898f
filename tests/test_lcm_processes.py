"""The wire interface across two processes over LCM's udpm multicast, inside a private network
namespace the test makes itself (`unshare -rn`: only its own loopback, `lo` up, the multicast
route on it), so that no packet leaves the machine.

Pinned: an arm and a controller in two processes exchange 300 samples in lockstep (each status
answered by its command, applied in order); a NaN command sent mid-run is refused in one line,
counted, and not applied, and the run goes on with the good command that follows.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

from scorbot_drake.runs.metrics import compute_metrics
from scorbot_drake.scenario.schema import load_scenario

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent


def in_private_network(script: str, timeout: float = 120, cwd=None) -> subprocess.CompletedProcess:
    """Runs a bash script in a new user and network namespace with lo up and 224.0.0.0/4 on it."""
    prelude = "set -e; ip link set lo up; ip route add 224.0.0.0/4 dev lo; "
    return subprocess.run(["unshare", "-rn", "bash", "-c", prelude + script], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, PYTHONPATH=str(REPO)), cwd=cwd)


def test_an_arm_and_a_controller_in_two_processes_exchange_samples_in_lockstep(tmp_path):
    url = "udpm://239.255.76.67:7711?ttl=0"  # a port of this test's own
    py, peers = sys.executable, TESTS / "lcm_peers.py"
    r = in_private_network(f"{py} {peers} controller '{url}' 300 > controller.json & "
                           f"{py} {peers} arm '{url}' 300; wait; cat controller.json >&2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    arm = json.loads(r.stdout.strip().splitlines()[-1])
    controller = json.loads(r.stderr.strip().splitlines()[-1])
    assert "stopped" not in arm, arm
    assert [u for u, _ in arm["applied"]] == [1000 * k for k in range(300)]  # every sample, in order, once
    assert [tau0 for _, tau0 in arm["applied"]][:3] == [-0.0, -0.01, -0.02]  # the controller's answer, applied
    assert arm["rejected"] == {"not finite": 1}
    assert arm["lines"] == ["not finite: joint_torque[1] (shoulder) is nan"]
    assert controller == {"answered": 300}
    print("round trip p50 / p99 / max [us]:", arm["rtt_us"])


SCORBOT = [sys.executable, "-m", "scorbot_drake"]


def _split_run(tmp_path, url, controller_cmd, duration, logger=False, watchdog=None):
    """A station (lockstep, the hardware scenario) and a controller command in a private network;
    with logger, lcm-logger records the wire to tmp_path/wire.lcm; watchdog:
    hardware.lockstep_watchdog (default the scenario's 1 s). The CompletedProcess."""
    import lcm

    station = " ".join(SCORBOT) + (f" station --out {tmp_path}/station --duration {duration} --lcm '{url}' --no-report"
                                   + (f" --set hardware.lockstep_watchdog={watchdog}" if watchdog else ""))
    script = ""
    if logger:
        script += f"{Path(lcm.LCM_BIN_DIR) / 'lcm-logger'} --lcm-url='{url}' -q {tmp_path}/wire.lcm & LOGGER=$!; sleep 0.3; "
    script += f"{controller_cmd} 2> {tmp_path}/controller.err & CONTROL=$!; STATION=0; {station} || STATION=$?; "
    script += "wait $CONTROL || true; "
    if logger:
        script += "kill -TERM $LOGGER; wait $LOGGER; "
    script += "exit $STATION"
    r = in_private_network(script, timeout=300)
    return r


def _in_process(scenario_name, controller, duration):
    from scorbot_drake.runs.simulate import collect_log, prepare
    from scorbot_drake.scenario.schema import load_scenario

    station, context, simulator = prepare(load_scenario(scenario_name), controller)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    return collect_log(station, context)


def _equal_to_in_process(folder, reference):
    import numpy as np

    log = dict(np.load(folder / "log.npz"))
    n = len(log["t"])
    assert n == len(reference["t"])
    assert np.array_equal(log["t"], reference["t"])
    for name in ("plant_state", "lambda"):  # the simulated arm's truth, under simulate's names
        assert np.max(np.abs(log[name] - reference[name])) < 1e-9, name
    assert np.ptp(reference["lambda"]) > 1.0  # the arm pressed: a run that did something
    return log


def test_a_lockstep_split_run_equals_the_in_process_run_and_its_lcm_log_imports_to_the_same_metrics(tmp_path):
    """The hardware scenario, neural, 300 periods in two processes: q and lambda equal the run of
    one process to 1e-9, and so do the headline figures (of the truth, as simulate's) and every
    log key the two share; lcm-logger's recording imports to a run folder whose figures are the
    station's measured ones and whose measured.* are the station's."""
    import numpy as np

    url = "udpm://239.255.76.67:7721?ttl=0"
    control = (" ".join(SCORBOT) + f" control --controller neural --duration 0.3 --lcm '{url}' --out {tmp_path}/control"
               " --no-report")
    r = _split_run(tmp_path, url, control, 0.3, logger=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    one = _in_process("hardware", "neural", 0.3)
    log = _equal_to_in_process(tmp_path / "station", one)
    station = json.loads((tmp_path / "station" / "metrics.json").read_text())
    assert station["status"] == "completed" and station["link"]["commands_on_time"] == 300
    simulated = compute_metrics(one, load_scenario("hardware"))
    for key in ("eps_s", "eps_lambda", "mean_T_over_lambda_sliding"):  # one meaning: simulate's
        assert abs(station[key] - simulated[key]) <= 1e-9 * max(1.0, abs(simulated[key])), key
    shared = [k for k in log if k in one and not k.startswith("meta.")]
    assert {"plant_state", "lambda", "F_E", "wrench_D_W", "reference.q_d"} <= set(shared)
    for key in shared:
        assert np.max(np.abs(log[key] - one[key])) < 1e-9, key
    assert station["link"]["commands_missing"] == 0 and station["link"]["commands_refused"] == {}
    out = tmp_path / "imported"
    imp = subprocess.run(SCORBOT + ["import-lcm", str(tmp_path / "wire.lcm"), "--out", str(out), "--no-report"],
                         capture_output=True, text=True, timeout=300, env=dict(os.environ, PYTHONPATH=str(REPO)))
    assert imp.returncode == 0, imp.stderr[-3000:]
    imported = json.loads((out / "metrics.json").read_text())
    assert imported["signals"] == "measured" and station["signals"] == "truth"
    for key in ("eps_s", "eps_lambda"):  # the recording's figures are the station's of the wire
        assert abs(imported[key] - station["measured"][key]) <= 1e-9 * max(1.0, abs(imported[key])), key
    a, b = dict(np.load(tmp_path / "station" / "log.npz")), dict(np.load(out / "log.npz"))
    assert "plant_state" not in b and "lambda" not in b  # a recording knows no truth
    assert np.max(np.abs(a["measured.t"] - b["measured.t"])) < 1e-12  # k T, and utime / 1e6
    for key in ("measured.q", "measured.qdot", "measured.lambda", "measured.command", "measured.tau"):
        assert np.array_equal(a[key], b[key]), key
    own = json.loads((tmp_path / "control" / "metrics.json").read_text())  # control --out: the run as received
    assert own["status"] == "completed" and own["signals"] == "measured" and own["checks"]["force"] > 1.0
    for key in ("eps_s", "eps_lambda", "mean_T_over_lambda_sliding"):
        assert abs(own[key] - imported[key]) <= 1e-9 * max(1.0, abs(imported[key])), key
    c = dict(np.load(tmp_path / "control" / "log.npz"))
    for key in ("measured.t", "measured.q", "measured.lambda", "measured.command", "measured.tau"):
        assert np.array_equal(c[key], b[key]), key


def test_a_plain_leafsystem_controller_in_lockstep_equals_its_in_process_run(tmp_path):
    url = "udpm://239.255.76.67:7722?ttl=0"
    spec = f"{REPO}/examples/pressing_controller.py:make"
    control = " ".join(SCORBOT) + f" control --controller {spec} --duration 0.2 --lcm '{url}'"
    r = _split_run(tmp_path, url, control, 0.2)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    from scorbot_drake.control.registry import make_controller
    from scorbot_drake.scenario.schema import load_scenario

    own = make_controller(load_scenario("hardware"), spec)
    _equal_to_in_process(tmp_path / "station", _in_process("hardware", own, 0.2))


def test_malformed_commands_are_refused_in_one_line_each_and_a_killed_controller_trips_the_watchdog(tmp_path):
    """A controller that sends a NaN, four torques, one over the drive's limit, the same command
    twice, an older one and one for a sample to come, then dies (SIGKILL) after 100 answers: each
    bad command refused in one line and never applied, the command sent twice taken once and
    counted as sent again; the lockstep watchdog (set to 20 ms from the status) stops the arm
    safe; the log is kept."""
    import numpy as np

    url = "udpm://239.255.76.67:7723?ttl=0"
    r = _split_run(tmp_path, url, f"{sys.executable} {TESTS / 'lcm_peers.py'} faulty '{url}' 100", 1.0, watchdog=0.02)
    assert r.returncode == 1, r.stdout[-2000:] + r.stderr[-3000:]
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    refused = [line for line in r.stderr.splitlines() if line.startswith("command refused:")]
    assert [line.split(": ")[1] for line in refused] == ["not finite", "joint count", "over the limit",
                                                        "stale utime", "future utime"], refused
    m = json.loads((tmp_path / "station" / "metrics.json").read_text())
    assert m["status"] == "failed" and m["reason"].startswith("watchdog: no valid command for 0.02")
    assert "zero torque and the brakes on" in m["reason"]
    assert m["stopped_at"] == 0.101  # the 100 answered periods and the step of sample 100 (its command never
    # came: the step ran on the torque held before, wire/sides.py), then the watchdog
    assert m["link"]["commands_refused"] == {"not finite": 1, "joint count": 1, "over the limit": 1,
                                             "stale utime": 1, "future utime": 1}
    assert m["link"]["commands_resent"] == 1  # the good command twice: taken once, counted, not refused
    assert "(hardware.lockstep_watchdog = 0.02 s)" in m["reason"]
    assert m["link"]["samples_published"] == 101 and m["link"]["commands_missing"] == 1  # sample 100 unanswered
    log = dict(np.load(tmp_path / "station" / "log.npz"))
    assert len(log["measured.t"]) == 100 and np.all(log["measured.command"] == 0.0)  # only the good (zero) ones
    assert log["t"][-1] == 0.101  # the arm's truth up to where it stopped
    assert log["t"][-1] >= 0.099


def test_a_second_controller_is_refused_and_a_station_that_goes_ends_the_controller_in_one_line(tmp_path):
    """A second controller's command mid-run: `control` refuses to run beside it (one line, exit 1)
    and tells the arm, which stops safe naming the controller's cause. Then a station that ends
    early: its end message ends `control` at once, with no line of failure."""
    url = "udpm://239.255.76.67:7724?ttl=0"
    control = " ".join(SCORBOT) + f" control --controller neural --duration 1 --lcm '{url}'"
    intruder = f"{sys.executable} {TESTS / 'lcm_peers.py'} intruder '{url}' 50"
    r = _split_run(tmp_path, url, f"{intruder} & {control}", 1.0)
    assert r.returncode == 1, r.stdout[-2000:] + r.stderr[-3000:]
    err = (tmp_path / "controller.err").read_text()
    assert "Traceback" not in err + r.stderr, err + r.stderr
    assert ("control stopped: another controller publishes on SCORBOT_COMMAND" in err or  # either side sees it first
            "control stopped: the station stopped at t = " in err and "(failed: second_controller): a second "
            "controller: two commands stamped 50000 us" in err), err
    m = json.loads((tmp_path / "station" / "metrics.json").read_text())
    assert m["status"] == "failed", m
    assert m["reason"].startswith("a second controller") or (m["reason"].startswith("the controller stopped at t = ")
                                                             and "(failed: second_controller): another controller "
                                                             "publishes on SCORBOT_COMMAND" in m["reason"]), m["reason"]
    assert 0.049 <= m["stopped_at"] <= 0.06

    url = "udpm://239.255.76.67:7725?ttl=0"
    control = " ".join(SCORBOT) + f" control --controller neural --duration 1 --lcm '{url}' --station-timeout 0.5"
    r = _split_run(tmp_path / "gone", url, control, 0.1) if (tmp_path / "gone").mkdir() is None else None
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]  # the station's own run completed
    err = (tmp_path / "gone" / "controller.err").read_text()
    assert err.strip() == "", err  # ended by the station's end message, not by its timeout
    assert "answered 101 samples" in r.stdout, r.stdout[-2000:]  # 0 to 100: the arm's last sample too
