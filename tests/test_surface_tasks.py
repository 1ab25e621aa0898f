"""Tasks on surfaces beyond the table: the five scenarios, their validation, the plant's contact
against the controller's constraint, and a few seconds of each closed loop.

Pinned: each surface scenario loads and its reference is valid (on the surface to 1e-9 m, the
tool normal to the surface within the pitch plane where it is held so); a normal that leaves the
arm's pitch plane is refused naming the angle, and a constraint singular for the shoulder naming
|dh/dq2|; the plant's contact force on a tip pressed into each surface at rest lies along
grad phi (the controller's J_h direction); and the first seconds of each scenario under the neural
controller track the force and the path (after the ramps: RMS lambda_err <= 0.3 N, max 1 N, the
tip within 2 mm RMS of the path, T / lambda within 10% of mu while sliding, weights bounded).
"""

import copy
import math

import numpy as np
import pytest

from scorbot_drake.common.arm import TOOL_BODY
from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.model.surfaces.base import surface_from_config
from scorbot_drake.model.world import add_world, contact_mu
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.task.force_profiles import Sinusoid, Steps
from scorbot_drake.task.paths import Oscillation
from scorbot_drake.task.reference import TaskReference
from scorbot_drake.task.tool_angles import tool_pitch_rates
from scorbot_drake.task.validation import validate_reference

SURFACE_SCENARIOS = ["table_square", "table_figure8", "incline", "pipe", "ball"]


@pytest.mark.parametrize("name", SURFACE_SCENARIOS)
def test_surface_scenario_reference_is_valid_and_on_the_surface(name):
    s = load_scenario(name)
    ref = TaskReference(s)
    samples = validate_reference(s, dt=0.05, reference=ref)
    kin = ref.kinematics
    surface = surface_from_config(s)
    for q, p_D in zip(samples["q_d"], samples["p_D_d"]):
        e = kin.evaluate(q)
        assert abs(e.h) < 1e-9
        np.testing.assert_allclose(e.p_WD, p_D, atol=1e-9)
        if s.task.tool == "normal":  # the tool's axis along -n
            assert e.R_WD[:, 2] @ -surface.gradient(p_D) > math.cos(math.radians(0.01))
    assert np.ptp(samples["lambda_d"]) > 5.0  # the force ramps up to its level


def test_pipe_arc_turns_the_tool_by_at_least_40_deg():
    samples = validate_reference(load_scenario("pipe"), dt=0.05)
    assert np.degrees(np.ptp(samples["gamma_d"])) >= 40.0


def test_ball_path_is_closed_and_lies_in_no_plane():
    s = load_scenario("ball")
    ref = TaskReference(s)
    T = ref.duration
    p = ref.sample(np.linspace(s.task.ramp_time, T - s.task.ramp_time, 200))["p_D_d"]
    centred = p - p.mean(axis=0)
    assert np.linalg.svd(centred, compute_uv=False)[-1] > 1e-3  # not planar: a third direction spans > 1 mm
    ends = ref.sample([0.0, T])["p_D_d"]
    np.testing.assert_allclose(ends[0], ends[1], atol=1e-12)


def test_incline_runs_along_the_fall_line_in_the_plane_through_the_base_axis():
    s = load_scenario("incline")
    samples = validate_reference(s, dt=0.05)
    p = samples["p_D_d"]
    n = np.asarray(s.surface.normal) / np.linalg.norm(s.surface.normal)
    assert np.abs(p[:, 1]).max() < 1e-12  # y = 0: the vertical plane through the base axis
    assert math.degrees(math.acos(n[2])) >= 10.0
    assert np.ptp(p[:, 2]) > 0.02  # up and down the slope


def test_a_normal_out_of_the_pitch_plane_is_refused_naming_the_angle():
    s = load_scenario("incline")
    s.surface.normal = [0.0, -math.sin(math.radians(15)), math.cos(math.radians(15))]  # tilted about x
    with pytest.raises(ScenarioError, match=r"t = 0\.000 s.*leaves the arm's pitch plane .* by 15\.00 deg.*2\.0 deg"):
        validate_reference(s, dt=0.05)


def test_a_constraint_singular_for_the_shoulder_is_refused():
    """A sphere centred on the shoulder's axis: turning the shoulder keeps D on it, dh/dq2 = 0."""
    s = load_scenario("ball")
    s.surface.center = [0.016, 0.0, 0.349]
    s.surface.radius = 0.3
    s.task.path.center = [0.25, 0.0]
    with pytest.raises(ScenarioError, match=r"singular for the dependent shoulder joint: \|dh/dq2\| = 0\.0000 m"):
        validate_reference(s, dt=0.05)


# --- the plant's contact against the controller's constraint --------------------------------------


def _tool_contact_force(plant, scene_graph, context) -> np.ndarray:
    """The hydroelastic contact force on the tool body (world frame)."""
    plant_context = plant.GetMyContextFromRoot(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    inspector = scene_graph.model_inspector()
    tool = plant.GetBodyByName(TOOL_BODY).index()
    f = np.zeros(3)
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        body_M = plant.GetBodyFromFrameId(inspector.GetFrameId(info.contact_surface().id_M())).index()
        f += (1.0 if body_M == tool else -1.0) * info.F_Ac_W().translational()
    return f


@pytest.mark.parametrize("name", ["incline", "pipe", "ball"])
@pytest.mark.parametrize("uv_fraction", [0.0, 0.8])
def test_plant_contact_force_at_rest_lies_along_grad_phi(name, uv_fraction):
    from pydrake.systems.framework import DiagramBuilder

    s = copy.deepcopy(load_scenario(name))
    s.plant.use_sampled_output_ports = False  # contact results at the context's own state
    # Frictionless: the discrete solve's force over a step carries friction against whatever
    # slip the step would bring (gravity, the elastic push); without it the force is the normal.
    s.surface.mu = s.table.mu = 0.0
    builder = DiagramBuilder()
    world = add_world(builder, s)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    kin = ConstraintKinematics.from_scenario(s)
    surface = surface_from_config(s)
    path = s.task.path
    oscillation = isinstance(path, Oscillation)
    amp = np.full(2, path.amplitude) if oscillation else np.asarray(path.amplitude)
    direction = np.asarray(path.direction if oscillation else [1.0, 0.0])
    uv = np.asarray(path.center) + uv_fraction * amp * direction / np.linalg.norm(direction)
    p = surface.point(uv)[0]
    n = surface.gradient(p)
    rho = s.tip.rho
    depth = 1e-3 if rho else 3e-4
    D = p + (rho - depth) * n
    if s.task.tool == "normal":
        gamma = tool_pitch_rates(-n, np.zeros(3), np.zeros(3), math.atan2(D[1], D[0]), 0.0, 0.0)[0]
    else:
        gamma = math.radians(s.task.tool_pitch)
    q = kin.task_ik(D, gamma, 0.2)
    plant = world.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), world.model, q)
    f = _tool_contact_force(plant, world.scene_graph, context)
    assert f @ n > 1.0  # pressed: the surface pushes the tool out along n
    angle = math.degrees(math.acos(min(1.0, f @ n / np.linalg.norm(f))))
    assert angle < (2.0 if s.tip.shape == "ball" else 0.05), f"contact force {angle:.3f} deg off grad phi"
    assert contact_mu(s) == s.surface.mu == 0.0


# --- a few seconds of each closed loop ----------------------------------------------------------


@pytest.mark.parametrize("name", SURFACE_SCENARIOS)
def test_surface_scenario_closed_loop_tracks_force_and_path(name):
    s = load_scenario(name)
    m = simulate(s, controller="neural", duration=3.5)
    assert m["status"] == "completed"
    assert m["rms_lambda_err_after_ramps"] <= 0.3
    assert m["max_abs_lambda_err_after_ramps"] <= 1.0
    assert m["tip_error_rms_after_ramps"] <= 0.002
    mu = contact_mu(s)
    assert abs(m["mean_T_over_lambda_sliding"] - mu) <= 0.1 * mu
    assert m["max_W_fro"] < 10.0


@pytest.mark.parametrize(
    "profile",
    [
        Steps(levels=[6.0, 12.0], times=[0.0, 1.5], ramp_time=0.5),
        Sinusoid(mean=10.0, amplitude=2.0, frequency=1.0),
    ],
    ids=["steps", "sinusoid"],
)
def test_force_profiles_are_tracked_on_the_table(profile, tmp_path):
    from scorbot_drake.runs.run_folder import load_run

    s = load_scenario("tuned")
    s.task.force_profile = profile
    m = simulate(s, controller="neural", duration=3.5, out_dir=tmp_path)
    assert m["status"] == "completed"
    assert m["rms_lambda_err_after_ramps"] <= 0.3
    assert m["max_abs_lambda_err_after_ramps"] <= 1.0
    log = load_run(tmp_path)
    t, lambda_d, lam = log["t"], log["reference.lambda_d"].ravel(), log["lambda"].ravel()
    late = t > 2.5
    if isinstance(profile, Steps):
        assert np.allclose(lambda_d[late], 12.0) and abs(lam[late].mean() - 12.0) < 0.1
    else:  # the sinusoid's swing is asked for and made
        assert np.ptp(lambda_d[late]) == pytest.approx(4.0, rel=0.01)
        assert np.ptp(lam[late]) == pytest.approx(4.0, rel=0.1)
