"""A run's folder, read back: its log (log.npz, or a killed run's checkpoints) and the scenario it
logged (meta.scenario_yaml), for trials, warm starts, plots, reports and replays.

In a run folder one name has one meaning: the simulated arm's truth under the names `simulate`
uses (`t`, `plant_state`, `lambda`, ...), what a sensor or the wire reported under `measured.*`
(with its own clock `measured.t`). A log that knows its arm only by what a wire reported (an
imported LCM recording) is drawn and measured through `signals_of`: its measured samples under
the usual names, marked `meta.signals` = "measured"."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..common import plugins
from ..scenario.schema import scenario_from_text
from .checkpoint import load_checkpoint


def load_run(run_dir_or_log) -> dict[str, np.ndarray]:
    """A run's log: the folder written by `simulate(..., out_dir=DIR)` (or, for a run that was
    killed, its checkpoints), its log.npz, or a dict."""
    if isinstance(run_dir_or_log, dict):
        return run_dir_or_log
    path = Path(run_dir_or_log)
    if path.is_dir():
        if not (path / "log.npz").is_file():  # a run that was killed: its checkpoints
            log = load_checkpoint(path)
            if log is not None:
                return log
        path = path / "log.npz"
    if not path.is_file():
        raise FileNotFoundError(f"no run log at '{path}': give the --out folder of `scorbot-drake simulate`")
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


MEASURED_AS = {"lambda": "measured.lambda", "F_E": "measured.F_E", "wrench_D_W": "measured.wrench_D_W",
               "controller.actuation": "measured.command"}
"""The signals' usual names of what the wire reported (`plant_state` is [measured.q, measured.qdot])."""


def as_signals(log: dict) -> dict:
    """A log whose arm is known only by what the wire reported (`measured.*`, with `reference.*`
    at measured.t), under the signals' usual names, so that the figures and the plots read it as
    any run's; the other entries (meta.*) kept."""
    out = {key: value for key, value in log.items() if not key.startswith("measured.")}
    out["t"] = log["measured.t"]
    out["plant_state"] = np.hstack([log["measured.q"], log["measured.qdot"]])
    out.update({name: log[key] for name, key in MEASURED_AS.items() if key in log})
    return out


def measured_only(log: dict) -> bool:
    """Whether a run folder's log knows its arm only by what a wire reported (an imported LCM log)."""
    return "measured.q" in log and "measured.t" in log and "plant_state" not in log


def signals_of(log: dict) -> dict:
    """The log to draw and measure: as it is, or for a measured-only log `as_signals` of it."""
    if not measured_only(log):
        return log
    out = as_signals(log)
    out["meta.signals"] = np.array("measured")
    return out


def logged_scenario(log):
    """The scenario a run logged as YAML text (meta.scenario_yaml), or None."""
    text = log.get("meta.scenario_yaml")
    if text is None:
        return None
    plugins.load_files([tuple(row) for row in log.get("meta.plugin_modules", [])])  # kinds of one's own, if any
    return scenario_from_text(str(text))
