"""The comparison: its jobs, its table, and a short real comparison in parallel processes,
with a run that blows up beside others that finish."""

import json

import numpy as np
import pytest

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.common.paper import PAPER
from scorbot_drake.runs.compare import compare, make_jobs, summarise, table_markdown
from scorbot_drake.scenario.schema import load_scenario, scenario_from_text
from scorbot_drake.views.studies import draw_study


def run(label, controller, status="completed", **figures):
    base = {"label": label, "controller": controller, "seed": None, "status": status, "stopped_at": 1.0, "reason": ""}
    base.update(figures)
    return base


def test_jobs_one_neural_run_per_seed_the_others_once(tmp_path):
    s = load_scenario("paper")
    s.controller.neural.seed = 7
    jobs = make_jobs(s, tmp_path, ["neural", "adaptive", "pd"], seeds=3, duration=1.0)
    assert [j.label for j in jobs] == ["neural_seed7", "neural_seed8", "neural_seed9", "adaptive", "pd"]
    assert [scenario_from_text(j.scenario_text).controller.neural.seed for j in jobs] == [7, 8, 9, 7, 7]
    assert all(j.out_dir == str(tmp_path / "runs" / j.label) for j in jobs)
    # Everything else of the scenario travels unchanged.
    back = scenario_from_text(jobs[4].scenario_text)
    assert back.controller.K_D == s.controller.K_D and back.table.mu == s.table.mu and back.name == "paper"


def test_summary_over_the_completed_runs_only():
    runs = [
        run("a", "neural", eps_s=0.1, eps_lambda=1.0, wall_time=3.0),
        run("b", "neural", eps_s=0.3, eps_lambda=2.0, wall_time=5.0),
        run("c", "neural", status="failed", eps_s=9.0, eps_lambda=9.0, wall_time=1.0),
    ]
    st = summarise(runs)
    assert st["runs"] == 3 and st["completed"] == 2
    assert st["eps_s"]["mean"] == pytest.approx(0.2)
    assert st["eps_s"]["std"] == pytest.approx(np.std([0.1, 0.3], ddof=1))
    assert (st["eps_s"]["min"], st["eps_s"]["max"]) == (0.1, 0.3)
    assert st["wall_time"]["mean"] == pytest.approx(4.0)
    assert "max_abs_lambda_err_after_ramp" not in st  # no run had it


def test_table_puts_the_paper_beside_ours_and_names_a_failure():
    failed = run("pd", "pd", status="failed", eps_s=2.0, eps_lambda=3.0)
    failed.update(stopped_at=1.234, reason="RuntimeError: controller input 'lambda' is not finite")
    result = {
        "scenario": "paper",
        "duration": 21.0,
        "paper": PAPER,  # what _result writes for the paper's task run whole
        "controllers": {
            "neural": {"runs": [run("n", "neural", eps_s=0.05, eps_lambda=0.5)]},
            "pd": {"runs": [failed]},
        },
    }
    for c in result["controllers"].values():
        c["summary"] = summarise(c["runs"])
    md = table_markdown(result)
    neural_row = next(line for line in md.splitlines() if line.startswith("| neural"))
    assert "0.0500" in neural_row and str(PAPER["neural"]["eps_s"]) in neural_row and "completed" in neural_row
    pd_row = next(line for line in md.splitlines() if line.startswith("| pd"))
    assert "failed at t = 1.234 s" in pd_row and "not finite" in pd_row
    short = dict(result, duration=3.0, paper=None, paper_figures_note="the first 3 s of the task's 21 s")
    md = table_markdown(short)
    neural_row = next(line for line in md.splitlines() if line.startswith("| neural"))
    assert str(PAPER["neural"]["eps_s"]) not in md and "| 0.0500 | - |" in neural_row
    assert "The paper's figures are not shown: the first 3 s of the task's 21 s." in md
    assert "| pd | 1 | - |" in pd_row  # a failed run's figures are not averaged in


def test_bad_arguments_are_refused_before_any_run(tmp_path):
    with pytest.raises(ScenarioError, match="unknown controller 'nerual': choose one of neural, adaptive, pd"):
        compare("paper", tmp_path, controllers=["neural", "nerual"])
    with pytest.raises(ScenarioError, match="seeds = 0 is out of range"):
        compare("paper", tmp_path, seeds=0)
    with pytest.raises(ScenarioError, match="duration = -1.0 is out of range"):
        compare("paper", tmp_path, duration=-1.0)
    assert not (tmp_path / "compare.json").exists()


BROKEN = """
import numpy as np
from scorbot_drake.control import Compensator, HybridForceController, effort_limits


class BreaksAtPointThree(Compensator):
    def evaluate(self, state, sig, kinematics):
        return np.full(5, np.nan if sig.t > 0.3 else 0.0), np.zeros(0)


def make(scenario, kinematics):
    return HybridForceController(kinematics, scenario.controller, BreaksAtPointThree(), effort_limits(kinematics.plant))
"""


def test_a_short_comparison_in_parallel_with_a_run_that_fails(tmp_path):
    """Two neural seeds, the adaptive controller, and a controller of one's own (FILE.py:FUNCTION)
    whose f_hat turns NaN at t = 0.3 s: it fails, the others finish, and the files say which and when."""
    (tmp_path / "broken.py").write_text(BROKEN)
    out = tmp_path / "out"
    result = compare("paper", out, controllers=["neural", "adaptive", f"{tmp_path}/broken.py:make"], seeds=2,
                     duration=0.6, workers=2)
    saved = json.loads((out / "compare.json").read_text())
    assert saved["scenario"] == "paper" and saved["duration"] == 0.6 and saved["seeds"] == 2
    assert list(saved["controllers"]) == ["neural", "adaptive", "broken.make"]
    neural = saved["controllers"]["neural"]
    assert [r["label"] for r in neural["runs"]] == ["neural_seed0", "neural_seed1"]
    assert all(r["status"] == "completed" for r in neural["runs"] + saved["controllers"]["adaptive"]["runs"])
    eps = [r["eps_s"] for r in neural["runs"]]
    assert eps[0] != eps[1]  # another D, another run
    assert all(0.0 < e < 0.5 for e in eps)
    assert neural["summary"]["completed"] == 2 and neural["summary"]["eps_s"]["min"] == min(eps)
    broken = saved["controllers"]["broken.make"]["runs"][0]
    assert broken["status"] == "failed", broken
    assert 0.3 <= broken["stopped_at"] < 0.31 and "NaN" in broken["reason"]
    assert saved["controllers"]["broken.make"]["summary"]["completed"] == 0
    md = (out / "compare.md").read_text()
    assert f"failed at t = {broken['stopped_at']:.3f} s" in md
    assert not (out / "compare.png").exists()  # the data only: views/studies.py draws it
    assert draw_study(out) == [out / "compare.png"] and (out / "compare.png").stat().st_size > 10_000
    for label in ("neural_seed0", "neural_seed1", "adaptive", "broken.make"):  # every run keeps its log
        with np.load(out / "runs" / label / "log.npz") as log:
            assert log["t"][-1] > 0.25
    assert result["controllers"]["neural"]["runs"][0]["eps_s"] == eps[0]


def test_the_papers_claim_neural_tracks_better_than_adaptive_without_dry_friction(tmp_path):
    """The paper's claim (its Section 5): with the joints' dry friction left out of the model, the
    neural controller's eps_s is below the adaptive one's. On the first 5 s of the paper task
    (the full 21 s measured 0.0635 against 0.125, README); the adaptive model starts at half the
    truth, the plant has the SPEC's Coulomb friction."""
    s = load_scenario("paper")
    assert min(s.joint_friction.coulomb) > 0  # the modelling error of the claim is there
    result = compare(s, tmp_path, controllers=["neural", "adaptive"], duration=5.0, workers=2)
    neural = result["controllers"]["neural"]["runs"][0]
    adaptive = result["controllers"]["adaptive"]["runs"][0]
    assert neural["status"] == adaptive["status"] == "completed"
    assert neural["eps_s"] < 0.85 * adaptive["eps_s"], (neural["eps_s"], adaptive["eps_s"])
    # Both still press on the table and track: neither comparison side is a broken run.
    assert adaptive["eps_s"] < 0.3 and adaptive["max_abs_lambda_err_after_ramp"] < 10.0


def test_a_comparison_of_trials_gives_the_cold_run_and_the_last_trial(tmp_path):
    """compare --trials 2: each run is two trials (runs/LABEL/trial-1, trial-2), the table gives
    trial 1 (cold, the paper's protocol) and trial 2; the PD, which learns nothing, repeats itself
    to the bit, and the neural network's trial 2 starts from what trial 1 learned."""
    result = compare(load_scenario("paper"), tmp_path, controllers=["neural", "pd"], duration=0.3, workers=2,
                     trials=2)
    assert result["trials"] == 2
    neural, pd = (result["controllers"][c]["runs"][0] for c in ("neural", "pd"))
    assert [r["start"] for r in neural["trials"]] == ["cold", "learned"]
    assert pd["eps_s_trial2"] == pd["eps_s"] and pd["eps_lambda_trial2"] == pd["eps_lambda"]
    assert neural["eps_s_trial2"] < 0.5 * neural["eps_s"]  # the start the first trial's learning gives
    for label in ("neural_seed0", "pd"):
        for k in (1, 2):
            assert (tmp_path / "runs" / label / f"trial-{k}" / "metrics.json").is_file()
    md = (tmp_path / "compare.md").read_text()
    assert "| eps_s, trial 2 | eps_lambda, trial 2 |" in md and "Trial 1 starts cold" in md
    assert result["controllers"]["neural"]["summary"]["eps_s_trial2"]["mean"] == neural["eps_s_trial2"]
    with pytest.raises(ScenarioError, match="trials = 0 is out of range"):
        compare(load_scenario("paper"), tmp_path / "x", controllers=["pd"], duration=0.1, trials=0)
