"""The scenario: the paper preset holds SPEC's numbers; bad files are refused by key and range."""

import pytest

from scorbot_drake.scenario import Scenario, ScenarioError, available_scenarios, load_scenario


def write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_paper_preset_holds_the_spec_numbers(paper):
    assert paper.name == "paper"
    assert paper.plant.time_step == 0.001
    assert paper.plant.contact_model == "hydroelastic"
    assert paper.table.mu == 0.2 and paper.table.top_z == 0.0
    assert paper.joint_friction.viscous == [0.6, 0.8, 0.6, 0.15, 0.1]
    assert paper.joint_friction.coulomb == [0.4, 0.6, 0.4, 0.12, 0.08]
    assert paper.joint_friction.stribeck_velocity == 0.01
    t = paper.task
    assert (t.center_xy, t.radius, t.laps, t.lap_period, t.ramp_time) == ([0.35, 0.0], 0.05, 2.0, 10.0, 1.0)
    assert (t.roll_amplitude, t.force, t.force_ramp_time) == (0.5, 10.0, 1.0)
    assert "paper" in available_scenarios()


def test_missing_keys_keep_defaults_and_name_defaults_to_file_stem(tmp_path):
    s = load_scenario(write(tmp_path, "table: {mu: 0.35}\n"))
    assert s.table.mu == 0.35
    assert s.table.hydroelastic_modulus == Scenario().table.hydroelastic_modulus
    assert s.name == "s"


def test_unknown_key_is_named_with_its_path(tmp_path):
    with pytest.raises(ScenarioError, match=r"unknown key 'table\.muu'.*'mu'"):
        load_scenario(write(tmp_path, "table: {muu: 0.2}\n"))
    with pytest.raises(ScenarioError, match=r"disturbance\.sinusoids\[0\]\.amp"):
        load_scenario(write(tmp_path, "disturbance: {sinusoids: [{joint: 1, amp: 2}]}\n"))
    with pytest.raises(ScenarioError, match=r"plant\.time_stp"):
        load_scenario(write(tmp_path, "plant: {time_stp: 0.001}\n"))


def test_wrong_type_is_refused(tmp_path):
    with pytest.raises(ScenarioError, match="foo"):
        load_scenario(write(tmp_path, "table: {mu: foo}\n"))


@pytest.mark.parametrize(
    "text, key, allowed",
    [
        ("table: {mu: 2.5}", "table.mu", "0 <= mu <= 2"),
        ("table: {mu: -0.1}", "table.mu", "0 <= mu <= 2"),
        ("plant: {time_step: 0.0}", "plant.time_step", "> 0"),
        ("plant: {time_step: -0.001}", "plant.time_step", "> 0"),
        ("table: {hydroelastic_modulus: .nan}", "table.hydroelastic_modulus", "> 0"),
        ("joint_friction: {viscous: [0.6, 0.8, -0.6, 0.15, 0.1]}", r"joint_friction.viscous\[2\]", ">= 0"),
        ("joint_friction: {coulomb: [0.4, 0.6]}", "joint_friction.coulomb", "5 numbers"),
        ("disturbance: {sinusoids: [{joint: 7}]}", r"disturbance.sinusoids\[0\].joint", "0 to 4"),
        ("task: {radius: 0}", "task.radius", "> 0"),
        ("plant: {discrete_contact_approximation: magic}", "plant.discrete_contact_approximation", "lagged"),
        ("robot: {urdf: nowhere/arm.urdf}", "robot.urdf", "existing URDF"),
        ("surface: {kind: cone}", "surface.kind", "sphere"),
        ("surface: {kind: sphere, radius: -0.1}", "surface.radius", "> 0"),
        ("surface: {normal: [0, 0, 0]}", "surface.normal", "non-zero"),
        ("tip: {shape: needle}", "tip.shape", "ball"),
        ("tip: {shape: ball, radius: 0.2}", "tip.radius", "0.001 to 0.05 m"),
        ("task: {path: spiral}", "task.path", "polyline"),
        ("task: {path: polyline, waypoints: [[0.3, 0], [0.4, 0]]}", "task.waypoints", "at least 3"),
        ("task: {tool: sideways}", "task.tool", "fixed_pitch"),
        ("task: {force_profile: steps, force_levels: [5, 10], force_times: [0]}", "task.force_levels", "as many"),
        ("task: {force_profile: sinusoid, force: 10, force_amplitude: 12}", "task.force_amplitude", "below"),
        ("task: {force: 0}", "task.force", "> 0"),
    ],
)
def test_out_of_range_is_refused_naming_key_and_range(tmp_path, text, key, allowed):
    with pytest.raises(ScenarioError, match=f"{key}.*out of range.*{allowed}"):
        load_scenario(write(tmp_path, text + "\n"))


@pytest.mark.parametrize(
    "text, keys, allowed",
    [
        ("task: {path: polyline, waypoints: [[0.3, 0], [0.31, 0], [0.31, 0.01]], blend_radius: 0.02}",
         "task.waypoints, task.blend_radius", "overlap"),
        ("task: {force_profile: steps, force_levels: [5, 10], force_times: [0, 0.5]}",
         "task.force_levels, task.force_times, task.force_ramp_time", "ramps would overlap"),
    ],
)
def test_a_path_or_force_profile_that_cannot_be_built_names_its_keys(tmp_path, text, keys, allowed):
    with pytest.raises(ScenarioError, match=f"{keys}.*{allowed}"):
        load_scenario(write(tmp_path, text + "\n"))


def test_unknown_name_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match=r"scenario 'papr' not found.*'paper'"):
        load_scenario("papr")
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "none.yaml")


def test_bad_yaml_syntax(tmp_path):
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load_scenario(write(tmp_path, "table: {mu: [0.2\n"))


def test_base_scenario_gives_the_defaults_a_file_overrides(tmp_path):
    tuned = load_scenario("tuned")
    push = load_scenario("fault_push")  # base: tuned, with a fault on top
    assert push.base == "tuned" and push.name == "fault_push"
    assert push.controller.K_D == tuned.controller.K_D and push.controller.K_I_limit == tuned.controller.K_I_limit
    assert push.faults.push_force == 100.0 and tuned.faults.push_force == 0.0
    mine = tmp_path / "mine.yaml"
    mine.write_text("base: fault_push\ncontroller: {K_F: 2.0}\n")
    s = load_scenario(mine)  # two levels down, one key changed
    assert s.name == "mine" and s.controller.K_F == 2.0 and s.controller.K_I == tuned.controller.K_I
    assert s.faults.push_force == 100.0


def test_base_errors_name_the_file_and_the_base(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text(f"base: {b}\n")
    b.write_text(f"base: {a}\n")
    with pytest.raises(ScenarioError, match="circle"):
        load_scenario(a)
    c = tmp_path / "c.yaml"
    c.write_text("base: tunned\n")
    with pytest.raises(ScenarioError, match=r"c\.yaml: base 'tunned'.*not found"):
        load_scenario(c)
