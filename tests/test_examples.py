"""Every example runs, shortened, as a user would run it, so that none of them rots."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((REPO / "examples").glob("*.py"))
SHORT = {
    "paper_task.py": ["--duration", "0.5"],
    "own_controller.py": ["--duration", "0.5"],
    "pressing_controller.py": ["--duration", "0.5"],
    "sweep.py": ["--duration", "0.3", "--values", "0", "100"],
    "compare.py": ["--duration", "0.3", "--seeds", "2"],
    "uncertainty.py": ["--duration", "0.2", "--samples", "2"],
    "surface_task.py": ["--duration", "1.5"],
    "trials.py": ["--duration", "0.3"],
}


def test_every_example_has_a_short_form():
    assert {p.name for p in EXAMPLES} == set(SHORT)


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    args = SHORT[script.name]
    if script.name in ("paper_task.py", "compare.py", "uncertainty.py", "surface_task.py", "trials.py"):
        args = args + ["--out", str(tmp_path)]
    env = dict(os.environ, PYTHONPATH=str(REPO), MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(script), *args], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "eps_s" in r.stdout or "eps_s" in r.stdout.replace(" ", "")
