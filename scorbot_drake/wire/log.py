"""A run's log as the wire carries it: what an arm, simulated or real, reports (messages.py).

`WireSamples` gathers sample k of each control period: its time t_k, the status's q_k and v_k,
the force-torque message's wrench at D in D, and the torque applied for it with the drive's
measurement of that torque. `wire_log` turns them into what the wire reported, under
`measured.*` (a run folder's one rule: the simulated arm's truth under the names `simulate`
uses, what a sensor or the wire reported under `measured.*`): `measured.t` (t_k), `measured.q`,
`measured.qdot`, `measured.wrench_D` (as the message carried it), `measured.lambda`,
`measured.F_E`, `measured.wrench_D_W` (the wrench split at the encoders' pose as the controller
splits it, wrench_split.py), `measured.command` (the command applied for sample k) and
`measured.tau` (the drive's measurement of it); with `reference.*` sampled at t_k (the
controller's table) and `t` = t_k where the wire is all the log has (an imported recording).

`runs/run_folder.as_signals` gives the measured samples under the signals' usual names, for the
figures of merit and the plots: the station's measured figures and those of a log imported from
LCM (import_lcm.py) are computed the same way.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..common.arm import NUM_JOINTS
from ..common.ports import READING, REFERENCE
from ..runs.checkpoint import atomic_savez, atomic_write_text
from ..scenario.schema import dump_scenario
from ..station.sampling import control_period
from ..station.sensors import pack_reading
from ..station.wrench_split import split_sensor
from ..task.reference import TaskReference
from ..task.reference_source import ReferenceSource


class WireSamples:
    """Sample k of each period, appended in order (the module's docstring)."""

    def __init__(self):
        self.t, self.state, self.wrench, self.command, self.measured = [], [], [], [], []

    def add(self, t: float, state, wrench_D, command, measured) -> None:
        """Sample k: t_k, [q_k; v_k], the wrench at D in D, the command taken for it (held from
        t_k+1 on) and the drive's measurement of it (status k+1's joint_torque_desired and
        joint_torque)."""
        self.t.append(float(t))
        self.state.append(np.asarray(state, float).copy())
        self.wrench.append(np.asarray(wrench_D, float).copy())
        self.command.append(np.asarray(command, float).copy())
        self.measured.append(np.asarray(measured, float).copy())

    def __len__(self) -> int:
        return len(self.t)


def wire_log(samples: WireSamples, scenario, task: TaskReference | None = None) -> dict:
    """The measured log of samples, with the reference at their times (the module's docstring);
    empty arrays when there is none."""
    n = len(samples)
    t = np.asarray(samples.t, float)
    state = np.asarray(samples.state, float).reshape(n, 2 * NUM_JOINTS)
    wrench = np.asarray(samples.wrench, float).reshape(n, 6)
    sensor = split_sensor(scenario)
    reading = np.zeros((n, READING.size))
    for k in range(n):
        R_WD, n_W = sensor.pose_and_normal(state[k, :NUM_JOINTS])
        pack_reading(wrench[k], R_WD, np.asarray(n_W, float), reading[k])
    T = control_period(scenario)
    source = ReferenceSource(scenario, task or TaskReference(scenario), period=T, lead=0)
    rows = np.array([source.sample(round(tk / T)) for tk in t]).reshape(n, REFERENCE.size)
    log = {"t": t, "measured.t": t, "measured.q": state[:, :NUM_JOINTS], "measured.qdot": state[:, NUM_JOINTS:],
           "measured.wrench_D": wrench,
           "measured.command": np.asarray(samples.command, float).reshape(n, NUM_JOINTS),
           "measured.tau": np.asarray(samples.measured, float).reshape(n, NUM_JOINTS)}
    for name, _ in READING:
        log[f"measured.{name}"] = reading[:, READING[name]]
    for name, size in REFERENCE:
        log[f"reference.{name}"] = rows[:, REFERENCE[name]]
    return log


def write_run_folder(out_path: Path, scenario, log: dict, metrics: dict) -> None:
    """log.npz, metrics.json and scenario.yaml of a run measured on the wire."""
    atomic_write_text(out_path / "scenario.yaml", dump_scenario(scenario))
    atomic_savez(out_path / "log.npz", **log)
    atomic_write_text(out_path / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    metrics["out_dir"] = str(out_path)


__all__ = ["WireSamples", "wire_log", "write_run_folder"]
