"""A run's folder, read back: its log (log.npz, or a killed run's checkpoints) and the scenario it
logged (meta.scenario_yaml), for trials, warm starts, plots, reports and replays."""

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


def logged_scenario(log):
    """The scenario a run logged as YAML text (meta.scenario_yaml), or None."""
    text = log.get("meta.scenario_yaml")
    if text is None:
        return None
    plugins.load_files([tuple(row) for row in log.get("meta.plugin_modules", [])])  # kinds of one's own, if any
    return scenario_from_text(str(text))
