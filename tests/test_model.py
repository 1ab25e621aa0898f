"""The arm's model: models/scorbot.urdf against SPEC section 1.

Pins: Drake's forward kinematics of `tool_tip` equals the DH table's (an independent numpy
product of DH transforms) at random poses to 1e-9 m; the home pose; the total mass 10.8 kg;
five actuators whose rotor inertia, gear ratio, reflected inertia and effort limit are the SPEC's
as read back from the plant; the mass beyond the sensor; the committed URDF is the generator's.
"""

import importlib.util
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.framework import DiagramBuilder

from scorbot_drake.common.arm import (
    JOINT_NAMES,
    SENSOR_JOINT,
    TIP_GEOMETRY,
    TOOL_TIP_FRAME,
)
from scorbot_drake.common.resources import add_package, model_dir
from scorbot_drake.model.world import add_world, make_arm_plant

DH = [  # theta offset, d, a, alpha (SPEC section 1)
    (0.0, 0.349, 0.016, math.pi / 2),
    (0.0, 0.0, 0.221, 0.0),
    (0.0, 0.0, 0.221, 0.0),
    (math.pi / 2, 0.0, 0.0, math.pi / 2),
    (0.0, 0.145, 0.0, 0.0),
]


def dh_forward(q):
    X = np.eye(4)
    for qi, (off, d, a, alpha) in zip(q, DH):
        th = qi + off
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
        X = X @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])
    return X


@pytest.fixture(scope="module")
def arm():
    from scorbot_drake.scenario.schema import Scenario

    plant = make_arm_plant(Scenario())
    return plant, plant.CreateDefaultContext()


def test_forward_kinematics_matches_dh_table(arm):
    plant, ctx = arm
    tip = plant.GetFrameByName(TOOL_TIP_FRAME)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(lo, hi)
        plant.SetPositions(ctx, q)
        X = tip.CalcPoseInWorld(ctx).GetAsMatrix4()
        assert_allclose(X[:3, 3], dh_forward(q)[:3, 3], atol=1e-9)
        assert_allclose(X[:3, :3], dh_forward(q)[:3, :3], atol=1e-9)


def test_home_pose(arm):
    plant, ctx = arm
    plant.SetPositions(ctx, [0, 2.09925, -1.65843, -1.54994, 0])
    p = plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(ctx).translation()
    assert_allclose(p, [0.1693, 0.0, 0.5043], atol=1e-3)


def test_tool_points_down_when_pitch_sum_is_minus_half_pi(arm):
    plant, ctx = arm
    plant.SetPositions(ctx, [0.3, 0.2, -1.0, -0.5 * math.pi + 0.8, 0.7])
    R = plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(ctx).rotation().matrix()
    assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)


def test_total_mass_and_mass_beyond_sensor(arm):
    plant, ctx = arm
    assert plant.CalcTotalMass(ctx) == pytest.approx(10.8, abs=1e-12)
    tool = plant.GetJointByName(SENSOR_JOINT).child_body()
    assert tool.default_mass() <= 0.05


def test_joints_limits_and_actuators(arm):
    plant, _ = arm
    assert plant.num_positions() == 5 and plant.num_actuators() == 5
    ratios = [638, 511, 511, 126, 126]
    ranges = [(-155, 155), (-35, 130), (-130, 130), (-130, 130), (-570, 570)]
    speeds = [20, 26, 26, 83, 106]
    for i, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name)
        assert_allclose(np.degrees([joint.position_lower_limits()[0], joint.position_upper_limits()[0]]), ranges[i])
        assert_allclose(np.degrees(joint.velocity_upper_limits()[0]), speeds[i])
        act = plant.GetJointActuatorByName(f"{name}_motor")
        assert act.joint().name() == name
        assert act.default_rotor_inertia() == pytest.approx(2e-6)
        assert act.default_gear_ratio() == pytest.approx(ratios[i])
        # The reflected inertia the plant adds to the joint: rotor inertia times ratio squared.
        assert act.default_reflected_inertia() == pytest.approx(2e-6 * ratios[i] ** 2)
        assert act.effort_limit() == pytest.approx(0.106 * ratios[i])


def test_reflected_inertia_enters_the_mass_matrix(arm):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant, ctx = arm
    plant.SetPositions(ctx, np.zeros(5))
    M = plant.CalcMassMatrix(ctx)
    bare = MultibodyPlant(0.0)
    parser = Parser(bare)
    add_package(parser.package_map())
    parser.AddModels(str(model_dir() / "scorbot.urdf"))
    bare.WeldFrames(bare.world_frame(), bare.GetFrameByName("base_link"))
    bare.Finalize()
    bctx = bare.CreateDefaultContext()
    for i in bare.GetJointActuatorIndices():
        bare.get_joint_actuator(i).SetRotorInertia(bctx, 0.0)
    M0 = bare.CalcMassMatrix(bctx)
    assert_allclose(np.diag(M - M0), 2e-6 * np.array([638, 511, 511, 126, 126]) ** 2, rtol=1e-12)


def test_committed_urdf_is_the_generators():
    spec = importlib.util.spec_from_file_location("generate_urdf", model_dir() / "generate_urdf.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert (model_dir() / "scorbot.urdf").read_text() == gen.urdf()
    assert (model_dir() / "tip_pad.obj").read_text() == gen.pad_obj()


def test_world_tip_properties_come_from_the_scenario(paper):
    paper.table.mu = 0.35
    paper.tip.hunt_crossley_dissipation = 7.0
    world = add_world(DiagramBuilder(), paper)
    inspector = world.scene_graph.model_inspector()
    (gid,) = world.plant.GetCollisionGeometriesForBody(world.plant.GetBodyByName("tool"))
    assert inspector.GetName(gid).endswith(TIP_GEOMETRY)
    props = inspector.GetProximityProperties(gid)
    assert props.GetProperty("material", "coulomb_friction").dynamic_friction() == pytest.approx(0.35)
    assert props.GetProperty("material", "hunt_crossley_dissipation") == pytest.approx(7.0)
    assert props.HasProperty("hydroelastic", "compliance_type")


def test_drakes_own_parser_loads_the_model_with_a_scene_graph_and_no_package_map():
    """What `python -m pydrake.visualization.model_visualizer models/scorbot.urdf` does: the pad's
    mesh is found beside the URDF."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001), builder)
    (model,) = Parser(plant).AddModels(str(model_dir() / "scorbot.urdf"))
    plant.Finalize()
    assert plant.num_actuators() == 5
    inspector = scene_graph.model_inspector()
    names = [inspector.GetName(g) for g in inspector.GetAllGeometryIds()]
    assert any(n.endswith("tip_pad") for n in names), names
