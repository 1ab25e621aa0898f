"""When the paper's figures describe a run: the paper's own task (its surface, tip, path, force
profile and timing, as scenarios/paper.yaml has them; the gains and the rest may differ) run to
its end. A 3 s run, another path or a stepped force on a tilted plane is not what the paper's
0.0363 rad/s and 0.0667 N measured, and nothing shows them beside it (common/paper.py).
"""

from __future__ import annotations

import dataclasses

from ..scenario.schema import load_scenario
from ..task.reference import run_duration


def _section(x):
    return type(x).__name__, dataclasses.asdict(x)


def paper_figures_note(scenario, t_end: float, status: str = "completed") -> str | None:
    """None when the paper's figures describe a run of scenario that ran to t_end with status;
    else why they do not, in a few words."""
    paper = load_scenario("paper")
    differ = [k for k in ("surface", "tip", "task") if _section(getattr(scenario, k)) != _section(getattr(paper, k))]
    if differ:
        return f"not the paper's task (its {' and '.join(differ)} differ)"
    whole = run_duration(scenario)
    if status != "completed":
        return f"the run {status} at t = {t_end:.3f} s of the task's {whole:g} s"
    if t_end < whole - 1e-9:
        return f"the first {t_end:g} s of the task's {whole:g} s"
    return None
