"""The speed benchmark runs from a fresh process and writes figures that make sense (it is
timed on a real machine by `make bench`; here only shortened, so that it never rots)."""

import ast
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def test_speed_benchmark_short_run_writes_its_table(tmp_path):
    out = tmp_path / "results.json"
    r = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "speed.py"), "--duration", "0.3", "--repeats", "1", "--out", str(out)],
        cwd=REPO, capture_output=True, text=True, timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())
    cases = res["cases"]
    assert set(cases) == {"floor", "station", "neural", "neural_log10ms", "adaptive", "cli"}
    assert cases["cli"]["wall_time"] > 0.3  # the process's start-up and the run
    for name, c in cases.items():
        assert c["wall_time"] > 0 and c["us_per_step"] > 0 and 50 < c["peak_rss_mb"] < 1024, (name, c)
    assert cases["neural"]["ratio_to_floor"] > 1.0 and cases["adaptive"]["ratio_to_floor"] > 1.0  # a controller costs
    assert cases["floor"]["derivative_evaluations"] == 0  # no continuous state without a controller
    # The replay reproduces the neural run it was recorded from (same torques, same plant).
    assert cases["floor"]["replay_q_deviation_at_end"] < 1e-3
    # One plant step = one evaluation of the controller's inputs-only work, one derivative
    # evaluation (explicit Euler, at the weights before the step), one evaluation of the law at
    # the weights after it (the packed diagnostics output), whose first slice the plant reads
    # through a C++ Demultiplexer: the controller's own actuation port is never called.
    for name in ("neural", "neural_log10ms", "adaptive"):
        cb = cases[name]["callbacks"]
        assert cb["signals"]["calls_per_step"] == pytest.approx(1.0, abs=0.01), cb  # +-1 at the window's ends
        assert cb["step"]["calls_per_step"] == pytest.approx(1.0, abs=0.01), cb  # +-1 at the window's ends
        # A difference of two noisy timings (it can come out negative in a 0.3 s run): reported.
        assert math.isfinite(cases[name]["controller_share_us_per_step"])
        assert cb["derivatives"]["calls_per_step"] == pytest.approx(1.0, abs=0.01), cb  # +-1 at the window's ends
        assert "actuation" not in cb, cb
        assert cases[name]["derivative_evaluations"] == 300
    assert cases["neural"]["log_mb"] > 0
    assert "floor" in r.stdout and "x real time" in r.stdout


def test_cache_pressure_benchmark_short_run(tmp_path):
    out = tmp_path / "cache.json"
    r = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "cache_pressure.py"), "--duration", "0.2", "--repeats", "1",
         "--megabytes", "0", "2", "--out", str(out)],
        cwd=REPO, capture_output=True, text=True, timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    rows = json.loads(out.read_text())["rows"]
    assert [row["megabytes"] for row in rows] == [0, 2]
    assert rows[0]["reading_us_per_step"] == 0.0 < rows[1]["reading_us_per_step"]
    assert all(0 < row["plant_us_per_step"] < row["us_per_step"] + 1e-9 for row in rows)


def test_loop_breakdown_short_run(tmp_path):
    out = tmp_path / "breakdown.json"
    r = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "loop_breakdown.py"), "--duration", "0.2", "--out", str(out)],
        cwd=REPO, capture_output=True, text=True, timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())
    pieces = {row["piece"]: row for row in res["pieces"]}
    # Every piece of the controller's signals runs once per plant step, and is timed both ways.
    for row in pieces.values():
        assert row["calls_per_step"] == pytest.approx(1.0, abs=0.01), row  # +-1 call at the window's ends
        assert row["us_in_loop"] > 0 and row["us_at_rest"] > 0, row
    assert res["callbacks"]["signals"]["calls_per_step"] == pytest.approx(1.0, abs=0.01)


def test_ablation_and_build_up_short_runs(tmp_path):
    """The two accountings of a step run and write their tables; the build-up's increments add
    up, within its one repetition, to the closed loop's whole cost."""
    out = tmp_path / "results.json"
    for script, extra in (("ablation.py", ["--cases", "floor", "full", "no_sensor", "core"]), ("build_up.py", [])):
        r = subprocess.run([sys.executable, str(REPO / "benchmarks" / script), "--duration", "0.2", "--repeats", "1",
                            "--out", str(out), *extra], cwd=REPO, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())
    cases = res["ablation"]["neural"]["cases"]
    assert set(cases) == {"floor", "full", "no_sensor", "core"}
    assert all(c["us_per_step"] > 0 for c in cases.values())
    # The neural loop costs about 3x the plant alone (docs/performance.md): far above any noise.
    assert cases["full"]["us_per_step"] > 1.3 * cases["floor"]["us_per_step"]
    stages = res["build_up"]["neural"]["stages"]
    assert list(stages) == ["floor", "+friction", "+sensor", "+reference", "+controller", "+log"]
    assert stages["+controller"]["us_per_step"] > 1.3 * stages["floor"]["us_per_step"]


def test_start_to_exit_short_run(tmp_path):
    """The start-to-exit benchmark times the command line with and without its report and
    writes, per repetition, the whole process's time, the loop's own and their difference."""
    out = tmp_path / "results.json"
    r = subprocess.run([sys.executable, str(REPO / "benchmarks" / "start_to_exit.py"), "--duration", "0.2",
                        "--repeats", "1", "--out", str(out)], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())["start_to_exit"]["paper"]
    for case in ("with_report", "no_report"):
        (run,) = res[case]["runs"]
        assert 0 < run["loop"] < run["start_to_exit"]
    assert "median besides the loop" in r.stdout


def test_interleaved_short_run(tmp_path):
    """The cases side by side: each ratio is its own total over the floor's, in one process, and
    the minimal Python controller (alone and in the project's loop) and the closed loop cost
    more than the floor."""
    out = tmp_path / "interleaved.json"
    r = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "interleaved.py"), "--duration", "0.3", "--chunk", "0.1",
         "--repeats", "1", "--cases", "floor", "python", "python_loop", "neural", "--out", str(out)],
        cwd=REPO, capture_output=True, text=True, timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    cases = json.loads(out.read_text())["interleaved"]["paper"]["cases"]
    assert set(cases) == {"floor", "python", "python_loop", "neural"}
    for name in ("python", "python_loop", "neural"):
        assert cases[name]["ratio_to_floor"] > 1.0 and cases[name]["us_per_step"] > 0, (name, cases[name])
    assert "target: neural ratio_to_floor" in r.stdout


def test_ablation_replays_stand_in_exactly_for_what_they_replace():
    """Each piece the ablation takes out is replaced by a C++ replay of what it gave, the
    controller's inputs held as in the loop (sampled at the plant step, the next sample over each
    step): the closed loop then runs the same trajectory to the last bit. A replay shifted by a
    step, or read at the context's time, would not (nor cost what the piece cost)."""
    import numpy as np

    sys.path.insert(0, str(REPO / "benchmarks"))
    import ablation

    from scorbot_drake import load_scenario

    s = load_scenario("paper")
    log = ablation.record(s, "neural", 0.3)
    q_end = log["plant_state"][-1][:5]
    for case in ("no_sensor", "no_reference", "no_port:plant_state", "no_port:sensor_reading", "core"):
        diagram, world, controller, holds = ablation.build(s, "neural", log, ablation.CASES[case])
        simulator, start = ablation.simulator_of(s, diagram, world, controller, holds)
        simulator.get_mutable_context().SetTimeStateAndParametersFrom(start)
        simulator.AdvanceTo(0.3)
        q = world.plant.GetPositions(world.plant.GetMyContextFromRoot(simulator.get_context()), world.model)
        assert np.array_equal(q, q_end), (case, q - q_end)
        assert np.ptp(log["controller.actuation"], axis=0).max() > 0.5  # a real run: the torques vary


def test_benchmarks_import_one_another_without_a_circle():
    """The benchmarks share benchmarks/_harness.py, which imports none of them: among
    benchmarks/*.py (imports inside functions counted) the imports form no circle."""
    scripts = {p.stem: p for p in (REPO / "benchmarks").glob("*.py")}
    graph = {}
    for name, path in scripts.items():
        tree = ast.parse(path.read_text())
        used = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
        used |= {node.module.split(".")[0] for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module}
        graph[name] = (used & set(scripts)) - {name}
    assert graph["_harness"] == set()
    done, on_path = set(), []

    def visit(name):
        assert name not in on_path, " -> ".join(on_path[on_path.index(name):] + [name])
        if name not in done:
            on_path.append(name)
            for other in sorted(graph[name]):
                visit(other)
            on_path.pop()
            done.add(name)

    for name in sorted(graph):
        visit(name)


def test_cold_cache_short_run(tmp_path):
    """A fresh install (a wheel into a folder of its own, no numba cache) runs two simulations and
    a comparison at once, each compiling and caching the kernels as it goes: none crashes, and the
    cache is written (benchmarks/cold_cache.py; 20 tries by hand: docs/robustness.md)."""
    out = tmp_path / "cold.json"
    r = subprocess.run([sys.executable, str(REPO / "benchmarks" / "cold_cache.py"), "--tries", "1", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    res = json.loads(out.read_text())
    assert res["crashed"] == [] and res["failed"] == []
    (row,) = res["tries"]
    assert row["cache_files"] > 10 and set(row["processes"]) == {"simulate_a", "simulate_b", "compare"}


def test_split_realtime_short_run(tmp_path):
    """benchmarks/split_realtime.py on 0.1 s: a lockstep pair completes with every command
    answered; a real-time pair (a quarter of real time) completes (a pause of the machine moves
    the arm's clock on instead of tripping its watchdog), measures its round trip and says
    whether it kept up."""
    out = tmp_path / "split.json"
    r = subprocess.run([sys.executable, str(REPO / "benchmarks" / "split_realtime.py"), "--duration", "0.1",
                        "--controllers", "neural", "--rates", "0.25", "--out", str(out)],
                       cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    lockstep, realtime = json.loads(out.read_text())["rows"]
    assert lockstep["rate"] is None and realtime["rate"] == 0.25
    assert lockstep["status"] == "completed", lockstep["reason"]
    assert lockstep["commands_on_time"] == 100 and lockstep["commands_missing"] == 0
    assert realtime["status"] == "completed", realtime["reason"]
    assert realtime["samples_published"] == 100 and realtime["round_trip_p50_ms"] > 0  # measured, not left out
    assert realtime["kept_up"] in (True, False) and lockstep["kept_up"] is None
    assert realtime["eps_s_vs_lockstep"] is not None
