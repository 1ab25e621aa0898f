"""An excitation run (`scorbot-drake excite`): the designed Fourier motion (excitation.py) in free
space on the simulated arm, under the computed-torque tracker (tracking.py), written as a run
folder a log identification reads.

Besides a run's usual log, log.npz holds what the arm's sensors would have given: `measured.q`,
the joint angles on the encoders' counts (`hardware.counts_per_degree`), and `measured.tau`, the
torque applied with the drive's measurement error (`hardware.torque_noise_std`, `torque_bias`,
seeded by `sensor.seed` and the design's seed). excitation.json holds the series and the
condition numbers: along it, and along the paper's task (its reference, sampled as the
excitation is).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np

from ..common.arm import NUM_JOINTS
from ..common.checks import ScenarioError
from ..runs.checkpoint import atomic_savez, atomic_write_text
from ..runs.simulate import simulate
from ..scenario.schema import Scenario, as_scenario
from ..station.sampling import TorqueMeasurement, count_sizes, quantise
from ..task.reference import TaskReference
from .base import arm_base_parameters
from .excitation import FourierExcitation, design_excitation, excitation_condition
from .model import ArmRegressor
from .tracking import JointTracker


def measured(log: dict, scenario, seed: int = 0) -> dict:
    """`measured.q` and `measured.tau` of a simulated run's log (the module's docstring); the
    noise's generator is seeded by sensor.seed and seed (each excitation its own noise)."""
    q = quantise(log["plant_state"][:, :NUM_JOINTS], count_sizes(scenario.hardware))
    tau = TorqueMeasurement(scenario.hardware, [int(scenario.sensor.seed), 1, int(seed)])(log["controller.actuation"])
    return {"measured.q": q, "measured.tau": tau}


def paper_task_condition(scenario) -> float:
    """The condition number of the base regressor along the scenario's task (its reference)."""
    stacked = TaskReference(scenario).stacked_every(0.02)
    return excitation_condition(ArmRegressor(scenario), arm_base_parameters(scenario), stacked["q_d"],
                                stacked["qdot_d"], stacked["qddot_d"])


def run_excite(scenario, out_dir, periods: int = 2, excitation: FourierExcitation | None = None, seed: int = 0,
               tries: int = 100, refine: int = 300, duration: float | None = None, progress: bool = False) -> dict:
    """Designs (or takes) an excitation, runs `periods` of it (or `duration` s), writes out_dir;
    returns the metrics."""
    if not (isinstance(periods, int) and periods >= 1):  # before the design's seconds of work
        raise ScenarioError(f"periods = {periods!r} is out of range: allowed an integer >= 1")
    if duration is not None and not 0 < duration < math.inf:
        raise ScenarioError(f"duration = {duration!r} is out of range: allowed a number > 0")
    scenario = as_scenario(copy.deepcopy(scenario) if isinstance(scenario, Scenario) else scenario)
    control_period = scenario.hardware.control_period  # the scenario's own, kept for what is made from the run
    scenario.checks.max_contact_loss = 0.0  # free space: no contact to lose
    scenario.hardware.control_period = 0.0  # the measured signals are made from the log (`measured`)
    excitation = excitation or design_excitation(scenario, seed=seed, tries=tries, refine=refine)
    tracker = JointTracker(scenario, excitation)
    q0 = excitation.at(0.0)[0][0]
    t_end = duration if duration is not None else periods * excitation.period
    m = simulate(scenario, controller=tracker, out_dir=out_dir, duration=t_end, progress=progress,
                 start=(q0, np.zeros(NUM_JOINTS)))
    out = Path(out_dir)
    log = dict(np.load(out / "log.npz"))
    q_d = excitation.at(log["t"])[0]
    m["excitation_condition"] = excitation.condition
    m["scenario_control_period"] = control_period
    m["paper_task_condition"] = paper_task_condition(scenario)
    m["tracking_rms_error"] = np.sqrt(np.mean((log["plant_state"][:, :NUM_JOINTS] - q_d) ** 2, axis=0)).tolist()
    m["max_abs_lambda"] = float(np.max(np.abs(log["lambda"]))) if len(log["t"]) else 0.0
    log.update(measured(log, scenario, seed))
    atomic_savez(out / "log.npz", **log)
    atomic_write_text(out / "excitation.json", json.dumps(excitation.as_dict(), indent=2) + "\n")
    saved = {k: v for k, v in m.items() if k not in ("traceback", "out_dir")}
    atomic_write_text(out / "metrics.json", json.dumps(saved, indent=2) + "\n")
    return m


__all__ = ["measured", "paper_task_condition", "run_excite"]
