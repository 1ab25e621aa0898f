"""Live viewing in Meshcat: a run drawn as it runs, and a saved run played again.

    scorbot-drake simulate --scenario paper --meshcat   # paced to real time; the page stays open
    scorbot-drake replay out/paper                      # a saved run, looped, in the browser

Meshcat is Drake's browser viewer: `start_meshcat` starts its server (the page's URL is printed)
and the page shows what the diagram draws into it. `add_meshcat_visualizers` draws the station's
illustration geometry and the contact forces (Drake's ContactVisualizer: the hydroelastic force
at the tool, 5 mm per newton as in the report) as the simulator publishes. A live run is
recorded as it goes, and once it ends the recording is published, so the page can play it again
with the animation controls in its panel. `replay_run` draws a saved run's log (report.py's
replay, in a live Meshcat rather than a static page). `keep_open` waits for Enter or Ctrl-C
before the process, and with it the page's server, ends.
"""

from __future__ import annotations

import sys
from pathlib import Path


def replay_run(run_dir, meshcat, fps: float = 30.0) -> float:
    """Plays the saved run in run_dir (simulate's --out) in meshcat, looped; returns its
    length in simulated seconds."""
    from ..runs.run_folder import load_run, logged_scenario, signals_of
    from .report import record_replay

    log = signals_of(load_run(run_dir))
    scenario = logged_scenario(log)
    if scenario is None or not len(log.get("t", [])):
        raise FileNotFoundError(f"'{run_dir}' holds no logged run with its scenario: give the --out folder of "
                                "`scorbot-drake simulate`")
    record_replay(scenario, log, meshcat, fps)
    return float(log["t"][-1])


def keep_open(meshcat, stdin=None, stream=None) -> str:
    """Waits for Enter (or Ctrl-C, or the end of stdin) with the page open; returns which."""
    stdin, stream = stdin or sys.stdin, stream or sys.stdout
    stream.write(f"  Meshcat at {meshcat.web_url()}: press Enter (or Ctrl-C) to close it\n")
    stream.flush()
    try:
        line = stdin.readline()
    except KeyboardInterrupt:
        return "Ctrl-C"
    return "Enter" if line else "the end of input"


def run_folder(path) -> Path:
    """A run folder to replay: path itself, or for a comparison's folder its first run."""
    path = Path(path)
    if (path / "log.npz").is_file() or (path / "metrics.json").is_file():
        return path
    runs = sorted(p.parent for p in path.glob("*/metrics.json"))
    if not runs:
        raise FileNotFoundError(f"no run in '{path}': give the --out folder of `scorbot-drake simulate`")
    return runs[0]
