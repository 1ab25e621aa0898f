"""The package as a user installs and uses it: a wheel that carries its model and scenarios, and a
diagram whose default context is the scenario.

Pinned: a wheel built from the repository (with build isolation, as pip does for a user) holds
models/ and scenarios/ inside the package, builds without deprecation warnings, and installed into
a folder of its own runs a short `simulate` from a folder outside the repository, finding the
scenario by name and the URDF and its mesh through package://scorbot_drake; the default context
of `build_diagram` starts the arm at the scenario's first point touching the surface and the
controller's state where the scenario says (the adaptive estimate at half the truth), so that a
Simulator of one's own reproduces `simulate` (to the last digit with the scenario's integrator,
within 1% with Drake's default one).
"""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from scorbot_drake.common.resources import data_root, resolve
from scorbot_drake.runs.metrics import compute_metrics
from scorbot_drake.runs.simulate import collect_log, simulate
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.station.builder import build_diagram
from scorbot_drake.task.reference import initial_state

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", str(REPO), "-w", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    (path,) = out.glob("scorbot_drake-*.whl")
    return path, r.stdout + r.stderr


def test_wheel_carries_the_model_and_the_scenarios_and_builds_without_warnings(wheel):
    path, output = wheel
    names = set(zipfile.ZipFile(path).namelist())
    assert {"scorbot_drake/models/scorbot.urdf", "scorbot_drake/models/tip_pad.obj",
            "scorbot_drake/scenarios/paper.yaml", "scorbot_drake/scenarios/ball.yaml"} <= names
    modules = {p.relative_to(REPO).as_posix() for p in (REPO / "scorbot_drake").rglob("*.py")
               if "__pycache__" not in p.parts}
    assert modules - names == set()  # every layer folder's modules (pyproject lists the folders)
    assert "Deprecat" not in output, output[-2000:]


def test_installed_wheel_runs_a_short_simulate_outside_the_repository(wheel, tmp_path):
    path, _ = wheel
    target, cwd = tmp_path / "site", tmp_path / "elsewhere"
    cwd.mkdir()
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target),
                        str(path)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    env = dict(os.environ, PYTHONPATH=str(target), MPLBACKEND="Agg")
    where = subprocess.run([sys.executable, "-c", "import scorbot_drake.common.resources as r; print(r.data_root())"],
                           cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert Path(where.stdout.strip()) == target / "scorbot_drake", where.stderr  # the wheel's, not the repo's
    r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", "simulate", "--scenario", "paper",
                        "--duration", "0.2", "--out", "run", "--quiet"], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    m = json.loads((cwd / "run" / "metrics.json").read_text())
    assert m["status"] == "completed" and m["samples"] == 201


def test_urls_and_older_relative_paths_resolve_to_the_same_model():
    assert resolve("package://scorbot_drake/models/scorbot.urdf") == data_root() / "models" / "scorbot.urdf"
    assert resolve("models/scorbot.urdf") == data_root() / "models" / "scorbot.urdf"
    assert load_scenario("paper").urdf_path().is_file()


def test_default_context_is_the_scenario():
    s = load_scenario("paper")
    station = build_diagram(s, controller="adaptive")
    context = station.diagram.CreateDefaultContext()
    plant = station.plant
    q = plant.GetPositions(plant.GetMyContextFromRoot(context))
    np.testing.assert_array_equal(q, initial_state(s)[0])
    assert abs(station.controller.kinematics.h(q)) < 1e-12  # touching the table
    a_hat = station.controller.get_output_port(station.controller.GetOutputPort("compensator_state").get_index())
    x = a_hat.Eval(station.controller.GetMyContextFromRoot(context))
    np.testing.assert_allclose(x, station.controller.compensator.initial_state())
    assert np.abs(x).max() > 0  # half the truth, not zeros


@pytest.mark.parametrize("controller", ["neural", "adaptive"])
def test_a_simulator_of_ones_own_reproduces_simulate(controller):
    s = load_scenario("paper")
    T = 0.25
    expected = simulate(s, controller=controller, duration=T)
    for configured in (True, False):
        station = build_diagram(s, controller=controller, log=True)
        simulator = Simulator(station.diagram)
        if configured:
            ApplySimulatorConfig(s.simulator, simulator)
        simulator.AdvanceTo(T)
        m = compute_metrics(collect_log(station, simulator.get_context()), s)
        for key in ("eps_s", "eps_lambda"):
            if configured:
                assert m[key] == pytest.approx(expected[key], rel=1e-12), key
            else:
                assert m[key] == pytest.approx(expected[key], rel=0.01), key
