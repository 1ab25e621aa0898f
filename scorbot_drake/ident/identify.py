"""`scorbot-drake identify RUN_DIR... --out DIR`: the arm's parameters from run folders, checked
on others, written as a model the package can use.

The model identified is the scenario's (the first run's scenario.yaml, or one given): its arm
robot.urdf, whose inertias, with the package's default friction (JointFrictionConfig), are the
prior. DIR gets:
- metrics.json: the base parameters (their expressions, their terms in full precision, a row of
  beta = P theta each, the least-squares values with their standard deviations, the consistent
  estimate's), the consistent estimate's 65 parameters and
  its pseudo-inertias' eigenvalues, the solver and its time, and per run (the fitted ones and the
  held-out `--validate` ones) and per joint the RMS torque prediction error in % of the RMS
  torque, of the least squares, the consistent estimate and the prior;
- identified.urdf (the consistent estimate: estimate.py, urdf.py) and identified.yaml, the
  scenario identified with the keys that use it (`robot.urdf`, `joint_friction.*`) set, a
  scenario of its own (`--scenario DIR/identified.yaml`);
- measured_vs_predicted.png: the torques of the first held-out run against both models'.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..common.arm import NUM_JOINTS
from ..common.checks import ScenarioError
from ..model.inertial import LINK_BODIES
from ..runs.checkpoint import atomic_write_text
from ..runs.out_dir import claimed
from ..runs.run_folder import load_run, logged_scenario
from ..station.friction import JointFrictionConfig
from .base import arm_base_parameters
from .estimate import (
    CUTOFF,
    consistent,
    join,
    least_squares,
    prediction_errors,
    pseudo_inertia_eigenvalues,
    samples_of,
)
from .model import COULOMB, PARAMETER_NAMES, VISCOUS, ArmRegressor, plant_parameters
from .urdf import tool_about_flange, write_identified


def _scenario_of(run_dir):
    scenario = logged_scenario(load_run(Path(run_dir)))
    if scenario is None:
        raise ScenarioError(f"run folder '{run_dir}' logged no scenario (meta.scenario_yaml): give --scenario")
    scenario.robot.plant_urdf = ""  # the model, not the arm that ran
    return scenario


def run_identify(run_dirs, out_dir, scenario=None, validate=(), pull: float = 1e-6, overrides=()) -> dict:
    """Identifies from run_dirs, checks on validate, writes out_dir (the module's docstring).
    overrides: KEY=VALUE over the scenario (given, or the first run's)."""
    from ..model.world import make_arm_plant
    from ..scenario.schema import with_overrides

    if not run_dirs:
        raise ScenarioError("identify needs one run folder or more")
    _check_out(out_dir, list(run_dirs) + list(validate))
    scenario = with_overrides(scenario or _scenario_of(run_dirs[0]), overrides)
    regressor, base = ArmRegressor(scenario), arm_base_parameters(scenario)
    prior = plant_parameters(make_arm_plant(scenario), JointFrictionConfig())
    try:
        data = join([samples_of(d, scenario) for d in run_dirs])
        held_out = {str(d): samples_of(d, scenario) for d in validate}
        ls, weights = least_squares(regressor, base, data)
    except ValueError as e:
        raise ScenarioError(str(e)) from None
    known = {len(LINK_BODIES) - 1: tool_about_flange(scenario)}  # the tool, for which the sensor is tared
    sdp = consistent(regressor, base, data, prior, weights, pull, known)
    models = {"least_squares": lambda W: base.columns(W) @ ls.beta, "consistent": lambda W: W @ sdp.theta,
              "prior": lambda W: W @ prior}
    errors = {"fitted": {name: prediction_errors(regressor, data, f) for name, f in models.items()}}
    for name, d in held_out.items():
        errors[name] = {model: prediction_errors(regressor, d, f) for model, f in models.items()}
    metrics = {
        "runs": [str(d) for d in run_dirs], "validate": [str(d) for d in validate], "samples": len(data),
        "cutoff_hz": CUTOFF, "base_parameter_count": base.count,
        "base_parameters": [{"expression": e, "terms": {PARAMETER_NAMES[j]: float(row[j])
                                                         for j in np.flatnonzero(np.abs(row) > 1e-10)},
                             "least_squares": float(b), "std": float(s), "consistent": float(c)}
                            for e, row, b, s, c in zip(base.expressions(), base.P, ls.beta, ls.beta_std, sdp.beta)],
        "theta": dict(zip(PARAMETER_NAMES, sdp.theta.tolist())),
        "pseudo_inertia_eigenvalues": pseudo_inertia_eigenvalues(sdp.theta, known),
        "solver": sdp.solver, "solve_time": sdp.solve_time, "torque_rms_error_percent": errors,
    }
    with claimed(out_dir) as out:  # made only once there is something to write
        write_identified(scenario, sdp.theta, out / "identified.urdf")
        atomic_write_text(out / "identified.yaml", _yaml(out / "identified.urdf", sdp.theta, scenario,
                                                         _control_period(run_dirs[0], scenario)))
        atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=2) + "\n")
        if held_out:
            _plot(out / "measured_vs_predicted.png", regressor, next(iter(held_out.values())), models)
    return metrics


def _check_out(out_dir, runs) -> None:
    """Refuses an output folder that holds a run (its metrics.json and report would be lost)."""
    out = Path(out_dir)
    if (out / "log.npz").is_file() or any(out.resolve() == Path(r).resolve() for r in runs):
        raise ScenarioError(f"identify --out '{out}' holds a run (its log.npz, metrics.json and report would be "
                            "overwritten): give a folder of its own")


def _yaml(urdf: Path, theta, scenario, control_period: float) -> str:
    """The scenario identified, its model (and simulated arm) the identified one, named for it,
    the URDF beside it (a path relative to the file), the hardware mode of the runs' scenario."""
    import copy

    from ..scenario.schema import dump_scenario

    s = copy.deepcopy(scenario)
    s.name = f"{scenario.name}_identified"
    s.robot.urdf, s.robot.plant_urdf = urdf.name, ""
    s.hardware.control_period = control_period
    s.joint_friction.viscous = [float(f"{x:.6g}") for x in theta[VISCOUS]]
    s.joint_friction.coulomb = [float(f"{x:.6g}") for x in theta[COULOMB]]
    return ("# The identified arm: `--scenario THIS_FILE`, `base: THIS_FILE` in a scenario, or its robot.urdf\n"
            "# and joint_friction keys in one's own.\n" + dump_scenario(s))


def _control_period(run_dir, scenario) -> float:
    """The control period of the scenario a run was made from: an excitation's run folder ran in
    one process (0) and keeps its scenario's in metrics.json (`scenario_control_period`)."""
    metrics = Path(run_dir) / "metrics.json"
    if scenario.hardware.control_period == 0 and metrics.is_file():
        return float(json.loads(metrics.read_text()).get("scenario_control_period", 0.0))
    return scenario.hardware.control_period


def _plot(path: Path, regressor, data, models) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    W = regressor.stack(data.q, data.qdot, data.qddot)
    fig, axes = plt.subplots(NUM_JOINTS, 1, figsize=(9, 11), sharex=True)
    k = np.arange(len(data))
    for j, ax in enumerate(axes):
        ax.plot(k, data.tau[:, j], "k", lw=1.4, label="measured")
        for name in ("consistent", "prior"):
            ax.plot(k, np.asarray(models[name](W)).reshape(-1, NUM_JOINTS)[:, j], lw=0.9, label=name)
        ax.set_ylabel(f"tau{j + 1} [N m]")
    axes[0].legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("sample (held out)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


__all__ = ["run_identify"]
