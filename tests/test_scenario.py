"""The scenario: the paper preset holds SPEC's numbers; bad files are refused by key and range."""

import warnings

import pytest

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.model.surfaces.plane import Table
from scorbot_drake.model.surfaces.sphere import Sphere
from scorbot_drake.model.world import Ball, Pad
from scorbot_drake.scenario.schema import (
    Scenario,
    available_scenarios,
    dump_scenario,
    load_scenario,
)
from scorbot_drake.task.force_profiles import Steps
from scorbot_drake.task.paths import Circle, FigureEight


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
    assert (t.path.center, t.path.radius, t.laps, t.lap_period, t.ramp_time) == ([0.35, 0.0], 0.05, 2.0, 10.0, 1.0)
    assert (t.roll_amplitude, t.force_profile.force, t.force_profile.ramp_time) == (0.5, 10.0, 1.0)
    assert isinstance(paper.surface, Table) and isinstance(paper.tip, Pad) and isinstance(t.path, Circle)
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
        ("task: {path: !Circle {radius: 0}}", "task.path.radius", "> 0"),
        ("plant: {discrete_contact_approximation: magic}", "plant.discrete_contact_approximation", "lagged"),
        ("robot: {urdf: nowhere/arm.urdf}", "robot.urdf", "existing URDF"),
        ("surface: !Sphere {radius: -0.1}", "surface.radius", "> 0"),
        ("surface: !Plane {normal: [0, 0, 0]}", "surface.normal", "non-zero"),
        ("surface: !Cylinder {mu: 3}", "surface.mu", "0 <= mu <= 2"),
        ("tip: !Ball {radius: 0.2}", "tip.radius", "0.001 to 0.05 m"),
        ("task: {path: !Polyline {waypoints: [[0.3, 0], [0.4, 0], [0.4, 0.1]], speed: -1}}", "task.path.speed",
         ">= 0"),
        ("task: {tool: sideways}", "task.tool", "fixed_pitch"),
        ("task: {force_profile: !Sinusoid {mean: 10, amplitude: 12}}", "task.force_profile.amplitude",
         "< mean"),
        ("task: {force_profile: !RampHold {force: 0}}", "task.force_profile.force", "> 0"),
        ("controller: {rbf: {centres: [40, 40, 40, 40, 0]}}", r"controller.rbf.centres\[4\]", "1 to 1000"),
        ("controller: {K_D: [1, 1, 1, 1, 0]}", r"controller.K_D\[4\]", "> 0"),
    ],
)
def test_out_of_range_is_refused_naming_key_and_range(tmp_path, text, key, allowed):
    with pytest.raises(ScenarioError, match=f"{key}.*out of range.*{allowed}"):
        load_scenario(write(tmp_path, text + "\n"))


@pytest.mark.parametrize(
    "text, keys, allowed",
    [
        ("task: {path: !Polyline {waypoints: [[0.3, 0], [0.31, 0], [0.31, 0.01]], blend_radius: 0.02}}",
         r"task.path.blend_radius", "overlap.*Polyline"),
        ("task: {force_profile: !Steps {levels: [5, 10], times: [0, 0.5]}}", r"task.force_profile.times\[1\]",
         "ramps would overlap"),
        ("task: {path: !Polyline {waypoints: [[0.3, 0], [0.4, 0]]}}", "task.path.waypoints", "allowed at least 3"),
        ("task: {force_profile: !Steps {levels: [5, 10], times: [0]}}", "task.force_profile.levels", "allowed equal lengths"),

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


def test_a_tag_picks_the_kind_and_only_its_keys_are_allowed(tmp_path):
    s = load_scenario(write(tmp_path, "surface: !Sphere {center: [0.35, 0, 0.08], radius: 0.09}\n"
                                      "tip: !Ball {radius: 0.012}\n"
                                      "task: {path: !FigureEight {center: [0, 0], amplitude: [0.03, 0.02]}, "
                                      "force_profile: !Steps {levels: [8, 12], times: [0, 5]}, tool: fixed_pitch}\n"))
    assert isinstance(s.surface, Sphere) and s.surface.radius == 0.09 and s.surface.mu == 0.2
    assert isinstance(s.tip, Ball) and s.tip.rho == 0.012
    assert isinstance(s.task.path, FigureEight) and isinstance(s.task.force_profile, Steps)
    with pytest.raises(ScenarioError, match=r"unknown key 'surface\.normal'.*'center', 'radius'"):
        load_scenario(write(tmp_path, "surface: !Sphere {normal: [0, 0, 1]}\n"))
    with pytest.raises(ScenarioError, match=r"surface: unknown tag !Cone: allowed !Table, !Plane, (.*, )?!Sphere, !Cylinder"):
        load_scenario(write(tmp_path, "surface: !Cone {radius: 0.1}\n"))
    with pytest.raises(ScenarioError, match=r"unknown key 'task\.path\.radius'.*'amplitude'"):
        load_scenario(write(tmp_path, "task: {path: !FigureEight {radius: 0.1}}\n"))


def test_a_base_of_the_same_kind_is_merged_into_and_of_another_kind_replaced(tmp_path):
    pipe = load_scenario("pipe")
    s = load_scenario(write(tmp_path, "base: pipe\nsurface: !Cylinder {radius: 0.07}\n"
                                      "task: {path: !Oscillation {amplitude: 0.02}}\n"))
    assert s.surface.radius == 0.07 and s.surface.point == pipe.surface.point and s.surface.length == 0.3
    assert s.task.path.amplitude == 0.02 and s.task.path.direction == pipe.task.path.direction
    t = load_scenario(write(tmp_path, "base: pipe\ntask: {path: !Circle {radius: 0.01}}\n"))
    assert isinstance(t.task.path, Circle) and t.task.path.center == Circle().center


def test_the_flat_form_of_earlier_versions_is_read_with_a_warning_naming_the_new_form(tmp_path):
    old = ("surface: {kind: sphere, point: [0.35, 0.0, 0.08], radius: 0.08, normal: [0, 0, 1]}\n"
           "tip: {shape: ball, radius: 0.01}\n"
           "task: {path: figure_eight, center_xy: [0.0, 0.0], amplitude: [0.03, 0.02], force: 12.0,"
           " force_ramp_time: 0.5, tool: fixed_pitch}\n")
    new = ("surface: !Sphere {center: [0.35, 0.0, 0.08], radius: 0.08}\ntip: !Ball {radius: 0.01}\n"
           "task: {path: !FigureEight {center: [0.0, 0.0], amplitude: [0.03, 0.02]},"
           " force_profile: !RampHold {force: 12.0, ramp_time: 0.5}, tool: fixed_pitch}\n")
    with pytest.warns(FutureWarning, match=r"flat form.*surface: !Sphere \{center: \[0\.35.*task\.path: !FigureEight"):
        a = load_scenario(write(tmp_path, old))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        b = load_scenario(write(tmp_path, new))
    assert dump_scenario(a) == dump_scenario(b)
    with pytest.raises(ScenarioError, match=r"task.path = 'spiral' is out of range.*'polyline'"):
        load_scenario(write(tmp_path, "task: {path: spiral}\n"))
    with pytest.raises(ScenarioError, match=r"surface.kind = 'cone' is out of range.*'sphere'"):
        load_scenario(write(tmp_path, "surface: {kind: cone}\n"))
    with pytest.raises(ScenarioError, match=r"tip.shape = 'needle' is out of range.*'ball'"):
        load_scenario(write(tmp_path, "tip: {shape: needle}\n"))


def test_every_shipped_scenario_is_in_the_tagged_form():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for name in available_scenarios():
            load_scenario(name)
    assert [str(w.message) for w in caught] == []


def test_an_untagged_section_sets_keys_of_the_kind_its_base_has(tmp_path):
    s = load_scenario(write(tmp_path, "base: ball\ntip: {hunt_crossley_dissipation: 5}\n"
                                      "task: {path: {center: [0.01, 0.0]}}\n"))
    assert isinstance(s.tip, Ball) and s.tip.radius == 0.01 and s.tip.hunt_crossley_dissipation == 5
    assert isinstance(s.task.path, FigureEight) and s.task.path.amplitude == [0.03, 0.02]
    t = load_scenario(write(tmp_path, "base: pipe\nsurface: {radius: 0.07}\n"))
    assert t.surface.radius == 0.07 and t.surface.length == 0.3 and type(t.surface).__name__ == "Cylinder"


def test_a_flat_file_keeps_its_defaults_and_has_its_typos_refused(tmp_path):
    with pytest.warns(FutureWarning):
        s = load_scenario(write(tmp_path, "surface: {kind: sphere}\n"))
    assert s.surface.radius == 0.1 and s.surface.center == [0.35, 0.0, 0.0]  # the flat form's defaults
    with pytest.raises(ScenarioError, match=r"unknown key 'surface\.raduis'"), pytest.warns(FutureWarning):
        load_scenario(write(tmp_path, "surface: {kind: sphere, raduis: 0.1}\n"))
    with pytest.raises(ScenarioError, match=r"unknown key 'tip\.raduis'"), pytest.warns(FutureWarning):
        load_scenario(write(tmp_path, "tip: {shape: ball, raduis: 0.02}\n"))


def test_a_field_that_a_config_does_not_have_cannot_be_set():
    s = Scenario()
    with pytest.raises(AttributeError, match=r"TaskConfig has no field 'radius' \(its fields: path, "):
        s.task.radius = 0.1
    with pytest.raises(AttributeError, match=r"Table has no field 'kind'"):
        s.surface.kind = "sphere"
    s.task.lap_period = 5.0
    assert s.task.lap_period == 5.0
