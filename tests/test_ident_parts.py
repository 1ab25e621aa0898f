"""Identification's parts, each against a closed form (scorbot_drake/ident/).

Pinned: a point mass's pseudo-inertia is m [c; 1][c; 1]^T; identified.urdf read back by Drake's
Parser gives the inertial parameters and rotor inertias that were written, to 1e-8; the
zero-phase low-pass passes a constant and a slow sine unchanged, without delay, and takes out a
fast one; a designed excitation starts and ends each period at rest; excitation.json's series
reads back to the same motion; a phased task's log is identified from the torque that drove the
plant, so the plant's own parameters predict it.
"""

import numpy as np
import pytest

from scorbot_drake import load_scenario
from scorbot_drake.ident.estimate import butterworth, pseudo_inertia


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper")


def test_a_point_mass_pseudo_inertia_is_its_outer_product():
    m, c = 1.7, np.array([0.03, -0.12, 0.25])
    I_o = m * (c @ c * np.eye(3) - np.outer(c, c))  # about the origin
    phi = [m, *(m * c), I_o[0, 0], I_o[1, 1], I_o[2, 2], I_o[0, 1], I_o[0, 2], I_o[1, 2]]
    v = np.append(c, 1.0)
    assert np.allclose(pseudo_inertia(phi), m * np.outer(v, v), atol=1e-15)
    assert np.min(np.linalg.eigvalsh(pseudo_inertia(phi))) > -1e-12  # PSD, rank one


def test_identified_urdf_reads_back_as_the_parameters_written(scenario, tmp_path):
    """theta of an arm 30% off the URDF (write_perturbed: other masses, centres of mass, inertias
    and rotor inertias, each link still physical) written as identified.urdf: Drake's Parser reads
    the same 55 inertial parameters and rotor inertias back."""
    from scorbot_drake.ident.model import ROTOR, plant_parameters, prior_parameters
    from scorbot_drake.ident.urdf import write_identified, write_perturbed
    from scorbot_drake.model.world import make_arm_plant
    from scorbot_drake.station.friction import JointFrictionConfig

    def theta_of(urdf):
        s = load_scenario("paper")
        s.robot.urdf = str(urdf)
        return plant_parameters(make_arm_plant(s), JointFrictionConfig())

    theta = theta_of(write_perturbed(scenario, tmp_path / "other.urdf", 0.3, seed=4))
    assert np.max(np.abs(theta[:ROTOR.stop] - prior_parameters(scenario)[:ROTOR.stop])) > 0.1  # another arm
    back = theta_of(write_identified(scenario, theta, tmp_path / "identified.urdf"))
    assert np.max(np.abs(back[:ROTOR.stop] - theta[:ROTOR.stop])) < 1e-8


def test_the_zero_phase_low_pass_keeps_a_slow_motion_and_takes_out_a_fast_one():
    dt = 0.001
    t = np.arange(0.0, 4.0, dt)
    slow, fast = np.sin(2 * np.pi * 0.5 * t), np.sin(2 * np.pi * 60.0 * t)
    y = butterworth(np.column_stack([np.full_like(t, 2.5), slow, slow + fast]), dt, cutoff=8.0)
    mid = slice(500, -500)
    assert np.max(np.abs(y[mid, 0] - 2.5)) < 1e-9  # DC gain 1
    assert np.max(np.abs(y[mid, 1] - slow[mid])) < 1e-4  # no delay, no loss at 1/16 of the cut-off
    assert np.max(np.abs(y[mid, 2] - slow[mid])) < 0.03  # 60 Hz: down by (60/8)^4, forward and back


def test_a_designed_excitation_is_at_rest_at_each_periods_start_and_reads_back(scenario):
    from scorbot_drake.ident.excitation import FourierExcitation, design_excitation

    ex = design_excitation(scenario, tries=5, refine=5, seed=3)
    q, qdot, qddot = ex.at([0.0, ex.period, 0.37 * ex.period])
    assert np.max(np.abs(qdot[:2])) < 1e-12 and np.max(np.abs(qddot[:2])) < 1e-12
    assert np.max(np.abs(q[0] - q[1])) < 1e-12 and np.max(np.abs(qdot[2])) > 0.01  # periodic, and moving
    again = FourierExcitation.from_dict(ex.as_dict())
    assert np.array_equal(np.vstack(again.at([0.1, 2.3])), np.vstack(ex.at([0.1, 2.3])))


def test_a_phased_task_is_identified_from_the_torque_that_drove_the_plant(scenario, tmp_path):
    """The touchdown (approach in free space, then the press): the plant's own parameters
    predict the torques samples_of takes within 1%; the controller's output, which
    the phase's switch overrides in the approach, they would not."""
    from scorbot_drake import simulate
    from scorbot_drake.ident.estimate import prediction_errors, samples_of
    from scorbot_drake.ident.model import ArmRegressor, prior_parameters

    touchdown = load_scenario("touchdown")
    simulate(touchdown, "neural", out_dir=tmp_path / "run", duration=2.0, progress=False)
    data = samples_of(tmp_path / "run", touchdown)
    regressor, theta = ArmRegressor(touchdown), prior_parameters(touchdown)
    err = prediction_errors(regressor, data, lambda W: W @ theta)
    log = dict(np.load(tmp_path / "run" / "log.npz"))
    assert np.max(np.abs(log["actuation"] - log["controller.actuation"])) > 1.0  # the switch mattered
    assert max(err) < 1.0, err  # % of each joint's RMS torque (the controller's output: 100 to 1300%)


def test_identified_yaml_keeps_the_hardware_mode_of_the_runs_scenario_and_its_urdf_beside_it(tmp_path):
    """An excitation runs in one process (control_period 0) and keeps its scenario's period in
    metrics.json; identified.yaml takes it back, so that `station` and `control` take the file,
    and names identified.urdf beside it, wherever the folder goes."""
    import json
    import shutil

    from scorbot_drake.common.resources import resolve
    from scorbot_drake.ident.identify import _control_period, _yaml
    from scorbot_drake.scenario.schema import load_scenario

    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.json").write_text(json.dumps({"scenario_control_period": 0.001}))
    scenario = load_scenario("paper")
    assert _control_period(run, scenario) == 0.001
    out = tmp_path / "id"
    out.mkdir()
    shutil.copy(resolve(scenario.robot.urdf), out / "identified.urdf")
    (out / "identified.yaml").write_text(_yaml(out / "identified.urdf", np.zeros(65), scenario, 0.001))
    shutil.move(out, tmp_path / "elsewhere")
    loaded = load_scenario(str(tmp_path / "elsewhere" / "identified.yaml"))
    assert loaded.name == "paper_identified" and loaded.hardware.control_period == 0.001
    assert loaded.robot.urdf == str((tmp_path / "elsewhere" / "identified.urdf").resolve())
