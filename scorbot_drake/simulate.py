"""A closed-loop run: build, simulate headless, log at the plant step, write the results.

`simulate(scenario, controller="neural", out_dir=None)` runs the task and returns the metrics
(scorbot_drake/metrics.py). With out_dir it writes out_dir/log.npz (every logged signal, named
as the diagram's exported ports, plus t) and out_dir/metrics.json. A run that fails (a solver
failure, a non-finite signal) or is interrupted (Ctrl-C) still writes the log it had, and its
metrics say where it stopped and why (status, stopped_at, reason).
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from .checkpoint import Checkpointer, RunChecks, atomic_savez, atomic_write_text, check_loop_stability
from .diagram import Station, build_diagram
from .faults import scheduled_changes
from .world import contact_mu, scale_arm_masses
from .metrics import compute_metrics
from .reference import TaskReference, initial_state, reference_duration, validate_reference
from .scenario import Scenario, ScenarioError, dump_scenario, load_scenario


def _progress(t: float, t_end: float, wall: float, stream) -> None:
    frac = min(t / t_end, 1.0) if t_end > 0 else 1.0
    bar = "#" * int(30 * frac)
    rate = t / wall if wall > 0 else 0.0
    stream.write(f"\r  [{bar:<30s}] {t:6.2f}/{t_end:.2f} s  {rate:5.2f}x real time")
    stream.flush()


def check_out_dir(out_dir: Path) -> None:
    """Makes out_dir and checks it can be written, before any run; a ScenarioError if not."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise ScenarioError(f"output folder '{out_dir}' cannot be written: {e.strerror or e}") from None


def collect_log(station: Station, context, t_stop: float | None = None, start: int = 0) -> dict:
    """The loggers' data as arrays: t (n,) and one (n, size) array per signal (from sample
    `start` on)."""
    out = {}
    t = None
    for name, logger in station.loggers.items():
        log = logger.FindLog(context)
        if t is None:
            t = log.sample_times()[start:].copy()
            out["t"] = t
        data = log.data()[:, start:].T
        if name in station.packed:  # split a packed logger back into its signals
            start = 0
            for signal_name, size in station.packed[name]:
                out[signal_name] = data[:, start : start + size].copy()
                start += size
        else:
            out[name] = data.copy()
    return out


def prepare(scenario: Scenario, controller="neural") -> tuple[Station, object, Simulator]:
    """Builds the closed loop with logging, sets the initial state, returns a simulator."""
    reference = TaskReference(scenario)  # sampled once: validated, then tabled by the source
    validate_reference(scenario, reference=reference)
    check_loop_stability(scenario, reference)
    station = build_diagram(scenario, controller=controller, log=True, reference=reference)
    diagram, plant = station.diagram, station.plant
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    q0, v0 = initial_state(scenario, reference)
    pc = plant.GetMyMutableContextFromRoot(context)
    if scenario.robot.mass_scale != 1.0:
        scale_arm_masses(plant, station.world.model, pc, scenario.robot.mass_scale)
    plant.SetPositions(pc, q0)
    plant.SetVelocities(pc, v0)
    station.controller.SetInitialState(station.controller.GetMyMutableContextFromRoot(context))
    return station, context, simulator


STOP_SIGNALS = {signal.SIGINT: "the user (Ctrl-C)", signal.SIGTERM: "SIGTERM", signal.SIGHUP: "SIGHUP"}
"""The signals that stop a run as Ctrl-C does: the log and metrics are written, status interrupted."""


def simulate(
    scenario: Scenario | str,
    controller="neural",
    out_dir: str | Path | None = None,
    duration: float | None = None,
    progress: bool = False,
    chunk: float = 0.1,
    checkpoint_period: float = 1.0,
) -> dict:
    """Runs the task (or its first `duration` seconds) and returns the metrics.

    With out_dir, the log is checkpointed there every `checkpoint_period` of simulated time
    (scorbot_drake/checkpoint.py), so a run that is killed leaves its log up to the last
    checkpoint; SIGINT, SIGTERM and SIGHUP stop it with its log and metrics written and status
    "interrupted" naming the signal; a run that goes wrong (checks.*) stops with status "failed"."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    t_end = reference_duration(TaskReference.timed(scenario)) if duration is None else float(duration)
    if not t_end > 0:
        raise ScenarioError(f"duration = {duration!r} is out of range: allowed a number > 0")
    out_path = Path(out_dir) if out_dir is not None else None
    if out_path is not None:
        check_out_dir(out_path)
    name = controller if isinstance(controller, str) else type(controller).__name__
    station, context, simulator = prepare(scenario, controller)
    status, reason = "completed", ""
    stream = sys.stderr
    meta = _meta(scenario, station, name)
    head = {"scenario": scenario.name, "controller": name, "duration": t_end}
    checkpoints = None
    if out_path is not None:
        atomic_write_text(out_path / "scenario.yaml", dump_scenario(scenario))
        checkpoints = Checkpointer(out_path, meta, head)
    checks = RunChecks(scenario)
    wall0 = time.perf_counter()
    simulator.Initialize()
    # A stop signal sets a flag that the loop reads between chunks, so that it never has to
    # travel through Drake's C++ (where it could surface as some other error); a second one
    # raises at once.
    interrupt = {"requested": None}

    def on_signal(signum, frame):
        if interrupt["requested"]:
            raise KeyboardInterrupt
        interrupt["requested"] = STOP_SIGNALS.get(signum, f"signal {signum}")

    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {sig: signal.signal(sig, on_signal) for sig in STOP_SIGNALS}
    changes = scheduled_changes(scenario, station)  # faults that change the plant mid-run
    written = 0  # samples checked (and checkpointed) so far
    checkpoint_wall = 0.0  # the wall time the checks and checkpoints took
    next_checkpoint = checkpoint_period
    try:
        t = 0.0
        while t < t_end - 1e-12:
            if interrupt["requested"]:
                raise KeyboardInterrupt
            t = min(t + chunk, t_end)
            if changes and changes[0][0] < t:
                t = max(changes[0][0], context.get_time())
            simulator.AdvanceTo(t)
            while changes and changes[0][0] <= t + 1e-12:
                changes.pop(0)[1](context)
            if t >= next_checkpoint - 1e-12 or t >= t_end - 1e-12:
                t_ck = time.perf_counter()
                next_checkpoint += checkpoint_period
                new = collect_log(station, context, start=written)
                written += len(new["t"])
                problem = checks.check(new)
                if checkpoints is not None:
                    checkpoints.write(new, context.get_time())
                checkpoint_wall += time.perf_counter() - t_ck
                if problem:
                    status, reason = "failed", problem
                    break
            if progress:
                _progress(context.get_time(), t_end, time.perf_counter() - wall0, stream)
    except KeyboardInterrupt:
        status, reason = "interrupted", f"interrupted by {interrupt['requested'] or STOP_SIGNALS[signal.SIGINT]}"
    except Exception as e:  # a solver failure or a non-finite signal: keep what we have
        if interrupt["requested"]:
            status, reason = "interrupted", f"interrupted by {interrupt['requested']}"
        else:
            status, reason = "failed", f"{type(e).__name__}: {str(e).strip().splitlines()[0] if str(e).strip() else ''}"
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    wall = time.perf_counter() - wall0
    if progress:
        stream.write("\n")
    t_stop = context.get_time()
    log = collect_log(station, context)
    metrics = {
        "scenario": scenario.name,
        "controller": name,
        "status": status,
        "stopped_at": t_stop,
        "reason": reason,
        "duration": t_end,
        "wall_time": wall,
        "real_time_factor": t_stop / wall if wall > 0 else float("nan"),
        "checkpoint_wall_time": checkpoint_wall,
    }
    if log.get("t") is not None and len(log["t"]):
        metrics.update(compute_metrics(log, scenario))
    else:
        log["t"] = np.zeros(0)
    log.update(meta)
    if out_path is not None:
        atomic_savez(out_path / "log.npz", compressed=True, **log)
        atomic_write_text(out_path / "metrics.json", json.dumps(metrics, indent=2) + "\n")
        checkpoints.remove()  # the whole log is in log.npz now
        metrics["out_dir"] = str(out_path)
    return metrics


def _meta(scenario: Scenario, station: Station, name: str) -> dict:
    """The log's meta.* entries: what plots and reports read besides the signals."""
    meta = {"meta.controller": np.array(name), "meta.scenario": np.array(scenario.name),
            "meta.mu": np.array(contact_mu(scenario)), "meta.scenario_yaml": np.array(dump_scenario(scenario))}
    sizes = getattr(station.controller.compensator, "hidden", None) if hasattr(station.controller, "compensator") else None
    if sizes is not None:
        meta["meta.W_sizes"] = np.array(sizes)
    return meta
