"""A controller of one's own with only the documented ports runs everywhere a built-in one does.

Pinned: a plain LeafSystem (inputs `plant_state`, `sensor_reading`, `reference`, output
`actuation`, no state, no diagnostics) runs through simulate, compare beside neural, plot and
report with no traceback; its eps_s and eps_lambda come from the station's own signals, which
for the paper's controller equal the law's own to the bit; a report that fails to draw leaves
log.npz and metrics.json complete, with the failed step named."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

import scorbot_drake
from scorbot_drake.cli import main
from scorbot_drake.common.ports import READING, REFERENCE
from scorbot_drake.runs.metrics import station_errors
from scorbot_drake.runs.run_folder import load_run
from scorbot_drake.views.plots import plot_run

DURATION = 0.5


class GravityPD(LeafSystem):
    """u = G(q) + K_p (q_d - q) - K_d qdot, from the documented ports alone."""

    def __init__(self, kinematics):
        super().__init__()
        self.plant = kinematics.plant
        self.context = self.plant.CreateDefaultContext()
        self._state = self.DeclareVectorInputPort("plant_state", 10)
        self.DeclareVectorInputPort("sensor_reading", READING.size)
        self._reference = self.DeclareVectorInputPort("reference", REFERENCE.size)
        self.DeclareVectorOutputPort("actuation", 5, self.CalcActuation)

    def CalcActuation(self, context, output):
        x, ref = self._state.Eval(context), self._reference.Eval(context)
        q, qdot = x[:5], x[5:]
        self.plant.SetPositions(self.context, q)
        gravity = -self.plant.CalcGravityGeneralizedForces(self.context)
        output.SetFromVector(gravity + 30.0 * (ref[REFERENCE["q_d"]] - q) - 3.0 * qdot)


def make(scenario, kinematics):
    return GravityPD(kinematics)


SPEC = f"{Path(__file__).resolve()}:make"


def test_a_plain_controller_runs_through_simulate_plot_and_report(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper", "--controller", SPEC, "--duration", str(DURATION),
                 "--out", str(out), "--quiet"]) == 0
    assert "Traceback" not in capsys.readouterr().err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "completed" and m["errors_from"] == "station"
    log = load_run(out)
    lam_err = log["reference.lambda_d"].ravel() - log["lambda"].ravel()
    assert m["eps_lambda"] == pytest.approx(math.sqrt(np.mean(lam_err**2)), rel=1e-12)
    assert 0 < m["eps_s"] < 1.0  # the PD holds the arm near its path: well below pd's 1.5 rad/s
    assert (out / "report.html").is_file() and (out / "fig4_joint2.png").is_file()
    assert len(plot_run(out, tmp_path / "figs")) == 4


def test_a_plain_controller_runs_in_compare_beside_neural(tmp_path):
    result = scorbot_drake.compare("paper", tmp_path / "cmp", controllers=["neural", SPEC], duration=DURATION, workers=2)
    runs = [r for c in result["controllers"].values() for r in c["runs"]]
    assert {r["status"] for r in runs} == {"completed"} and len(runs) == 2
    assert all(math.isfinite(r["eps_s"]) and math.isfinite(r["eps_lambda"]) for r in runs)
    from scorbot_drake.views.report import write_report
    from scorbot_drake.views.studies import draw_study

    assert draw_study(tmp_path / "cmp") == [tmp_path / "cmp" / "compare.png"]
    assert write_report(tmp_path / "cmp").is_file()  # one replay per controller, the plain one's too


def test_the_station_figures_are_the_laws_own_for_the_papers_controller(tmp_path):
    s = scorbot_drake.load_scenario("paper")
    m = scorbot_drake.simulate(s, controller="neural", duration=DURATION, out_dir=tmp_path)
    log = load_run(tmp_path)
    L_s_norm, lambda_err = station_errors(log, s)
    np.testing.assert_array_equal(L_s_norm, log["controller.L_s_norm"].ravel())
    np.testing.assert_array_equal(lambda_err, log["controller.lambda_err"].ravel())
    assert m["errors_from"] == "controller"


def test_a_report_that_fails_leaves_the_log_and_names_the_step(tmp_path, monkeypatch, capsys):
    import scorbot_drake.views.report as report

    def broken(*args, **kwargs):
        raise RuntimeError("no drawing today")

    monkeypatch.setattr(report, "write_report", broken)
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "paper", "--duration", "0.2", "--out", str(out), "--quiet"]) == 0
    assert "could not write the report" in capsys.readouterr().err
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "completed" and m["report"] == "failed: RuntimeError: no drawing today"
    assert len(load_run(out)["t"]) == 201


def test_a_controller_of_ones_own_is_named_short_and_drawn_in_a_colour_of_its_own():
    from scorbot_drake.control.registry import CONTROLLERS, short_name
    from scorbot_drake.views.plots import _spare_color, color_of

    assert short_name("/somewhere/own.py:make") == "own.make" and short_name("pkg.mod:build") == "pkg.mod.build"
    assert short_name("neural") == "neural"
    builtin = {e.color for e in CONTROLLERS.values()}
    assert color_of("own.make") is None
    first = _spare_color({})
    second = _spare_color({"own.make": first})
    assert first not in builtin and second not in builtin and first != second


@pytest.mark.parametrize("source, line", [
    ("def make(:\n    pass\n", "bad.py, line 1: SyntaxError: invalid syntax"),
    ("x = 1\nimport not_a_module_anywhere\n", "bad.py, line 2 does not import: ModuleNotFoundError: No module named "
                                              "'not_a_module_anywhere'"),
    ("def other(scenario, kinematics):\n    pass\n", "'bad.py' has no function 'make'"),
])
@pytest.mark.parametrize("command", ["simulate", "control"])
def test_a_controller_file_that_does_not_import_is_one_line_naming_the_file_and_line_and_leaves_no_folder(
        tmp_path, capsys, monkeypatch, source, line, command):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.py").write_text(source)
    argv = [command, "--controller", "bad.py:make", "--duration", "0.01"] + (["--out", "out"] if command == "simulate"
                                                                             else ["--lcm", "memq://"])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("scorbot-drake: error: controller 'bad.py:make': ") and line in err, err
    assert not (tmp_path / "out").exists()
