"""Identification's model (scorbot_drake/ident/model.py, base.py) and its estimate's data
(estimate.py).

Pinned: tau = Y theta equals Drake's inverse dynamics (with the reflected rotor inertia) plus the
plant's joint friction to 1e-9 on random states; the base parameters reproduce Y theta exactly
on other states, their regressor is well conditioned there (no combination left that the torques
cannot tell apart), and a parameter the torques never see (the base's turret inertia about x) is
in none of them. A log identify cannot use (too short, too coarse for the low-pass, without
torques) or a joint that never moves is named in one line; the standard deviations hold for the
correlated residuals the low-pass leaves.
"""

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

from scorbot_drake import load_scenario
from scorbot_drake.ident.base import arm_base_parameters, random_states
from scorbot_drake.ident.model import (
    NUM_PARAMETERS,
    PARAMETER_NAMES,
    ArmRegressor,
    plant_parameters,
    prior_parameters,
)
from scorbot_drake.model.world import make_arm_plant
from scorbot_drake.station.friction import JointFrictionConfig


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper")


def test_the_regressor_times_the_parameters_is_drakes_inverse_dynamics_plus_the_friction(scenario):
    plant = make_arm_plant(scenario)
    context = plant.CreateDefaultContext()
    regressor, theta = ArmRegressor(scenario), prior_parameters(scenario)
    f = scenario.joint_friction
    q, v, a = random_states(scenario, 20, seed=3)
    assert theta.shape == (NUM_PARAMETERS,) and len(PARAMETER_NAMES) == NUM_PARAMETERS
    for qk, vk, ak in zip(q, v, a):
        plant.SetPositions(context, qk)
        plant.SetVelocities(context, vk)
        gravity = MultibodyForces(plant)
        plant.CalcForceElementsContribution(context, gravity)
        tau = plant.CalcInverseDynamics(context, ak, gravity)
        tau += np.asarray(f.viscous) * vk + np.asarray(f.coulomb) * np.tanh(vk / f.stribeck_velocity)
        assert np.max(np.abs(regressor.rows(qk, vk, ak) @ theta - tau)) < 1e-9
    assert np.max(np.abs(tau)) > 1.0  # gravity and inertia at work: not a zero test


def test_the_base_parameters_reproduce_the_torques_and_are_well_conditioned(scenario):
    base = arm_base_parameters(scenario)
    W = ArmRegressor(scenario).stack(*random_states(scenario, 100, seed=11))
    theta = prior_parameters(scenario)
    assert base.count == 42  # of 65 (docs/identification.md)
    assert np.max(np.abs(W @ theta - base.columns(W) @ base.of(theta))) < 1e-9
    other = prior_parameters(scenario) * np.random.default_rng(5).uniform(0.5, 1.5, NUM_PARAMETERS)
    assert np.max(np.abs(W @ other - base.columns(W) @ base.of(other))) < 1e-9  # any theta, not only the prior
    Wb = base.columns(W)
    assert np.linalg.cond(Wb / np.linalg.norm(Wb, axis=0)) < 100
    ixx1 = PARAMETER_NAMES.index("Ixx1")
    assert np.all(base.P[:, ixx1] == 0)
    texts = base.expressions()
    assert texts[0].startswith("Izz1 + ") and "Ir1" in texts[0]  # the base's axis carries what turns about it
    assert all("Fv" in t or "Fc" in t for t in texts[-10:])  # the friction is identifiable joint by joint


def test_excite_then_identify_an_arm_the_package_did_not_write(tmp_path):
    """A short round trip on a simulated arm whose masses, centres of mass, inertias and rotor
    inertias differ from the model by up to 30% (robot.plant_urdf) and whose friction differs
    too (joint_friction.*), with encoder quantisation and torque noise on: the identified model
    predicts a held-out excitation's torques within 6% on every joint and at least 3x better than
    the prior on the loaded shoulder and elbow; the consistent estimate is physically valid,
    within 1 point of least squares, and identified.urdf loads in Drake's plain Parser with
    inverse dynamics close to the simulated arm's."""
    import json

    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from scorbot_drake.ident.excite import run_excite
    from scorbot_drake.ident.identify import run_identify
    from scorbot_drake.ident.urdf import write_perturbed

    truth = write_perturbed(load_scenario("paper"), tmp_path / "truth.urdf", spread=0.3, seed=0)

    def arm():
        s = load_scenario("paper")
        s.robot.plant_urdf = str(truth)
        s.joint_friction.viscous = [0.8, 0.6, 0.75, 0.12, 0.13]
        s.joint_friction.coulomb = [0.3, 0.75, 0.5, 0.1, 0.06]
        s.hardware.torque_noise_std = 0.02
        return s

    train = run_excite(arm(), tmp_path / "train", periods=1, seed=0, tries=30, refine=60)
    held = run_excite(arm(), tmp_path / "held", duration=6.0, seed=1, tries=30, refine=60)
    assert train["status"] == held["status"] == "completed"
    assert train["excitation_condition"] < train["paper_task_condition"] / 3  # designed, not the circle
    m = run_identify([tmp_path / "train"], tmp_path / "id", validate=[tmp_path / "held"])
    err = m["torque_rms_error_percent"][str(tmp_path / "held")]
    ls, sdp, prior = (np.array(err[k]) for k in ("least_squares", "consistent", "prior"))
    assert np.all(sdp < 6.0) and np.all(ls < 6.0), err
    assert np.all(prior[1:3] > 3 * sdp[1:3]), err
    assert np.all(np.abs(sdp - ls) < 1.0), err
    assert min(min(e) for e in m["pseudo_inertia_eigenvalues"]) >= -1e-9
    theta = np.array(list(m["theta"].values()))
    assert np.all(theta[50:] >= -1e-9)  # rotor inertia and friction nonnegative
    assert m["solver"] == "Clarabel" and m["base_parameter_count"] == 42
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(tmp_path / "id" / "identified.urdf"))  # plain: no package map
    plant.Finalize()
    from pydrake.multibody.tree import BodyIndex

    bodies = [plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies())]
    assert all(b.default_spatial_inertia().IsPhysicallyValid() for b in bodies)  # the flange less the tool too
    ident_scenario = load_scenario("paper")
    ident_scenario.robot.urdf = str(tmp_path / "id" / "identified.urdf")
    true_scenario = load_scenario("paper")
    true_scenario.robot.urdf = str(truth)
    from scorbot_drake.ident.estimate import samples_of

    held_states = samples_of(tmp_path / "held", load_scenario("paper"))  # the held-out motion's states
    rigid = JointFrictionConfig(viscous=[0.0] * 5, coulomb=[0.0] * 5)
    still = np.zeros_like(held_states.q)
    theta_id, theta_true = (plant_parameters(make_arm_plant(s), rigid) for s in (ident_scenario, true_scenario))
    scale = None  # each joint's RMS torque along the held-out motion
    for states in ((held_states.q, held_states.qdot, held_states.qddot), (held_states.q, still, still)):
        tau_id = (ArmRegressor(ident_scenario).stack(*states) @ theta_id).reshape(-1, 5)
        tau_true = (ArmRegressor(true_scenario).stack(*states) @ theta_true).reshape(-1, 5)
        scale = np.sqrt(np.mean(tau_true**2, axis=0)) if scale is None else scale
        err = np.sqrt(np.mean((tau_id - tau_true) ** 2, axis=0))
        assert np.all(err < 0.05 * scale), (err, scale)  # Drake's own inverse dynamics, then gravity alone
    text = (tmp_path / "id" / "identified.yaml").read_text()
    assert "urdf:" in text and "viscous:" in text and json.loads((tmp_path / "id" / "metrics.json").read_text())


def test_the_command_line_excites_identifies_and_writes_a_report_chromium_shows(tmp_path):
    """`excite` twice (two seeds) and `identify` with the second held out: the report opens in
    headless chromium with its errors table (5 joints, 3 models, 2 runs) and the torque figure."""
    import shutil

    from playwright.sync_api import sync_playwright

    from scorbot_drake.cli import main

    for seed in (0, 1):
        assert main(["excite", "--out", str(tmp_path / f"x{seed}"), "--duration", "3", "--tries", "10",
                     "--seed", str(seed), "--quiet"]) == 0
    assert main(["identify", str(tmp_path / "x0"), "--out", str(tmp_path / "id"), "--validate",
                 str(tmp_path / "x1")]) == 0
    chromium = shutil.which("chromium")
    assert chromium, "chromium is missing: .ci/run installs it"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu-sandbox"])
        page = browser.new_page()
        page.goto((tmp_path / "id" / "report.html").as_uri())
        rows = page.locator("section").first.locator("tr").count()
        width = page.evaluate("document.querySelector('img').naturalWidth")
        base_rows = page.locator("section").last.locator("tr").count()
        browser.close()
    assert rows == 1 + 2 * 3  # header, then the fitted and the held-out run, each by 3 models
    assert width > 300 and base_rows == 1 + 42
    before = {p.name: p.read_bytes() for p in (tmp_path / "x0").iterdir() if p.is_file()}
    assert main(["identify", str(tmp_path / "x1"), "--out", str(tmp_path / "x0")]) == 2  # a run's folder: refused
    assert {p.name: p.read_bytes() for p in (tmp_path / "x0").iterdir() if p.is_file()} == before
    shutil.move(tmp_path / "id", tmp_path / "moved")  # identified.yaml names identified.urdf beside it
    urdf, yaml = tmp_path / "moved" / "identified.urdf", tmp_path / "moved" / "identified.yaml"
    text = yaml.read_text()
    assert "name: paper_identified" in text and "urdf: identified.urdf" in text, text[:2000]
    for args in (["--set", f"controller.adaptive.initial_urdf={urdf}", "--controller", "adaptive"],  # the model's start
                 ["--scenario", str(yaml)]):  # the identified arm as the model and the simulated arm
        assert main(["simulate", "--duration", "0.3", "--quiet", "--out", str(tmp_path / f"run{len(args)}"),
                     "--no-report", *args]) == 0


def _run_folder(path, t, q, tau):
    from scorbot_drake.runs.checkpoint import atomic_savez

    path.mkdir(parents=True)
    atomic_savez(path / "log.npz", t=t, plant_state=np.hstack([q, np.zeros_like(q)]), **{"controller.actuation": tau})
    return path


@pytest.mark.parametrize("case, message", [
    ("short", r"0.90 s of log leaves 0 samples once 0.5 s is dropped at each end; allowed 50 or more"),
    ("coarse", r"a sample every 0.1 s \(10 Hz\); the low-pass at 8 Hz needs 20 Hz or more"),
    ("no torque", r"no joint torques logged \(measured.tau, actuation or controller.actuation\)"),
])
def test_a_log_identify_cannot_use_is_named(tmp_path, scenario, case, message):
    from scorbot_drake.ident.estimate import samples_of

    dt, length = (0.1, 5.0) if case == "coarse" else (0.001, 0.9 if case == "short" else 3.0)
    t = np.arange(0.0, length, dt)
    q = 0.1 * np.sin(np.outer(t, [1, 2, 3, 4, 5]))
    folder = _run_folder(tmp_path / "run", t, q, np.zeros_like(q))
    if case == "no torque":
        np.savez(folder / "log.npz", t=t, plant_state=np.hstack([q, q]))
    with pytest.raises(ValueError, match=message):
        samples_of(folder, scenario)


def test_a_joint_that_never_moves_is_named_and_nothing_is_estimated(scenario):
    from scorbot_drake.ident.estimate import Samples, least_squares

    q, v, a = random_states(scenario, 400, seed=4)
    v[:, 3], a[:, 3] = 0.0, 0.0  # the wrist's pitch held still
    tau = ArmRegressor(scenario).stack(q, v, a) @ prior_parameters(scenario)
    with pytest.raises(ValueError, match=r"move the wrist_pitch joint\(s\) too little"):
        least_squares(ArmRegressor(scenario), arm_base_parameters(scenario), Samples(q, v, a, tau.reshape(-1, 5)))


def test_the_standard_deviations_hold_for_residuals_the_low_pass_made_alike():
    """200 fits of y = X beta + e, e low-passed white noise (what the filter leaves of a sensor's
    noise): each estimate falls within 2 of its Newey-West standard deviations 90 to 93% of the
    time (95% the ideal; Bartlett's weights leave a little out), within 2 of the
    independent-residual ones (half as large) 61 to 65%."""
    from scorbot_drake.ident.estimate import (
        CUTOFF,
        ROW_PERIOD,
        butterworth,
        newey_west_std,
    )

    rng = np.random.default_rng(7)
    n, p = 400, 3
    t = np.arange(n) * ROW_PERIOD
    X = np.column_stack([np.sin(2 * np.pi * 0.3 * np.repeat(t, 5) + k) for k in range(p)]) + 0.1
    beta = np.array([1.0, -2.0, 0.5])
    lags = int(np.ceil(1.0 / (CUTOFF * ROW_PERIOD)))
    within_nw, within_iid = np.zeros(p), np.zeros(p)
    for _ in range(200):
        e = butterworth(rng.normal(size=(10 * n, 5)), ROW_PERIOD / 10)[::10].reshape(-1)  # low-passed, then sampled
        y = X @ beta + e
        b, *_ = np.linalg.lstsq(X, y, rcond=None)
        r = y - X @ b
        iid = np.sqrt(np.diag(np.linalg.inv(X.T @ X)) * (r @ r) / (len(y) - p))
        within_nw += np.abs(b - beta) < 2 * newey_west_std(X, r, lags)
        within_iid += np.abs(b - beta) < 2 * iid
    assert np.all((0.88 <= within_nw / 200) & (within_nw / 200 <= 1.0)), within_nw
    assert np.all(within_iid / 200 < 0.8), within_iid
