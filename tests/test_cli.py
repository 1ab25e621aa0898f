"""The command line and the run's files, as a user meets them: a short run writes its log and
metrics, plots and the reference are drawn, bad input ends with one clear line before any
simulation, and a run that fails or is interrupted still writes the log it had."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from scorbot_drake.cli import main
from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.runs.simulate import simulate

REPO = Path(__file__).resolve().parent.parent


def test_short_simulate_writes_log_and_metrics(tmp_path, capsys):
    assert main(["simulate", "--scenario", "paper", "--duration", "0.3", "--out", str(tmp_path), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "eps_s" in out and "eps_lambda" in out
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("eps_s", "eps_lambda", "max_W_fro", "mean_T_over_lambda_sliding", "wall_time", "real_time_factor",
                "scenario", "status"):
        assert key in m, key
    # 0.3 s ends before the force ramp (1 s): what is measured after it is absent, with why, and no NaN
    assert "max_abs_lambda_err_after_ramp" not in m and not any(isinstance(v, float) and np.isnan(v) for v in m.values())
    assert m["figures_absent"]["max_abs_lambda_err_after_ramp"] == "the run ends before the force ramp does (t = 1 s)"
    assert "not measured: the run ends before the force ramp does (t = 1 s)" in out and "nan" not in out
    assert m["status"] == "completed" and m["scenario"] == "paper"
    log = np.load(tmp_path / "log.npz")
    assert log["t"].size == 301
    assert log["controller.compensator_state"].shape == (301, 69)
    # eps_s as SPEC section 7 defines it, from the logged L s.
    assert m["eps_s"] == pytest.approx(np.sqrt(np.mean(np.sum(log["controller.L_s"] ** 2, axis=1))), rel=1e-9)

    assert main(["plot", str(tmp_path), "--joint", "3"]) == 0
    for name in ("fig4_joint3.png", "fig5_force.png", "fig6_learning_joint3.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_reference_command(tmp_path):
    npz, png = tmp_path / "ref.npz", tmp_path / "fig3.png"
    assert main(["reference", "--scenario", "paper", "--out", str(npz), "--plot", str(png)]) == 0
    ref = np.load(npz)
    assert ref["t"][-1] == pytest.approx(21.0) and ref["q_d"].shape == (21001, 5)
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["simulate", "--scenario", "papr"], "scenario 'papr' not found"),
        (["simulate", "--controller", "nueral", "--duration", "0.1"], "unknown controller 'nueral'"),
        (["simulate", "--out", "/proc/forbidden/run", "--duration", "0.1"], "cannot create the folder"),
        (["simulate", "--duration", "-1"], "duration"),
        (["plot", "/nonexistent/run"], "no run log"),
        (["sweep", "--vary", "table.muu=0:1"], "'muu' is not a field of table"),
    ],
)
def test_bad_input_ends_with_one_clear_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


@pytest.mark.parametrize(
    "yaml, message",
    [
        ("controller: {K_DD: [1, 1, 1, 1, 1]}\n", "controller.K_DD"),  # a misspelt key
        ("task: {path: !Circle {center: [0.9, 0.0]}}\n", "out of reach"),  # a circle off the table's reach
        ("table: {mu: 3.0}\n", "table.mu"),
    ],
)
def test_bad_scenario_ends_with_one_line_before_any_simulation(tmp_path, capsys, yaml, message):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml)
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (out / "log.npz").exists()  # refused before the run


def test_compare_refuses_an_unknown_controller_in_one_line(tmp_path, capsys):
    assert main(["compare", "--controllers", "neural", "nerual", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown controller 'nerual'" in err[0]
    assert not (tmp_path / "c" / "compare.json").exists()


def test_bad_yaml_value_names_key(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {K_D: [1, 1, 0, 1, 1]}\n")
    assert main(["simulate", "--scenario", str(bad)]) == 2
    assert "controller.K_D[2] = 0" in capsys.readouterr().err


def test_failed_run_keeps_its_log(tmp_path):
    """A controller of one's own whose f_hat turns NaN at t = 0.2 s: the plant refuses the
    actuation, the run stops there, and the log up to there is written with the reason."""
    from scorbot_drake.control import Compensator, HybridForceController, effort_limits
    from scorbot_drake.model.kinematics import ConstraintKinematics
    from scorbot_drake.scenario.schema import load_scenario

    class BreaksAtPointTwo(Compensator):
        def evaluate(self, state, sig, kinematics):
            return np.full(5, np.nan if sig.t > 0.2 else 0.0), np.zeros(0)

    s = load_scenario("paper")
    kin = ConstraintKinematics.from_scenario(s)
    controller = HybridForceController(kin, s.controller, BreaksAtPointTwo(), effort_limits(kin.plant))
    m = simulate(s, controller, out_dir=tmp_path, duration=1.0)
    assert m["status"] == "failed"
    assert 0.2 <= m["stopped_at"] < 0.25
    assert "NaN" in m["reason"] or "finite" in m["reason"]
    log = np.load(tmp_path / "log.npz")
    assert log["t"].size >= 200 and log["t"][-1] <= m["stopped_at"] + 1e-9
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "failed"


def test_interrupted_run_keeps_its_log(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "scorbot_drake.cli", "simulate", "--scenario", "paper", "--out", str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO,
    )
    # Wait for the run to be under way (off a terminal the progress is a line a simulated second),
    # then press Ctrl-C.
    deadline = time.time() + 60
    seen = ""
    while time.time() < deadline and "1.00/" not in seen:
        seen += proc.stderr.read(1)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert "interrupted" in err
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "interrupted" and 0.4 < m["stopped_at"] < 21.0
    assert np.load(tmp_path / "log.npz")["t"].size > 400


def test_a_scenario_in_the_old_flat_form_runs_with_one_warning_line(tmp_path, capsys):
    old = tmp_path / "old.yaml"
    old.write_text("task: {radius: 0.04}\n")
    assert main(["reference", "--scenario", str(old), "--out", str(tmp_path / "ref.npz")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "task.path: !Circle {radius: 0.04}" in err[0], err


def test_the_cli_says_what_it_saves_and_refuses_a_bad_controller_before_making_a_folder(tmp_path, capsys):
    assert main(["simulate", "--duration", "0.02", "--quiet"]) == 0
    assert "nothing saved: give --out DIR" in capsys.readouterr().out
    for command in (["simulate", "--controller", "nope"], ["compare", "--controllers", "nope"],
                    ["sweep", "--vary", "table.mu=0.1:0.3", "--controllers", "nope"]):
        out = tmp_path / command[0]
        assert main(command + ["--out", str(out)]) == 2
        assert "unknown controller 'nope'" in capsys.readouterr().err and not out.exists()


def test_version_and_a_report_without_replay_says_it_replaced_the_full_one(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.startswith("scorbot-drake ")
    run = tmp_path / "run"
    assert main(["simulate", "--duration", "0.05", "--out", str(run), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["report", str(run), "--no-replay"]) == 0
    out = capsys.readouterr().out
    assert "replaced" in out and "without the 3D replay" in out


def test_press_refuses_a_scenario_that_is_not_the_pad_on_the_table(capsys):
    assert main(["press", "--scenario", "ball", "--duration", "0.01"]) == 2
    assert "press holds the pad on the table only: scenario 'ball' has surface !Sphere" in capsys.readouterr().err


def test_set_overrides_keys_checked_as_a_file_s_and_the_papers_figures_only_for_its_task(tmp_path, capsys):
    from scorbot_drake.scenario.schema import load_scenario, with_overrides

    s = with_overrides(load_scenario("paper"), ["task.path.radius=0.04", "controller.K_D=[2, 2, 2, 2, 2]",
                                                 "tip=!Ball {radius: 0.012}"])
    assert s.task.path.radius == 0.04 and s.controller.K_D == [2.0] * 5 and s.tip.radius == 0.012
    assert s.task.path.center == [0.35, 0.0]  # the rest of the section as it was
    with pytest.raises(ScenarioError, match=r"--set: unknown key 'task\.path\.raduis'"):
        with_overrides(s, ["task.path.raduis=0.04"])
    with pytest.raises(ScenarioError, match=r"--set: .*controller\.K_F = -1\.0 is out of range"):
        with_overrides(s, ["controller.K_F=-1"])
    with pytest.raises(ScenarioError, match="write KEY=VALUE"):
        with_overrides(s, ["task.laps"])
    assert main(["simulate", "--duration", "0.02", "--quiet"]) == 0
    out = capsys.readouterr().out  # the paper's task, but not whole: no yardstick either
    assert "paper:" not in out and "the paper's figures: not shown, the first 0.02 s of the task's 21 s" in out
    assert main(["simulate", "--duration", "0.02", "--quiet", "--set", "task.lap_period=12"]) == 0
    assert "paper:" not in capsys.readouterr().out  # another task: the paper's figures are no yardstick
