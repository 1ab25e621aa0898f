"""An LCM log with holes, or with two runs, imported as it is (scorbot_drake/wire/import_lcm.py).

Pinned: a log whose logger lost two statuses and a force-torque message imports with them
counted and named, the samples they leave incomplete left out and the others exactly those of
the whole log; a log that holds two runs (the stamps back to 0: a driver restarted) is not
merged: the first run is imported by default, the second with run=2, and the metrics say how
many runs there are; a period that does not match the log's is refused by name.
"""

import lcm
import numpy as np
import pytest

from scorbot_drake import load_scenario
from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.wire.import_lcm import holes_line, import_lcm, runs_line
from scorbot_drake.wire.messages import channels, force_torque_message, status_message


def _write_log(path, runs, lose=()):
    """An LCM log of `runs` runs of their number of samples each (force-torque, then status, as
    the arm publishes them); `lose`: (run, channel, k) left out of the log."""
    ch, log, t_log = channels(), lcm.EventLog(str(path), "w", overwrite=True), 0
    for r, n in enumerate(runs):
        for k in range(n):
            t = k * 1e-3
            q = [0.01 * k + r, -0.06, -0.97, -0.54, 0.0]
            for key, msg in (("force_torque", force_torque_message(t, [0, 0, 0, 0, 0, -10.0 - k])),
                             ("status", status_message(t, q, np.zeros(5), np.full(5, 0.1 * k), np.full(5, 0.1 * k)))):
                if (r, key, k) not in lose:
                    log.write_event(t_log, ch[key], msg.encode())
                t_log += 500
    log.close()


def test_a_log_with_holes_imports_with_them_named_and_the_rest_exact(tmp_path):
    scenario = load_scenario("hardware")
    _write_log(tmp_path / "whole.lcm", [30])
    _write_log(tmp_path / "holes.lcm", [30], lose={(0, "status", 10), (0, "status", 11), (0, "force_torque", 20)})
    whole = import_lcm(tmp_path / "whole.lcm", scenario, tmp_path / "whole")
    holed = import_lcm(tmp_path / "holes.lcm", scenario, tmp_path / "holes")
    assert whole["link"]["samples_published"] == 29 and whole["link"]["statuses_missing"] == 0
    assert holes_line(whole["link"]) is None
    link = holed["link"]
    assert (link["statuses_missing"], link["wrenches_missing"], link["first_hole_us"]) == (2, 1, 10000)
    assert link["samples_left_out"] == 2  # sample 9 (its next status lost) and sample 20 (its wrench)
    assert link["samples_published"] == 29 - 2 - 2  # 10 and 11 were never there
    line = holes_line(link)
    assert line.startswith("the log has holes: 2 status(es) and 1 force-torque message(s) missing, the first at "
                           "10000 us") and "\n" not in line
    a, b = dict(np.load(tmp_path / "whole" / "log.npz")), dict(np.load(tmp_path / "holes" / "log.npz"))
    keep = np.isin(a["measured.t"], b["measured.t"])
    assert keep.sum() == len(b["measured.t"]) == 25
    for key in ("measured.q", "measured.qdot", "measured.lambda", "measured.command", "measured.tau"):
        assert np.array_equal(a[key][keep], b[key]), key


def test_a_log_of_two_runs_is_not_merged(tmp_path):
    scenario = load_scenario("hardware")
    _write_log(tmp_path / "two.lcm", [20, 12])
    first = import_lcm(tmp_path / "two.lcm", scenario, tmp_path / "first")
    second = import_lcm(tmp_path / "two.lcm", scenario, tmp_path / "second", run=2)
    assert (first["link"]["runs_in_log"], first["link"]["samples_published"]) == (2, 19)
    assert (second["link"]["run"], second["link"]["samples_published"]) == (2, 11)
    assert first["link"]["runs_first_event"] == [0, 40]  # run 2 starts with its first force-torque message
    log = dict(np.load(tmp_path / "second" / "log.npz"))
    assert np.allclose(log["measured.q"][:, 0], 1.0 + 0.01 * np.arange(11))  # the second run's own samples
    assert runs_line(first["link"]).startswith("the log holds 2 runs (a stamp back to 0: a driver restarted; run 1 "
                                               "at event 0, run 2 at event 40); imported run 1, not merged")
    with pytest.raises(ScenarioError, match=r"^--run 3 is out of range: the log holds 2 run\(s\), allowed 1 to 2$"):
        import_lcm(tmp_path / "two.lcm", scenario, tmp_path / "third", run=3)
    assert not (tmp_path / "third").exists()


def test_a_period_that_does_not_match_the_log_is_refused_by_name(tmp_path):
    scenario = load_scenario("hardware")
    scenario.hardware.control_period = 0.002
    _write_log(tmp_path / "run.lcm", [10])
    with pytest.raises(ScenarioError, match=r"utime off the period's grid: 1000 us, allowed k \* 2000 us"):
        import_lcm(tmp_path / "run.lcm", scenario, tmp_path / "out")


def test_a_log_whose_arm_said_it_stopped_imports_so_and_a_lost_tail_is_named(tmp_path):
    from scorbot_drake.wire.handshake import end_message
    from scorbot_drake.wire.import_lcm import tail_line

    _write_log(tmp_path / "run.lcm", [20])
    events = [(e.timestamp, e.channel, e.data) for e in lcm.EventLog(str(tmp_path / "run.lcm"), "r")]
    end = end_message("arm", "failed", "watchdog", "watchdog: no valid command for 0.020 s", 25000)
    log = lcm.EventLog(str(tmp_path / "run.lcm"), "w", overwrite=True)
    for event in events + [(events[-1][0] + 500, channels()["end"], end.encode())]:  # samples 20 to 25 not logged
        log.write_event(*event)
    log.close()
    m = import_lcm(tmp_path / "run.lcm", load_scenario("hardware"), tmp_path / "out")
    assert m["status"] == "failed" and m["reason"] == ("the arm's end message: watchdog: watchdog: no valid command "
                                                       "for 0.020 s")
    assert m["link"]["tail_missing_us"] == 25000 - 19000
    assert tail_line(m["link"]).startswith("the log's tail is missing: the arm ran 6 ms past its last status")
    _write_log(tmp_path / "whole.lcm", [20])
    whole = import_lcm(tmp_path / "whole.lcm", load_scenario("hardware"), tmp_path / "whole")
    assert whole["status"] == "completed" and tail_line(whole["link"]) is None


def test_a_measured_only_log_is_drawn_from_its_measured_samples_and_a_truth_log_as_it_is(tmp_path):
    from scorbot_drake.runs.run_folder import signals_of
    from scorbot_drake.views.plots import plot_run

    _write_log(tmp_path / "run.lcm", [30])
    import_lcm(tmp_path / "run.lcm", load_scenario("hardware"), tmp_path / "out")
    log = dict(np.load(tmp_path / "out" / "log.npz"))
    view = signals_of(log)
    assert str(view["meta.signals"]) == "measured" and not any(k.startswith("measured.") for k in view)
    assert np.array_equal(view["plant_state"][:, :5], log["measured.q"])
    assert np.array_equal(view["lambda"], log["measured.lambda"]) and np.array_equal(view["t"], log["measured.t"])
    truth = {"t": np.zeros(2), "plant_state": np.zeros((2, 10)), "measured.q": np.ones((2, 5)), "measured.t": np.zeros(2)}
    assert signals_of(truth) is truth  # a log with the truth: its plain names are the truth's
    assert [p.name for p in plot_run(tmp_path / "out", joint=2)]  # the figures of an imported recording
