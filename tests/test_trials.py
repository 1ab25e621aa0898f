"""Learning across trials and warm starts (scorbot_drake/trials.py, `simulate --trials N`,
`--warm-start RUN_DIR`), and the landing's figures (metrics.landing_figures).

Pinned: a run's log carries the controller's learned state at its end, and a run started from it
begins there to the bit; trial k+1 starts from trial k's learned state with the arm and the task
reset; each trial is a complete run folder, with trials.json, the learning curve and a report
over all of them; a learned state is refused, naming the difference, for another controller or
another task, and taken across other gains; the landing's figures equal their definitions on
arrays built by hand.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.runs.metrics import CONTACT_FORCE, LANDING, landing_figures, rms
from scorbot_drake.runs.run_folder import load_run
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.runs.trials import learned_state_from, run_trials
from scorbot_drake.scenario.schema import load_scenario

CLI = [sys.executable, "-m", "scorbot_drake.cli"]


def test_landing_figures_are_their_definitions():
    t = np.arange(0, 2.0, 0.001)
    lam = np.where(t < 0.3, 0.0, 10.0)  # touches at 0.3 s
    lam_err = np.where(t < 0.6, 4.0, 0.1)
    L_s = np.where(t < 0.5, 1.0, 0.01)
    m = landing_figures(t, lam, L_s, lam_err)
    t_c = t[np.argmax(lam > CONTACT_FORCE)]
    assert m["first_contact_time"] == pytest.approx(0.3)
    after = t > t_c + LANDING
    assert m["eps_s_after_landing"] == rms(L_s[after])
    assert m["eps_lambda_after_landing"] == rms(lam_err[after])
    assert m["landing_share_of_eps_lambda"] == pytest.approx(np.sum(lam_err[~after] ** 2) / np.sum(lam_err**2))
    never = landing_figures(t, np.zeros_like(t), L_s, lam_err)  # no contact: no landing to speak of
    assert list(never) == ["figures_absent"]  # none of the four, each with why
    assert set(never["figures_absent"]) == {"first_contact_time", "eps_s_after_landing", "eps_lambda_after_landing",
                                            "landing_share_of_eps_lambda"}
    assert never["figures_absent"]["first_contact_time"] == "no contact: lambda never rose above 0.5 N"


def test_the_paper_run_lands_in_its_first_samples_and_the_landing_carries_its_share(tmp_path):
    m = simulate(load_scenario("paper"), controller="neural_force", duration=2.0)
    assert m["first_contact_time"] < 0.01  # the paper's task starts on the table
    assert 0.3 < m["landing_share_of_eps_lambda"] < 1.0  # the cold landing dominates the force error
    assert m["eps_lambda_after_landing"] < m["eps_lambda"]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    out = tmp_path_factory.mktemp("warm") / "run"
    m = simulate(load_scenario("paper"), controller="neural", duration=0.4, out_dir=out)
    assert m["status"] == "completed" and m["start"] == "cold"
    return out


def test_a_run_started_from_a_learned_state_begins_there_to_the_bit(saved, tmp_path):
    state = learned_state_from(saved, load_scenario("paper"), "neural")
    log = load_run(saved)
    np.testing.assert_array_equal(state, log["controller.compensator_state"][-1])
    assert np.linalg.norm(state) > 0.1  # it learned something in 0.4 s
    out = tmp_path / "warm"
    m = simulate(load_scenario("paper"), controller="neural", duration=0.2, out_dir=out, learned_state=state)
    assert m["start"] == "learned"
    np.testing.assert_array_equal(load_run(out)["controller.compensator_state"][0], state)


def test_a_learned_state_is_refused_for_another_controller_or_task_and_taken_across_gains(saved):
    s = load_scenario("paper")
    with pytest.raises(ScenarioError, match="its controller is neural, this run's rbf"):
        learned_state_from(saved, s, "rbf")
    s.task.path.radius = 0.04
    with pytest.raises(ScenarioError, match=r"task\.path\.radius is 0\.04 here and 0\.05 in that run"):
        learned_state_from(saved, s, "neural")
    s = load_scenario("paper")
    s.controller.neural.hidden = [10, 15, 15, 15, 9]
    with pytest.raises(ScenarioError, match=r"controller\.neural\.hidden"):
        learned_state_from(saved, s, "neural")
    s = load_scenario("paper")
    s.controller.K_D = [2.0] * 5  # the law's gains may differ
    assert learned_state_from(saved, s, "neural").shape == (69,)


def test_trial_two_starts_from_what_trial_one_learned(tmp_path):
    out = tmp_path / "trials"
    seen = []
    results = run_trials(load_scenario("paper"), "neural", trials=2, out_dir=out, duration=0.3,
                         on_trial=lambda k, m: seen.append(k))
    assert seen == [1, 2] and [m["start"] for m in results] == ["cold", "learned"]
    first, second = load_run(out / "trial-1"), load_run(out / "trial-2")
    np.testing.assert_array_equal(second["controller.compensator_state"][0], first["meta.learned_state"])
    np.testing.assert_array_equal(second["plant_state"][0], first["plant_state"][0])  # the arm reset
    np.testing.assert_array_equal(second["reference.q_d"], first["reference.q_d"])  # the task reset
    for k in (1, 2):
        assert (out / f"trial-{k}" / "metrics.json").is_file() and (out / f"trial-{k}" / "log.npz").is_file()
    summary = json.loads((out / "trials.json").read_text())
    assert [r["trial"] for r in summary["trials"]] == [1, 2] and summary["first_start"] == "cold"
    assert summary["trials"][1]["eps_s"] == results[1]["eps_s"]
    from scorbot_drake.views.studies import draw_study

    assert draw_study(out) == [out / "trials.png"] and (out / "trials.png").stat().st_size > 10_000


def test_cli_trials_and_a_refused_warm_start(tmp_path, saved):
    out = tmp_path / "cli"
    r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--trials", "2", "--duration", "0.2", "--out",
                              str(out), "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "trial 1 (cold): completed" in r.stdout and "trial 2 (learned): completed" in r.stdout
    page = (out / "report.html").read_text()
    assert "Learning across trials" in page and "trial-2" in page
    r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--controller", "pd", "--duration", "0.1",
                              "--warm-start", str(saved)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 2
    assert f"--warm-start {saved}: its controller is neural, this run's pd" in r.stderr
    r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--duration", "0.1", "--warm-start", str(saved),
                              "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and f"starting from the state {saved} learned" in r.stdout


def test_rbf_force_beats_the_papers_table_on_its_own_gains_by_trial_two(tmp_path):
    """The headline result, as a closed loop: on the paper preset (its gains, K_I = 0),
    rbf_force's lap 2 of a cold start and its whole trial 2 are both under half the paper's
    eps_s 0.0363 rad/s and eps_lambda 0.0667 N; the landing carries most of trial 1's force
    error; the weights stay bounded and the friction ratio is mu's."""
    first, second = run_trials(load_scenario("paper"), "rbf_force", trials=2, out_dir=tmp_path)
    assert first["status"] == second["status"] == "completed"
    lap2 = first["laps"][1]
    assert lap2["rms_L_s"] <= 0.018 and lap2["rms_lambda_err"] <= 0.033, lap2
    assert second["eps_s"] <= 0.018 and second["eps_lambda"] <= 0.033, (second["eps_s"], second["eps_lambda"])
    assert first["eps_lambda"] > 3 * second["eps_lambda"]  # the cold landing
    assert first["landing_share_of_eps_lambda"] > 0.9
    assert max(first["max_W_fro"], second["max_W_fro"]) < 20.0
    assert abs(second["mean_T_over_lambda_sliding"] - 0.2) < 0.02
