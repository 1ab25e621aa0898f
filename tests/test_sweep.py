"""The uncertainty sweep: its draws, its table, a resumed sweep, and a sweep on a local Dask
cluster (the engine it uses for a cluster), all shortened."""

import csv
import json

import numpy as np
import pytest

from scorbot_drake import load_scenario
from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.runs.sweep import apply, draw, parse_vary, sweep


def test_vary_parsing_and_errors():
    v = parse_vary("table.mu=0.1:0.4")
    assert (v.key, v.low, v.high) == ("table.mu", 0.1, 0.4)
    with pytest.raises(ScenarioError, match="KEY=LOW:HIGH"):
        parse_vary("table.mu=0.1")
    with pytest.raises(ScenarioError, match="LOW <= HIGH"):
        parse_vary("table.mu=0.4:0.1")
    with pytest.raises(ScenarioError, match="'muu' is not a field of table"):
        parse_vary("table.muu=0.1:0.4")
    with pytest.raises(ScenarioError, match="not a number"):
        parse_vary("controller.neural.inputs=0:1")


def test_draws_are_seeded_set_round_and_scale():
    s = load_scenario("paper")
    varies = [parse_vary(x) for x in ("table.mu=0.1:0.4", "controller.neural.seed=0:100", "joint_friction.coulomb=0.5:2")]
    a = draw(s, varies, 4, seed=3)
    b = draw(s, varies, 4, seed=3)
    assert [d for _, d, _ in a] == [d for _, d, _ in b]
    for i, values, si in a:
        assert si.table.mu == pytest.approx(values["table.mu"]) and 0.1 <= si.table.mu <= 0.4
        assert si.controller.neural.seed == round(values["controller.neural.seed"])
        assert np.allclose(si.joint_friction.coulomb, np.array(s.joint_friction.coulomb) * values["joint_friction.coulomb"])
    assert s.table.mu == 0.2  # the base scenario is untouched
    bad = load_scenario("paper")
    with pytest.raises(ScenarioError, match="table.mu"):
        apply(bad, "table.mu", 5.0)
        from scorbot_drake.scenario.schema import validate

        validate(bad)


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_local_sweep_writes_rows_and_resumes(tmp_path):
    varies = ["table.mu=0.15:0.3", "robot.mass_scale=0.9:1.1"]
    s1 = sweep("paper", varies, 2, tmp_path, duration=0.3, workers=2)
    rows = read_rows(tmp_path / "rows.csv")
    assert len(rows) == 4 and {r["controller"] for r in rows} == {"neural", "adaptive"}
    assert all(r["status"] == "completed" and 0 < float(r["eps_s"]) < 1 for r in rows)
    assert s1["controllers"]["neural"]["completed"] == 2 and s1["neural_wins_eps_s"]["samples_with_both"] == 2
    assert (tmp_path / "summary.png").stat().st_size > 10_000
    # An interrupted sweep: drop one finished row, mark it as the run that did not end; the same
    # command with one more sample runs only that run and the new sample's two.
    kept = rows[:3]
    with open(tmp_path / "rows.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(kept)
    s2 = sweep("paper", varies, 3, tmp_path, duration=0.3, workers=2)
    again = read_rows(tmp_path / "rows.csv")
    assert again[:3] == kept  # finished rows untouched
    assert len(again) == 6 and sorted((r["sample"], r["controller"]) for r in again[3:]) == sorted(
        [(rows[3]["sample"], rows[3]["controller"]), ("2", "neural"), ("2", "adaptive")]
    )
    assert s2["samples"] == 3 and json.loads((tmp_path / "summary.json").read_text())["controllers"]["adaptive"]["runs"] == 3


def test_sweep_on_a_local_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        summary = sweep("paper", ["table.mu=0.15:0.3"], 2, tmp_path, duration=0.2, address=cluster.scheduler_address)
    rows = read_rows(tmp_path / "rows.csv")
    assert len(rows) == 4 and all(r["status"] == "completed" for r in rows)
    assert summary["controllers"]["neural"]["completed"] == 2


def test_no_scheduler_is_one_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match="no Dask scheduler at 'tcp://127.0.0.1:1'"):
        sweep("paper", ["table.mu=0.15:0.3"], 1, tmp_path, duration=0.1, address="tcp://127.0.0.1:1")


def test_a_varied_key_of_earlier_versions_is_refused_naming_its_new_form():
    from scorbot_drake.runs.sweep import apply

    s = load_scenario("paper")
    with pytest.raises(ScenarioError, match=r"'task.radius'.*now task\.path\.radius"):
        apply(s, "task.radius", 1.0)
    with pytest.raises(ScenarioError, match=r"now task\.force_profile\.ramp_time"):
        apply(s, "task.force_ramp_time", 1.0)
    apply(s, "task.path.radius", 0.04)
    assert s.task.path.radius == 0.04
