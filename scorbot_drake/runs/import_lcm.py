"""An LCM log of the wire interface as a run folder (`scorbot-drake import-lcm LOGFILE --scenario
S --out DIR`): a log that `lcm-logger` recorded of a split run, or of a real arm's driver,
measured as a simulated run is (wire_log.py), so the figures and the report work on it.

Sample k is the status stamped t_k and the force-torque message of the same stamp; the torque
applied for it is what the next status reports as applied (joint_torque_desired), the torque the
drive really applied whichever command it took, and its measurement (joint_torque, from motor
current on a real arm) is `measured.tau`, what an identification reads. A status sent again (the
same stamp) counts once.
"""

from __future__ import annotations

from pathlib import Path

import lcm
import numpy as np
from drake import lcmt_force_torque, lcmt_panda_status

from ..common.checks import ScenarioError
from ..scenario.schema import as_scenario
from ..station.sampling import control_period
from ..station.wire import channels, status_problem, wrench_of
from .metrics import compute_metrics
from .out_dir import claimed
from .provenance import provenance
from .simulate import run_meta
from .split_runs import write_run_folder
from .wire_log import WireSamples, wire_log


def read_wire(logfile, suffix: str = "") -> tuple[dict, dict, int]:
    """(statuses by utime, wrenches by utime, the number of commands) of an LCM log file."""
    path = Path(logfile)
    if not path.is_file():
        raise ScenarioError(f"LOGFILE '{path}': no such file")
    names = channels(suffix)
    statuses, wrenches, commands = {}, {}, 0
    try:
        log = lcm.EventLog(str(path), "r")
    except OSError as e:
        raise ScenarioError(f"LOGFILE '{path}': not an LCM log ({e})") from None
    try:
        for event in log:
            try:
                if event.channel == names["status"]:
                    msg = lcmt_panda_status.decode(event.data)
                    statuses.setdefault(msg.utime, msg)
                elif event.channel == names["force_torque"]:
                    msg = lcmt_force_torque.decode(event.data)
                    wrenches.setdefault(msg.timestamp, wrench_of(msg))
                elif event.channel == names["command"]:
                    commands += 1
            except ValueError as e:  # not the message its channel carries
                raise ScenarioError(f"LOGFILE '{path}': event {event.eventnum} on {event.channel} does not decode as "
                                    f"that channel's message ({e})") from None
    finally:
        log.close()
    return statuses, wrenches, commands


def wire_samples(statuses: dict, wrenches: dict, period: float, where: str) -> WireSamples:
    """The samples of statuses (the module's docstring), checked against the control period."""
    stamps = sorted(statuses)
    if len(stamps) < 2:
        raise ScenarioError(f"{where}: {len(stamps)} status message(s) on the status channel, a run needs two or more "
                            "(its channels' suffix: --set hardware.channel_suffix=...)")
    steps = np.diff(stamps)
    expected = round(period * 1e6)
    off = np.flatnonzero(steps != expected)
    if off.size:
        i = int(off[0])
        raise ScenarioError(f"{where}: {off.size} gap(s) between statuses that are not hardware.control_period = "
                            f"{period:g} s ({expected} us), the first {int(steps[i])} us after {stamps[i]} us (the "
                            "period: --set hardware.control_period=...; a status lost: the log has a hole there)")
    missing = [u for u in stamps[:-1] if u not in wrenches]
    if missing:
        raise ScenarioError(f"{where}: {len(missing)} status(es) without their force-torque message, the first at "
                            f"{missing[0]} us")
    for stamp in stamps:
        why = status_problem(statuses[stamp], expected)
        if why is not None:
            raise ScenarioError(f"{where}: the status of {stamp} us: {why}")
    samples = WireSamples()
    for now, after in zip(stamps[:-1], stamps[1:]):
        msg = statuses[now]
        samples.add(now / 1e6, np.concatenate([msg.joint_position, msg.joint_velocity]), wrenches[now],
                    statuses[after].joint_torque_desired, statuses[after].joint_torque)
    return samples


def import_lcm(logfile, scenario, out_dir, suffix: str | None = None) -> dict:
    """Writes the run folder of an LCM log of the wire to out_dir; returns its metrics."""
    scenario = as_scenario(scenario)
    period = control_period(scenario)
    if period <= 0:
        raise ScenarioError("hardware.control_period = 0 is out of range: allowed the log's period, 0.001 to 0.1 s")
    statuses, wrenches, commands = read_wire(logfile, scenario.hardware.channel_suffix if suffix is None else suffix)
    samples = wire_samples(statuses, wrenches, period, f"LOGFILE '{logfile}'")
    log = wire_log(samples, scenario)
    t_stop = max(statuses) / 1e6  # the last status: what the drive applied over the last period
    metrics = {"scenario": scenario.name, "controller": "over the wire", "status": "completed", "stopped_at": t_stop,
               "reason": "", "duration": t_stop, "source": str(logfile), "provenance": provenance(scenario, None)}
    metrics.update(compute_metrics(log, scenario))
    metrics["link"] = {"mode": "imported", "control_period": period, "samples_published": len(samples),
                       "commands_logged": commands}
    metrics["paper_figures_apply"] = False
    metrics["paper_figures_note"] = "an imported LCM log: measured on the wire's samples (docs/hardware-interface.md)"
    log.update(run_meta(scenario, None, "over the wire"))
    with claimed(out_dir) as out_path:
        write_run_folder(out_path, scenario, log, metrics)
    return metrics


__all__ = ["import_lcm", "read_wire", "wire_samples"]
