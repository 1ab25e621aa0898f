"""What a new user meets first: a mistake refused in one line that says what to do, before any
set-up, and nothing left behind by a run that never started.

Pinned: an empty scenario file is refused, naming `base: paper`; a point out of reach is measured
from the shoulder joint and the message gives the nearest point within reach at the same height,
which the arm does reach; a run refused for reach leaves no output folder; an output folder that
cannot be made or written, and a run length that is not positive, are refused before the run's
header is printed, in the project's words.
"""

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.scenario.schema import load_scenario

REPO = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "scorbot_drake.cli"]


def cli(*args, cwd=None):
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=300, cwd=cwd,
                          env=dict(os.environ, MPLBACKEND="Agg"))


@pytest.mark.parametrize("text", ["", "# only a comment\n", "{}\n"])
def test_an_empty_scenario_file_is_refused_naming_the_way_to_the_defaults(tmp_path, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=r"empty.yaml: the file has no keys: write `base: paper`"):
        load_scenario(path)


def test_the_cli_refuses_an_empty_scenario_in_one_line(tmp_path):
    (tmp_path / "empty.yaml").write_text("")
    r = cli("simulate", "--scenario", str(tmp_path / "empty.yaml"), "--duration", "0.01")
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "base: paper" in r.stderr


@pytest.mark.parametrize("point", [(0.9, 0.0, 0.0), (0.3, 0.4, 0.0)])
def test_out_of_reach_is_measured_from_the_shoulder_and_names_the_nearest_point_within_reach(point):
    kin = ConstraintKinematics.from_scenario(load_scenario("paper"))
    with pytest.raises(ValueError) as e:
        kin.task_ik(np.array(point), -math.pi / 2)
    message = str(e.value)
    assert "from the shoulder joint" in message and "0.349 m above the base" in message
    (near,) = re.findall(r"nearest point within reach at that height is \(([-\d.]+), ([-\d.]+), ([-\d.]+)\) m", message)
    near = np.array([float(v) for v in near])
    assert near[2] == point[2] and math.atan2(near[1], near[0]) == pytest.approx(math.atan2(point[1], point[0]), abs=1e-3)
    q = kin.task_ik(near, -math.pi / 2)  # within reach: no error
    assert np.all(np.isfinite(q))
    assert np.hypot(*near[:2]) > 0.4  # the arm's edge at the table, not a point near the base


def test_a_height_out_of_reach_says_so():
    kin = ConstraintKinematics.from_scenario(load_scenario("paper"))
    with pytest.raises(ValueError, match=r"no point at z = 1.0000 m is within reach"):
        kin.task_ik(np.array([0.4, 0.0, 1.0]), -math.pi / 2)


def test_a_run_refused_for_reach_leaves_no_output_folder(tmp_path):
    out = tmp_path / "deep" / "run"
    r = cli("simulate", "--scenario", "paper", "--set", "task.path=!Circle {center: [0.9, 0.0]}",
            "--duration", "0.05", "--out", str(out))
    assert r.returncode == 2 and "out of reach" in r.stderr
    assert not out.exists() and not out.parent.exists()


def test_an_output_folder_that_cannot_be_made_is_refused_before_the_header(tmp_path):
    (tmp_path / "a_file").write_text("")
    r = cli("simulate", "--scenario", "paper", "--duration", "0.05", "--out", str(tmp_path / "a_file" / "run"))
    assert r.returncode == 2 and r.stdout == ""
    assert "cannot create the folder" in r.stderr and "a_file' is a file" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in any folder")
def test_an_output_folder_without_permission_is_refused_before_the_header(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    r = cli("simulate", "--scenario", "paper", "--duration", "0.05", "--out", str(locked / "run"))
    assert r.returncode == 2 and r.stdout == "" and "cannot create the folder (no permission" in r.stderr


@pytest.mark.parametrize("command", ["simulate", "compare"])
def test_a_run_length_that_is_not_positive_is_refused_before_the_header(command, tmp_path):
    r = cli(command, "--scenario", "paper", "--duration", "-1", "--out", str(tmp_path / "out"))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == "scorbot-drake: error: --duration -1 is out of range: allowed a number > 0 [s]"
    assert not (tmp_path / "out").exists()


def test_the_papers_figures_describe_only_the_papers_task_run_whole():
    from scorbot_drake.runs.paper_task import paper_figures_note
    from scorbot_drake.scenario.schema import with_overrides

    paper = load_scenario("paper")
    assert paper_figures_note(paper, 21.0) is None
    assert paper_figures_note(load_scenario("tuned"), 21.0) is None  # other gains, the same task
    assert paper_figures_note(paper, 3.0) == "the first 3 s of the task's 21 s"
    assert paper_figures_note(paper, 12.5, "failed") == "the run failed at t = 12.500 s of the task's 21 s"
    assert paper_figures_note(load_scenario("incline"), 21.0).startswith("not the paper's task (its surface")
    stepped = with_overrides(load_scenario("paper"), ["task.force_profile=!Steps {levels: [8, 12], times: [0, 10]}"])
    assert paper_figures_note(stepped, 21.0) == "not the paper's task (its task differ)"


def test_a_short_run_shows_no_papers_figures_and_says_why(tmp_path):
    r = cli("simulate", "--scenario", "paper", "--duration", "0.3", "--out", str(tmp_path / "run"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert "paper:" not in r.stdout and "0.0363" not in r.stdout
    assert "the paper's figures: not shown, the first 0.3 s of the task's 21 s" in r.stdout
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["paper_figures_apply"] is False and m["paper_figures_note"] == "the first 0.3 s of the task's 21 s"
    html = (tmp_path / "run" / "report.html").read_text()
    assert "0.0363" not in html and "not shown: the first 0.3 s of the task" in html


def test_a_surface_half_inside_the_table_is_warned_of():
    from scorbot_drake.scenario.schema import with_overrides
    from scorbot_drake.task.validation import validate_reference

    s = with_overrides(load_scenario("ball"), ["surface.center=[0.35, 0.0, 0.0]"])  # a sphere centred on the top
    with pytest.warns(UserWarning, match=r"the sphere's solid has its centre at z = 0.0000 m, at or below the table"):
        validate_reference(s, dt=0.05)


def test_a_path_that_puts_the_tool_into_the_table_is_refused():
    from scorbot_drake.scenario.schema import with_overrides
    from scorbot_drake.task.validation import validate_reference

    s = with_overrides(load_scenario("incline"), ["surface.point=[0.35, 0.0, -0.01]"])  # the fall line dips below
    with pytest.raises(ScenarioError, match=r"reference at t = \d+\.\d+ s: the tool would go into the table: its "
                                            r"lowest point \(D at .*\) is \d+\.\d mm below the table's top"):
        validate_reference(s, dt=0.01)


def test_the_shipped_surface_scenarios_neither_warn_nor_touch_the_table():
    import warnings

    from scorbot_drake.task.validation import validate_reference

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning would fail here
        for name in ("incline", "pipe", "ball"):
            s = load_scenario(name)
            lowest = validate_reference(s, dt=0.05)["p_D_d"][:, 2] - s.tip.rho
            assert lowest.min() > s.table.top_z + 0.01, name  # the tool stays 1 cm and more above the table


def test_the_touchdown_figures_are_measured_against_the_force_at_touchdown_under_a_stepped_profile():
    """A stepped force (8 N, then 12 N) after a guarded touch: the touch peaks at 2.04 N against the
    guard's 1 N target. Its figures are the touch's (peak 2.04 N, excess 1.04 N, overshoot 104% of
    the 1 N target), not the later ramp to 8 N nor the 12 N level, and the settling is timed within
    the first level's hold, not at the step to 12 N."""
    from types import SimpleNamespace

    from scorbot_drake.runs.metrics import touchdown_figures
    from scorbot_drake.task.ramps import smoothstep

    dt = 1e-3
    t = np.arange(0.0, 16.0 + dt / 2, dt)
    plan = SimpleNamespace(t_touch=5.0, t_track_end=15.0, lift=0.0)
    ramp, t_step = 1.0, 10.0
    lam_d = np.where(t < plan.t_touch, 1.0, 1.0 + 7.0 * smoothstep((t - plan.t_touch) / ramp)[0])
    lam_d = np.where(t >= t_step, 8.0 + 4.0 * smoothstep((t - t_step) / ramp)[0], lam_d)
    t_c = 4.9
    lam = np.where(t < t_c, 0.0, lam_d)
    spike = (t >= t_c) & (t < t_c + 0.05)
    lam = np.where(spike, 1.0 + 1.04 * np.sin(np.pi * (t - t_c) / 0.05), lam)  # the touch: 2.04 N at its top
    late = (t > 6.0) & (t < 6.3)  # a wobble off the 8 N level, 0.9 N (beyond its 10%), until 6.3 s
    lam = np.where(late, lam + 0.9, lam)
    lam = np.where((t >= t_step + 0.01) & (t < t_step + 0.5), lam - 2.0, lam)  # the step lags: not the touchdown's
    m = touchdown_figures(t, lam, lam_d, plan, contact_force=0.5, ramp_time=ramp)
    assert m["touchdown_time"] == pytest.approx(t_c + dt, abs=1.5 * dt)
    assert m["touchdown_target_force"] == pytest.approx(1.0)
    assert m["touchdown_peak_force"] == pytest.approx(2.04, abs=1e-3)
    assert m["touchdown_excess_force"] == pytest.approx(1.04, abs=1e-3)
    assert m["touchdown_overshoot"] == pytest.approx(1.04, abs=1e-3)  # of the 1 N target, not of 8 or 12 N
    assert m["touchdown_settle_time"] == pytest.approx(6.3 - dt - m["touchdown_time"], abs=1.5 * dt)


def test_the_documented_pressing_controller_presses_along_the_normal(tmp_path):
    """examples/pressing_controller.py, a plain LeafSystem built by its factory from what the
    station gives it (the scenario and the constraint's kinematics), named on the command line as
    FILE.py:FUNCTION: after the force ramp it holds the 10 N within 0.5 N on average, in contact."""
    r = cli("simulate", "--scenario", "paper", "--controller", str(REPO / "examples" / "pressing_controller.py:make"),
            "--duration", "1.6", "--out", str(tmp_path / "run"), "--quiet", "--no-report")
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["status"] == "completed" and m["errors_from"] == "station"
    assert abs(m["mean_lambda_err_after_ramp"]) < 0.5 and m["min_lambda_after_ramp"] > 8.0
    assert m["eps_s"] < 0.1
