"""Every example runs, shortened, as a user would run it, so that none of them rots."""

import os
import re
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
    "identify_arm.py": ["--duration", "4", "--task-duration", "0.3"],
    "split_run.py": ["--duration", "0.3", "--lcm", "udpm://239.255.76.67:7742?ttl=0"],
    "own_driver.py": ["--duration", "0.3", "--lcm", "udpm://239.255.76.67:7744?ttl=0"],
}
IN_A_NETWORK_OF_ITS_OWN = ("split_run.py", "own_driver.py")
"""Examples that send LCM across processes: run in a private network namespace (`unshare -rn`,
lo up, the multicast route on it), where no packet leaves the machine."""


def test_every_example_has_a_short_form():
    assert {p.name for p in EXAMPLES} == set(SHORT)


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    args = SHORT[script.name]
    if script.name in ("paper_task.py", "compare.py", "uncertainty.py", "surface_task.py", "trials.py",
                       "identify_arm.py", "split_run.py", "own_driver.py"):
        args = args + ["--out", str(tmp_path)]
    env = dict(os.environ, PYTHONPATH=str(REPO), MPLBACKEND="Agg")
    command = [sys.executable, str(script), *args]
    if script.name in IN_A_NETWORK_OF_ITS_OWN:
        command = ["unshare", "-rn", "sh", "-c", 'ip link set lo up && ip route add 224.0.0.0/4 dev lo && exec "$@"',
                   "sh", *command]
    r = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "eps_s" in r.stdout or "eps_s" in r.stdout.replace(" ", "")
    if script.name == "split_run.py":  # what it shows: lockstep changes nothing
        q_diff, lambda_diff = re.search(r"differs by at most (\S+) rad, lambda by (\S+) N", r.stdout).groups()
        assert float(q_diff) < 1e-9 and float(lambda_diff) < 1e-9, r.stdout
