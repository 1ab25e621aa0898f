"""Learning across trials: the task repeated, each trial starting from what the last one learned.

A learning controller on a real arm repeats its task, and what users ask is what its second
trial looks like. `run_trials(scenario, controller, n, out_dir)` runs the task n times: trial 1
from the controller's own initial state (a cold start, the paper's protocol) or from a saved
run's learned state (`warm_start`), and trial k+1 from trial k's learned state (the log's
`meta.learned_state`: the weights, a_hat, the force integral), with the arm and the task reset.
Each trial is a complete run folder, out_dir/trial-k. out_dir/trials.json holds each trial's
figures of merit with its laps', and out_dir/trials.png the learning curve.

`learned_state_from(run_dir, scenario, controller)` reads a saved run's learned state. It refuses
one of another controller, another compensator configuration (any key of a controller.SECTION)
or another task (any key of task, surface, tip), naming the first difference; the law's gains
(controller.Lambda, K_D, K_F ...) and the rest of the world may differ.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from ..common.checks import ScenarioError
from ..scenario.schema import Scenario, load_scenario
from .run_folder import load_run, logged_scenario

TASK_SECTIONS = ("task", "surface", "tip")
"""The scenario's sections that make the task: a learned state is refused across them."""


def flat_keys(obj, prefix: str = "") -> dict:
    """A config as {dotted key: value}, a tagged section's kind as KEY.kind."""
    if not dataclasses.is_dataclass(obj):
        return {prefix: obj.tolist() if isinstance(obj, np.ndarray) else obj}
    out = {f"{prefix}.kind": type(obj).__name__} if prefix else {}
    for f in dataclasses.fields(obj):
        out.update(flat_keys(getattr(obj, f.name), f"{prefix}.{f.name}" if prefix else f.name))
    return out


def _learning_keys(scenario: Scenario) -> dict:
    """The keys a learned state depends on: the task's and the compensators' sections."""
    keys = flat_keys(scenario)
    sections = {f.name for f in dataclasses.fields(scenario.controller)
                if dataclasses.is_dataclass(getattr(scenario.controller, f.name))}
    return {k: v for k, v in keys.items() if k.split(".")[0] in TASK_SECTIONS
            or (k.startswith("controller.") and k.split(".")[1] in sections and not k.endswith(".kind"))}


def learned_state_from(run_dir, scenario: Scenario, controller: str) -> np.ndarray:
    """The learned state of the saved run in run_dir, for a run of controller on scenario."""
    run_dir = Path(run_dir)
    try:
        log = load_run(run_dir)
    except FileNotFoundError as e:
        raise ScenarioError(f"--warm-start: {e}") from None
    if "meta.learned_state" not in log:
        raise ScenarioError(f"--warm-start {run_dir}: its log holds no learned state (written by an older version)")
    theirs = str(log.get("meta.controller", ""))
    if theirs != controller:
        raise ScenarioError(f"--warm-start {run_dir}: its controller is {theirs}, this run's {controller}")
    saved = logged_scenario(log)
    if saved is None:
        raise ScenarioError(f"--warm-start {run_dir}: its log holds no scenario to compare with")
    mine, old = _learning_keys(scenario), _learning_keys(saved)
    for key in sorted(set(mine) | set(old)):
        if mine.get(key) != old.get(key):
            raise ScenarioError(f"--warm-start {run_dir}: {key} is {mine.get(key, '(absent)')!r} here and "
                                f"{old.get(key, '(absent)')!r} in that run: a learned state carries over only to "
                                "the same controller on the same task")
    return np.asarray(log["meta.learned_state"], float)


def _trial_row(k: int, m: dict) -> dict:
    row = {"trial": k, "start": m.get("start"), "status": m["status"], "stopped_at": m.get("stopped_at")}
    for key in ("eps_s", "eps_lambda", "rms_lambda_err_after_ramps", "eps_s_after_landing",
                "eps_lambda_after_landing"):
        row[key] = m.get(key)
    row["laps"] = m.get("laps", [])
    return row


def run_trials(scenario: Scenario | str, controller: str = "neural", trials: int = 2, out_dir=None,
               duration: float | None = None, progress: bool = False, warm_start=None, on_trial=None) -> list[dict]:
    """Runs the task `trials` times, each trial from the last one's learned state (trial 1: cold,
    or from the saved run warm_start); returns each trial's metrics. With out_dir: out_dir/trial-k
    (complete run folders), out_dir/trials.json and out_dir/trials.png. on_trial(k, metrics) is
    called after each trial. A trial that does not complete ends the series there."""
    import tempfile

    from .simulate import simulate

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if not (isinstance(trials, int) and trials >= 1):
        raise ScenarioError(f"trials = {trials!r} is out of range: allowed an integer >= 1")
    state = learned_state_from(warm_start, scenario, controller) if warm_start is not None else None
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(out_dir) if out_dir is not None else Path(tmp)
        results = []
        for k in range(1, trials + 1):
            folder = root / f"trial-{k}"
            m = simulate(scenario, controller=controller, out_dir=folder, duration=duration, progress=progress,
                         learned_state=state)
            m["trial"] = k
            if out_dir is None:
                m.pop("out_dir", None)
            results.append(m)
            if on_trial is not None:
                on_trial(k, m)
            if m["status"] != "completed":
                break
            state = np.load(folder / "log.npz")["meta.learned_state"]
        if out_dir is not None:
            write_trials(root, scenario, controller, results, warm_start)
    return results


def write_trials(root: Path, scenario: Scenario, controller: str, results: list[dict], warm_start=None) -> None:
    """out_dir/trials.json (views/studies.py draws its learning curve, trials.png)."""
    summary = {"scenario": scenario.name, "controller": controller,
               "first_start": str(warm_start) if warm_start is not None else "cold",
               "paper_figures_apply": bool(results and results[0].get("paper_figures_apply")),
               "trials": [_trial_row(m["trial"], m) for m in results]}
    (root / "trials.json").write_text(json.dumps(summary, indent=2) + "\n")
