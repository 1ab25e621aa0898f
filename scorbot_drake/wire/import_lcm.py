"""An LCM log of the wire interface as a run folder (`scorbot-drake import-lcm LOGFILE --scenario
S --out DIR`): a log that `lcm-logger` recorded of a split run, or of a real arm's driver,
measured as a simulated run is (wire/log.py): the log holds only what the wire reported
(`measured.*`, with the reference at those samples' times), and its figures, marked `signals:
measured`, and the report are those of its measured samples (runs/run_folder.signals_of).

Sample k is the status stamped t_k and the force-torque message of the same stamp; the torque
applied for it is what the next status reports as applied (joint_torque_desired), the torque the
drive really applied whichever command it took, and its measurement (joint_torque, from motor
current on a real arm) is `measured.tau`, what an identification reads. A status sent again (the
same stamp) counts once.

A log with holes (datagrams lost on the way to the logger) imports with them counted and named:
a sample whose status, force-torque message or next status is missing is left out. A log that
holds two runs or more (a stamp back to 0 after a later one on the status or the force-torque
channel: a driver restarted) is not merged: one run is imported (`run`, the first by default),
and the metrics say how many there are and where each starts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import lcm
import numpy as np
from drake import lcmt_force_torque, lcmt_panda_status

from ..common.checks import ScenarioError
from ..runs.metrics import compute_metrics
from ..runs.out_dir import claimed
from ..runs.provenance import provenance
from ..runs.run_folder import as_signals
from ..runs.simulate import run_meta
from ..scenario.schema import as_scenario
from ..station.sampling import control_period
from .lcmtypes.scorbot import link_end_t
from .log import WireSamples, wire_log, write_run_folder
from .messages import channels, status_problem, wrench_of


@dataclass
class LoggedRun:
    """One run of an LCM log: statuses and wrenches by utime, the commands counted, and the log's
    event number where it starts."""

    first_event: int
    statuses: dict = field(default_factory=dict)
    wrenches: dict = field(default_factory=dict)
    commands: int = 0
    later: set = field(default_factory=set)
    """The channels on which this run has had a stamp after 0."""
    end: object = None
    """The arm's end-of-run message, if the log has it (handshake.py): how the run ended."""


LCM_SYNC = bytes.fromhex("eda1da01")
"""The four bytes every event of an LCM log begins with."""


def read_wire(logfile, suffix: str = "") -> list[LoggedRun]:
    """The runs of an LCM log file (the module's docstring), in the log's order."""
    path = Path(logfile)
    if not path.is_file():
        raise ScenarioError(f"LOGFILE '{path}': no such file")
    names = channels(suffix)
    with path.open("rb") as f:
        head = f.read(4)
    if head != LCM_SYNC:
        raise ScenarioError(f"LOGFILE '{path}': not an LCM log ("
                            + ("the file is empty" if not head else "it does not begin with an LCM event's sync word")
                            + "): give a file lcm-logger wrote")
    try:
        log = lcm.EventLog(str(path), "r")
    except OSError as e:
        raise ScenarioError(f"LOGFILE '{path}': not an LCM log ({e})") from None
    runs = [LoggedRun(first_event=0)]
    try:
        for event in log:
            try:
                if event.channel == names["status"]:
                    msg = lcmt_panda_status.decode(event.data)
                    _run_of(runs, "status", msg.utime, event.eventnum).statuses.setdefault(msg.utime, msg)
                elif event.channel == names["force_torque"]:
                    msg = lcmt_force_torque.decode(event.data)
                    _run_of(runs, "force_torque", msg.timestamp, event.eventnum).wrenches.setdefault(
                        msg.timestamp, wrench_of(msg))
                elif event.channel == names["command"]:
                    runs[-1].commands += 1
                elif event.channel == names["end"]:
                    msg = link_end_t.decode(event.data)
                    if msg.side == "arm" and runs[-1].end is None:
                        runs[-1].end = msg
            except ValueError as e:  # not the message its channel carries
                raise ScenarioError(f"LOGFILE '{path}': event {event.eventnum} on {event.channel} does not decode as "
                                    f"that channel's message ({e})") from None
    finally:
        log.close()
    return runs


def _run_of(runs: list, channel: str, stamp: int, eventnum: int) -> LoggedRun:
    """The run a message stamped `stamp` belongs to: a new one where the stamp is back to 0 after
    a later one on the same channel."""
    if stamp == 0 and channel in runs[-1].later:
        runs.append(LoggedRun(first_event=eventnum))
    if stamp > 0:
        runs[-1].later.add(channel)
    return runs[-1]


def wire_samples(statuses: dict, wrenches: dict, period: float, where: str) -> tuple[WireSamples, dict]:
    """The samples of statuses (the module's docstring), checked against the control period, and
    the log's holes: {"statuses_missing", "wrenches_missing", "samples_left_out", "first_hole_us"}."""
    stamps = sorted(statuses)
    expected = round(period * 1e6)
    for stamp in stamps:
        why = status_problem(statuses[stamp], expected)
        if why is not None:
            raise ScenarioError(f"{where}: the status of {stamp} us: {why}")
    present = set(stamps)
    missing = [u for u in range(stamps[0], stamps[-1], expected) if u not in present] if stamps else []
    no_wrench = [u for u in stamps[:-1] if u not in wrenches]
    samples, left_out = WireSamples(), []
    for now in stamps[:-1]:
        after = now + expected
        if after not in present or now not in wrenches:  # its wrench, or the torque applied for it, is lost
            left_out.append(now)
            continue
        msg = statuses[now]
        samples.add(now / 1e6, np.concatenate([msg.joint_position, msg.joint_velocity]), wrenches[now],
                    statuses[after].joint_torque_desired, statuses[after].joint_torque)
    if len(samples) < 2:
        raise ScenarioError(f"{where}: {len(samples)} complete sample(s) on the status channel (of {len(stamps)} "
                            "statuses), a run needs two or more (its channels' suffix: --set "
                            "hardware.channel_suffix=...; its period: --set hardware.control_period=...)")
    holes = {"statuses_missing": len(missing), "wrenches_missing": len(no_wrench), "samples_left_out": len(left_out),
             "first_hole_us": min(missing + no_wrench, default=None)}
    return samples, holes


def holes_line(holes: dict) -> str | None:
    """One line naming a log's holes, or None."""
    if not holes["statuses_missing"] and not holes["wrenches_missing"]:
        return None
    return (f"the log has holes: {holes['statuses_missing']} status(es) and {holes['wrenches_missing']} force-torque "
            f"message(s) missing, the first at {holes['first_hole_us']} us; {holes['samples_left_out']} sample(s) "
            "left out (their wrench or the torque applied for them is lost)")


def import_lcm(logfile, scenario, out_dir, suffix: str | None = None, run: int = 1) -> dict:
    """Writes the run folder of an LCM log of the wire to out_dir (its run `run`, from 1, where
    the log holds more than one); returns its metrics."""
    scenario = as_scenario(scenario)
    period = control_period(scenario)
    if period <= 0:
        raise ScenarioError("hardware.control_period = 0 is out of range: allowed the log's period, 0.001 to 0.1 s")
    where = f"LOGFILE '{logfile}'"
    runs = [r for r in read_wire(logfile, scenario.hardware.channel_suffix if suffix is None else suffix)
            if r.statuses or r.wrenches]
    if not runs:
        raise ScenarioError(f"{where}: no status message on the status channel (its channels' suffix: --set "
                            "hardware.channel_suffix=...)")
    if not 1 <= run <= len(runs):
        raise ScenarioError(f"--run {run} is out of range: the log holds {len(runs)} run(s), allowed 1 to {len(runs)}")
    chosen = runs[run - 1]
    status, reason = "completed", ""
    if chosen.end is not None and chosen.end.status != "completed":  # the arm said how its run ended
        status, reason = chosen.end.status, f"the arm's end message: {chosen.end.cause}: {chosen.end.reason}"
    log, metrics = measured_run(chosen, scenario, where, source=str(logfile), status=status, reason=reason)
    if chosen.end is not None and max(chosen.statuses) < chosen.end.utime:  # the arm went on: the logger did not
        metrics["link"]["tail_missing_us"] = chosen.end.utime - max(chosen.statuses)
    metrics["link"].update(runs_in_log=len(runs), run=run, runs_first_event=[r.first_event for r in runs])
    with claimed(out_dir) as out_path:
        write_run_folder(out_path, scenario, log, metrics)
    return metrics


def measured_run(record: LoggedRun, scenario, where: str, source: str, status: str = "completed",
                 reason: str = "") -> tuple[dict, dict]:
    """(log, metrics) of a run known only by what the wire carried (record: its statuses and
    wrenches by utime): the measured log (wire/log.py) and its figures, `signals: measured`, as
    `import-lcm` writes them and `control --out` too."""
    period = control_period(scenario)
    samples, holes = wire_samples(record.statuses, record.wrenches, period, where)
    log = wire_log(samples, scenario)
    t_stop = max(record.statuses) / 1e6  # the last status: it reports the last command as the drive took it
    metrics = {"scenario": scenario.name, "controller": "over the wire", "status": status, "stopped_at": t_stop,
               "reason": reason, "duration": t_stop, "source": source, "provenance": provenance(scenario, None)}
    metrics.update(compute_metrics(as_signals(log), scenario))
    metrics["signals"] = "measured"  # a real arm's truth is not known: its figures are the wire's
    metrics["link"] = {"mode": "imported", "control_period": period, "samples_published": len(samples),
                       "commands_logged": record.commands, **holes}
    metrics["paper_figures_apply"] = False
    metrics["paper_figures_note"] = "measured on the wire's samples alone (docs/hardware-interface.md)"
    log.update(run_meta(scenario, None, "over the wire"))
    return log, metrics


def tail_line(link: dict) -> str | None:
    """One line saying that the log lost the run's last samples (its arm's end message says it
    ran on), or None."""
    if not link.get("tail_missing_us"):
        return None
    return (f"the log's tail is missing: the arm ran {link['tail_missing_us'] / 1e3:g} ms past its last status in "
            "the log (the logger stopped before the run did: docs/hardware-interface.md, Recording)")


def runs_line(link: dict) -> str | None:
    """One line saying that the log holds more than one run, or None."""
    if link["runs_in_log"] < 2:
        return None
    starts = ", ".join(f"run {i + 1} at event {e}" for i, e in enumerate(link["runs_first_event"]))
    return (f"the log holds {link['runs_in_log']} runs (a stamp back to 0: a driver restarted; {starts}); imported "
            f"run {link['run']}, not merged (another: --run N)")


__all__ = ["LoggedRun", "holes_line", "import_lcm", "measured_run", "read_wire", "runs_line", "tail_line",
           "wire_samples"]
