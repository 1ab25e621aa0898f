"""A closed-loop run: build, simulate headless, log at the plant step, write the results.

`simulate(scenario, controller="neural", out_dir=None)` runs the task and returns the metrics
(scorbot_drake/runs/metrics.py). With out_dir it writes out_dir/log.npz (every logged signal, named
as the diagram's exported ports, plus t) and out_dir/metrics.json. A run that fails (a solver
failure, a non-finite signal) or is interrupted (Ctrl-C) still writes the log it had, and its
metrics say where it stopped and why (status, stopped_at, reason).
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import time
import traceback
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from ..common import plugins
from ..common.checks import ScenarioError
from ..control.registry import check_controller_spec
from ..model.world import contact_mu, scale_arm_masses
from ..scenario.schema import (
    Scenario,
    as_scenario,
    dump_scenario,
)
from ..station.builder import build_diagram
from ..station.faults import scheduled_changes
from ..station.parts import Station
from ..task.reference import TaskReference, initial_state, run_duration
from ..task.validation import validate_reference
from .checkpoint import (
    Checkpointer,
    RunChecks,
    WriteError,
    atomic_savez,
    atomic_write_text,
    check_loop_stability,
    rewrite_in_place,
)
from .metrics import compute_metrics
from .out_dir import claimed
from .paper_task import paper_figures_note
from .provenance import provenance
from .stops import StopRequest, stopped_by


def _progress(t: float, t_end: float, wall: float, stream) -> None:
    """A bar redrawn in place on a terminal; elsewhere (a pipe, a log file) a plain line each
    simulated second."""
    rate = t / wall if wall > 0 else 0.0
    if stream.isatty():
        frac = min(t / t_end, 1.0) if t_end > 0 else 1.0
        stream.write(f"\r  [{'#' * int(30 * frac):<30s}] {t:6.2f}/{t_end:.2f} s  {rate:5.2f}x real time")
    elif abs(t - round(t)) < 1e-9 and round(t) >= 1 or t >= t_end:
        stream.write(f"  {t:6.2f}/{t_end:.2f} s  {rate:5.2f}x real time\n")
    stream.flush()


def expected_log_bytes(station: Station, scenario: Scenario, t_end: float) -> int:
    """What a run's files take at their largest: the checkpoint pieces and log.npz together (the
    pieces are dropped once log.npz is written), 8 bytes per logged value."""
    period = scenario.log_period or scenario.plant.time_step
    per_sample = 1 + sum(size for signals in station.packed.values() for _, size in signals)
    return int(2 * 8 * per_sample * (t_end / period + 1))


def check_room(out_dir: Path, station: Station, scenario: Scenario, t_end: float) -> None:
    """Refuses, before the run, a folder without room for its log (a ScenarioError saying how much)."""
    need = expected_log_bytes(station, scenario, t_end) + (1 << 20)
    free = shutil.disk_usage(out_dir).free
    if free < need:
        raise ScenarioError(f"output folder '{out_dir}' has {free / 1e6:.1f} MB free, and this run's log needs about "
                            f"{need / 1e6:.1f} MB: free some room, or shorten the run (--duration) or log less often "
                            "(log_period)")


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


def prepare(scenario: Scenario, controller="neural", meshcat=None,
            learned_state=None, start=None) -> tuple[Station, object, Simulator]:
    """Builds the closed loop with logging, sets the initial state, returns a simulator. With a
    Meshcat the run is drawn in it, and recorded (Station.visualizer). learned_state: the
    controller's continuous state to start from (an earlier run's `meta.learned_state`: its
    weights, a_hat, the force integral), in place of its own initial state."""
    reference = TaskReference(scenario)  # sampled once: validated, then tabled by the source
    validate_reference(scenario, reference=reference)
    check_loop_stability(scenario, reference)
    station = build_diagram(scenario, controller=controller, log=True, reference=reference, meshcat=meshcat)
    if station.visualizer is not None:
        station.visualizer.StartRecording(set_transforms_while_recording=True)
    diagram, plant = station.diagram, station.plant
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    q0, v0 = initial_state(scenario, reference) if start is None else start  # start: (q, qdot) of one's own
    pc = plant.GetMyMutableContextFromRoot(context)
    if scenario.robot.mass_scale != 1.0:
        scale_arm_masses(plant, station.world.model, pc, scenario.robot.mass_scale)
    plant.SetPositions(pc, q0)
    plant.SetVelocities(pc, v0)
    set_initial_state = getattr(station.controller, "SetInitialState", None)  # a controller of one's own may have none
    if set_initial_state is not None:
        set_initial_state(station.controller.GetMyMutableContextFromRoot(context))
    if learned_state is not None:
        start_learned(station, context, learned_state)
    return station, context, simulator


def learned_state(station: Station, context) -> np.ndarray:
    """What the controller has learned by now: its continuous state (the weights, a_hat, the
    force integral; empty for a controller without one)."""
    return station.controller.GetMyContextFromRoot(context).get_continuous_state_vector().CopyToVector()


def start_learned(station: Station, context, state) -> None:
    """Sets the controller's continuous state to an earlier run's learned state."""
    state = np.asarray(state, float).ravel()
    mine = station.controller.GetMyMutableContextFromRoot(context).get_mutable_continuous_state_vector()
    if state.size != mine.size():
        raise ScenarioError(f"the learned state has {state.size} entries, and this controller's state {mine.size()}: "
                            "it comes from another controller or another compensator configuration")
    if not np.all(np.isfinite(state)):
        raise ScenarioError("the learned state is not finite: its run diverged")
    mine.SetFromVector(state)


def simulate(
    scenario: Scenario | str,
    controller="neural",
    out_dir: str | Path | None = None,
    duration: float | None = None,
    progress: bool = False,
    chunk: float = 0.1,
    checkpoint_period: float = 1.0,
    meshcat=None,
    learned_state=None,
    start=None,
) -> dict:
    """Runs the task (or its first `duration` seconds) and returns the metrics.

    With a Meshcat (station.visualizers.start_meshcat) the run is drawn in it as it goes (at
    scenario.simulator.target_realtime_rate: set it to 1 to watch in real time), and once it
    ends its recording is left in the page to play again. learned_state: start the controller from
    an earlier run's (`prepare`); metrics["start"] says "learned" then, "cold" otherwise. start:
    (q, qdot) of the arm at t = 0 in place of the task's first point (an excitation's, say): a
    controller of its own motion then, whose duration may pass the task's.

    With out_dir, the log is checkpointed there every `checkpoint_period` of simulated time
    (scorbot_drake/runs/checkpoint.py), so a run that is killed leaves its log up to the last
    checkpoint; SIGINT, SIGTERM and SIGHUP stop it with its log and metrics written and status
    "interrupted" naming the signal; a run that goes wrong (checks.*) stops with status "failed"."""
    scenario = as_scenario(scenario)  # changed in code too
    t_end = run_length(scenario, duration, within_task=start is None)
    if isinstance(controller, str):
        check_controller_spec(controller)  # before the output folder is made
    with claimed(out_dir) as out_path:
        return _run(scenario, controller, t_end, out_path, progress, chunk, checkpoint_period, meshcat,
                    learned_state, start)


def _run(scenario, controller, t_end, out_path, progress, chunk, checkpoint_period, meshcat, learned_state,
         start=None) -> dict:
    """simulate's run proper, its folder checked and locked."""
    name = controller if isinstance(controller, str) else type(controller).__name__
    run = _Run(scenario, name, *prepare(scenario, controller, meshcat, learned_state, start), t_end, out_path,
               controller_spec=controller, start_kind="cold" if learned_state is None else "learned")
    stream = sys.stderr if progress else None
    run.start()
    stop = StopRequest()
    stop.install()
    changes = scheduled_changes(scenario, run.station)  # faults that change the plant mid-run
    trace = None
    try:
        status, reason = run.advance(changes, stop, chunk, checkpoint_period, stream)
    except (KeyboardInterrupt, Exception) as e:  # a solver failure or a non-finite signal: keep what we have
        status, reason = stopped_by(e, stop.requested)
        trace = "".join(traceback.format_exception(e))
    finally:
        stop.restore()
    wall = time.perf_counter() - run.wall0
    if run.station.visualizer is not None:
        run.station.visualizer.StopRecording()
        run.station.visualizer.PublishRecording()  # the page can play the run again
    if progress and stream.isatty():
        stream.write("\n")  # after the bar
    metrics = run.finish(status, reason, wall)
    if trace:
        metrics["traceback"] = trace  # what `simulate --debug` prints; not in metrics.json
    return metrics


def run_length(scenario: Scenario, duration: float | None, within_task: bool = True) -> float:
    """The simulated time of the run: the task's, or its first `duration` seconds; a ScenarioError
    unless 0 < duration <= the task's length (within_task; else any duration > 0)."""
    task = run_duration(scenario)
    t_end = task if duration is None else float(duration)
    if not (0 < t_end <= task + 1e-9 or (not within_task and 0 < t_end < math.inf)):
        raise ScenarioError(f"duration = {duration!r} is out of range: allowed a number > 0 up to the task's length, "
                            f"{task:g} s (scenario {scenario.name})")
    return t_end


class _Run:
    """One run between its chunks: the station, its checks and checkpoints, the samples so far."""

    def __init__(self, scenario: Scenario, name: str, station: Station, context, simulator: Simulator,
                 t_end: float, out_path: Path | None, controller_spec=None, start_kind: str = "cold"):
        self.scenario, self.name, self.t_end, self.out_path = scenario, name, t_end, out_path
        self.station, self.context, self.simulator = station, context, simulator
        self.meta = run_meta(scenario, station, name)
        self.checkpoints = None
        if out_path is not None:
            check_room(out_path, station, scenario, t_end)
            atomic_write_text(out_path / "scenario.yaml", dump_scenario(scenario))
            # The run's own system diagram (Graphviz source; the report draws it where dot is installed).
            atomic_write_text(out_path / "diagram.dot", station.diagram.GetGraphvizString(max_depth=1))
            head = {"scenario": scenario.name, "controller": name, "duration": t_end}
            self.checkpoints = Checkpointer(out_path, self.meta, head)
        self.checks = RunChecks(scenario)
        self.written = 0  # samples checked (and checkpointed) so far
        self.checkpoint_wall = 0.0  # the wall time the checks and checkpoints took
        self.wall0 = None
        self.start_kind = start_kind  # or "learned": from an earlier run's learned state
        self.controller_spec = name if controller_spec is None else controller_spec  # for the provenance

    def start(self) -> None:
        """Starts the wall clock and initialises the simulator."""
        self.wall0 = time.perf_counter()
        self.simulator.Initialize()

    def advance(self, changes: list, stop: StopRequest, chunk: float, checkpoint_period: float,
                stream) -> tuple[str, str]:
        """Advances to t_end in chunks; ("failed", problem) when the checks find one, else
        ("completed", ""). stream: where the progress bar goes, or None."""
        next_checkpoint = checkpoint_period
        t = 0.0
        while t < self.t_end - 1e-12:
            if stop.requested:
                raise KeyboardInterrupt
            t = self._advance_chunk(t, chunk, changes)
            if t >= next_checkpoint - 1e-12 or t >= self.t_end - 1e-12:
                next_checkpoint += checkpoint_period
                problem = self._checkpoint()
                if problem:
                    return "failed", problem
            if stream is not None:
                _progress(self.context.get_time(), self.t_end, time.perf_counter() - self.wall0, stream)
        return "completed", ""

    def _advance_chunk(self, t: float, chunk: float, changes: list) -> float:
        """Advances one chunk (or up to the next fault) and applies the faults now due; the new t."""
        t = min(t + chunk, self.t_end)
        if changes and changes[0][0] < t:
            t = max(changes[0][0], self.context.get_time())
        self.simulator.AdvanceTo(t)
        while changes and changes[0][0] <= t + 1e-12:
            changes.pop(0)[1](self.context)
        return t

    def _checkpoint(self):
        """Checks the samples logged since the last checkpoint and writes them; the problem found."""
        t_ck = time.perf_counter()
        new = collect_log(self.station, self.context, start=self.written)
        self.written += len(new["t"])
        problem = self.checks.check(new)
        if self.checkpoints is not None:
            self.checkpoints.write(new, self.context.get_time())
        self.checkpoint_wall += time.perf_counter() - t_ck
        return problem

    def finish(self, status: str, reason: str, wall: float) -> dict:
        """The metrics of the whole log; with out_path, log.npz and metrics.json written."""
        t_stop = self.context.get_time()
        log = collect_log(self.station, self.context)
        metrics = {
            "scenario": self.scenario.name,
            "controller": self.name,
            "status": status,
            "stopped_at": t_stop,
            "reason": reason,
            "duration": self.t_end,
            "wall_time": wall,
            "real_time_factor": t_stop / wall if wall > 0 else float("nan"),
            "checkpoint_wall_time": self.checkpoint_wall,
            "start": self.start_kind,
            "provenance": provenance(self.scenario, self.controller_spec),
        }
        if log.get("t") is not None and len(log["t"]):
            metrics.update(compute_metrics(log, self.scenario))
        else:
            log["t"] = np.zeros(0)
        note = paper_figures_note(self.scenario, t_stop, status)
        metrics["paper_figures_apply"] = note is None  # the paper's Table beside this run (paper_task.py)
        if note:
            metrics["paper_figures_note"] = note
        log.update(self.meta)
        log["meta.learned_state"] = learned_state(self.station, self.context)  # a later run may start from it
        if self.out_path is not None:
            try:
                self._write(log, metrics)
            except WriteError as e:  # a full or failing disk: what the checkpoints hold stays, and says so
                self._write_failed(metrics, str(e))
        return metrics

    def _write(self, log: dict, metrics: dict) -> None:
        """Writes log.npz and metrics.json, drops the checkpoints and notes out_dir in metrics."""
        atomic_savez(self.out_path / "log.npz", **log)  # uncompressed: float signals shrink by 12% for 1 s of zlib
        atomic_write_text(self.out_path / "metrics.json", json.dumps(metrics, indent=2) + "\n")
        self.checkpoints.remove()  # the whole log is in log.npz now
        metrics["out_dir"] = str(self.out_path)

    def _write_failed(self, metrics: dict, error: str) -> None:
        """The run's files could not be written: status failed, the reason naming the file, and
        metrics.json rewritten in its own blocks (a full disk takes no new file)."""
        kept = self.checkpoints.last_t if self.checkpoints is not None else 0.0
        where = f"; the log up to t = {kept:.3f} s is in {self.out_path / 'checkpoint'}" if kept > 0 else ""
        first = metrics["reason"] if metrics["reason"].startswith("could not write") else error
        metrics.update(status="failed", reason=first + where, write_failed=True, out_dir=str(self.out_path))
        text = json.dumps(metrics, indent=2) + "\n"
        if not rewrite_in_place(self.out_path / "metrics.json", text):
            try:
                atomic_write_text(self.out_path / "metrics.json", text)
            except WriteError:
                pass  # nothing more can be written: the returned metrics and the message say it


def run_meta(scenario: Scenario, station: Station | None, name: str) -> dict:
    """The log's meta.* entries: what plots and reports read besides the signals."""
    meta = {"meta.controller": np.array(name), "meta.scenario": np.array(scenario.name),
            "meta.mu": np.array(contact_mu(scenario)), "meta.scenario_yaml": np.array(dump_scenario(scenario))}
    controller = station.controller if station is not None else None  # None: a log from the wire
    sizes = getattr(controller.compensator, "hidden", None) if hasattr(controller, "compensator") else None
    if sizes is not None:
        meta["meta.W_sizes"] = np.array(sizes)
    if plugins.modules():  # the modules of kinds of one's own: a later report loads them to read the scenario
        meta["meta.plugin_modules"] = np.array(plugins.modules())
    return meta
