"""Nothing lost on any stop, no silent garbage runs, sweeps that survive lost workers.

Pinned: SIGTERM and SIGHUP stop `scorbot-drake simulate` as Ctrl-C does (log and metrics
written, status interrupted, the signal named); a SIGKILL leaves the log up to its last 1 s
checkpoint, which `plot` and `report` read; a run whose contact bounces (a 10 ms plant step) or
whose tool stays off the surface ends "failed" naming the time and the key; gains the plant step
cannot hold are refused before the run naming the joint and the limit; a sweep whose process is
killed resumes with every row once, and one whose Dask worker is killed completes with every row
once.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.runs.checkpoint import check_loop_stability
from scorbot_drake.runs.run_folder import load_run
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario

ENV = dict(os.environ, MPLBACKEND="Agg")


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "scorbot_drake.cli", *args], env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, **kw)


def _wait_for(predicate, timeout=240.0):
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise TimeoutError
        time.sleep(0.2)


def _checkpoints(out: Path) -> int:
    return len(list((out / "checkpoint").glob("log-*.npz")))


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_stop_signal_writes_the_log_and_names_itself(tmp_path, sig):
    out = tmp_path / "run"
    p = _cli("simulate", "--scenario", "paper", "--out", str(out), "--quiet", "--no-report")
    _wait_for(lambda: _checkpoints(out) >= 1)
    p.send_signal(sig)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 1, stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "interrupted" and sig.name in m["reason"]
    log = load_run(out)
    assert log["t"][-1] == pytest.approx(m["stopped_at"], abs=2e-3) and 1.0 <= m["stopped_at"] < 21.0
    assert not (out / "checkpoint").exists()  # the whole log is in log.npz
    assert "eps_s" in m


def test_a_killed_run_leaves_its_log_to_the_last_checkpoint_and_plot_and_report_read_it(tmp_path):
    out = tmp_path / "run"
    p = _cli("simulate", "--scenario", "paper", "--out", str(out), "--quiet", "--no-report")
    _wait_for(lambda: _checkpoints(out) >= 2)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait(timeout=60)
    assert not (out / "log.npz").exists()
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "running" and m["stopped_at"] >= 2.0 - 1e-9
    log = load_run(out)
    n = len(log["t"])
    assert log["t"][-1] == pytest.approx(m["stopped_at"], abs=1.5e-3)
    assert log["plant_state"].shape == (n, 10) and log["reference.q_d"].shape == (n, 5)
    for args in (["plot", str(out)], ["report", str(out)]):
        r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", *args], env=ENV, capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
    assert (out / "fig5_force.png").is_file() and (out / "report.html").stat().st_size > 1e6


def test_a_bouncing_contact_ends_the_run_failed_naming_the_force():
    s = load_scenario("paper")
    s.plant.time_step = s.simulator.max_step_size = 0.01  # the contact bounces at this step
    m = simulate(s, duration=4.0)
    assert m["status"] == "failed"
    assert "checks.max_force = 100 N" in m["reason"] and "at t = " in m["reason"]
    assert m["stopped_at"] < 4.0


def test_a_diverging_learning_law_ends_the_run_failed():
    """adaptive_force ten times above its stable range (docs/adaptive.md): warned before the run;
    its force error grows over the laps to tens of newtons, and the run stops there as failed,
    naming the limit it passed first, rather than completing."""
    s = load_scenario("paper")
    s.controller.adaptive_force.k_lambda = 3.0
    with pytest.warns(UserWarning, match="controller.adaptive_force.k_lambda = 3 is above 0.3"):
        m = simulate(s, controller="adaptive_force")
    assert m["status"] == "failed" and m["stopped_at"] < 16.0
    assert "checks.max_force_error = 30 N" in m["reason"], m["reason"]
    assert m["eps_lambda"] > 5.0  # what it had learned by then: a lap of tens of newtons


def test_a_tool_off_the_surface_too_long_ends_the_run_failed():
    s = load_scenario("fault_push")  # off the table for 0.197 s
    s.checks.max_contact_loss = 0.1
    m = simulate(s, duration=2.6)
    assert m["status"] == "failed" and "left the surface at t = 2.0" in m["reason"], m["reason"]
    s.checks.max_contact_loss = 0.5  # the default rides through it
    assert simulate(s, duration=2.6)["status"] == "completed"


def test_gains_the_plant_step_cannot_hold_are_refused_before_the_run():
    s = load_scenario("tuned")
    s.plant.time_step = s.simulator.max_step_size = 0.01
    with pytest.raises(ScenarioError, match=r"controller\.K_D\[3\] = 10 cannot be stable at plant\.time_step = "
                                            r"0\.01 s: joint 'wrist_pitch' .* needs K_D < 2 I / h = 7\.5"):
        check_loop_stability(s)
    check_loop_stability(load_scenario("tuned"))  # the 1 ms step holds it
    r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", "simulate", "--scenario", "tuned", "--duration",
                        "0.1"], env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


SWEEP = ["sweep", "--scenario", "paper", "--samples", "3", "--vary", "table.mu=0.15:0.25", "--duration", "0.5",
         "--controllers", "neural", "pd", "--workers", "2", "--quiet"]


def test_a_killed_sweep_resumes_with_every_row_exactly_once(tmp_path):
    out = tmp_path / "sweep"
    p = _cli(*SWEEP, "--out", str(out))
    _wait_for(lambda: (out / "rows.csv").exists() and len(_rows(out / "rows.csv")) >= 2)
    os.killpg(p.pid, signal.SIGKILL)  # the sweep and its workers
    p.wait(timeout=60)
    before = len(_rows(out / "rows.csv"))
    assert 2 <= before < 6
    r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", *SWEEP, "--out", str(out)], env=ENV,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = _rows(out / "rows.csv")
    keys = [(r["sample"], r["controller"]) for r in rows]
    assert sorted(keys) == sorted({(str(i), c) for i in range(3) for c in ("neural", "pd")})  # each once
    assert all(r["status"] == "completed" for r in rows)


def test_a_sweep_whose_dask_worker_is_killed_completes_with_every_row_once(tmp_path):
    from distributed import Client, LocalCluster

    from scorbot_drake.runs.sweep import sweep

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        out = tmp_path / "sweep"
        result = {}

        def run():
            result["summary"] = sweep("paper", ["table.mu=0.15:0.25"], samples=5, out_dir=out, controllers=["pd"],
                                      duration=1.2, address=cluster.scheduler_address)

        thread = threading.Thread(target=run)
        thread.start()
        with Client(cluster.scheduler_address) as client:
            _wait_for(lambda: (out / "rows.csv").exists() and len(_rows(out / "rows.csv")) >= 1)
            pids = client.run(os.getpid)
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)
        thread.join(timeout=600)
        assert not thread.is_alive()
    rows = _rows(out / "rows.csv")
    assert sorted(int(r["sample"]) for r in rows) == list(range(5))  # none lost, none doubled
    assert all(r["status"] == "completed" for r in rows)
    assert result["summary"]["controllers"]["pd"]["completed"] == 5
