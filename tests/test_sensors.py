"""ForceTorqueSensor: its sign and frame (SPEC section 2).

Alone: fixed reaction-force and pose inputs built by hand from a known contact wrench give back
lambda and F_E in closed form. In the plant: its lambda and F_E equal the contact wrench of
ContactResults (on the tool, shifted to D), in a pressed case and in a sliding case.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from scorbot_drake.common.arm import SENSOR_JOINT, TOOL_BODY, TOOL_TIP_FRAME
from scorbot_drake.common.ports import READING
from scorbot_drake.model.world import add_world
from scorbot_drake.scenario.schema import Scenario
from scorbot_drake.station.builder import build_diagram
from scorbot_drake.station.sensors import (
    MEASUREMENT,
    ForceTorqueSensor,
    SensorConditioning,
    SensorConfig,
)
from scorbot_drake.station.statics import hold_torque

G = 9.81


@pytest.fixture(scope="module")
def world():
    from scorbot_drake.scenario.schema import Scenario

    return add_world(DiagramBuilder(), Scenario())


def fixed_inputs(world, q, f_c_W, tau_c_W):
    """Reaction on the tool at its frame origin (in the tool frame) when the environment applies
    (tau_c_W, f_c_W) at D and gravity acts on the tool, the arm at q: the tool's balance, by hand.
    Returns (reaction forces, plant state [q; 0], the tool's pose X_WB from Drake)."""
    plant = world.plant
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, q)
    tool = plant.GetBodyByName(TOOL_BODY)
    X_WB = tool.EvalPoseInWorld(pc)
    m = tool.default_mass()
    p_Bcm = tool.default_spatial_inertia().get_com()
    p_BD = plant.GetFrameByName(TOOL_TIP_FRAME).GetFixedPoseInBodyFrame().translation()
    R = X_WB.rotation().matrix()
    f_g = np.array([0, 0, -m * G])
    # About Bo, world frame: moments of contact (at D) and gravity (at the centre of mass).
    tau_Bo = tau_c_W + np.cross(R @ p_BD, f_c_W) + np.cross(R @ p_Bcm, f_g)
    f_react_W = -(f_c_W + f_g)
    tau_react_W = -tau_Bo
    react = [SpatialForce() for _ in range(plant.num_joints())]
    react[int(plant.GetJointByName(SENSOR_JOINT).index())] = SpatialForce(R.T @ tau_react_W, R.T @ f_react_W)
    return react, np.concatenate([q, np.zeros(5)]), X_WB


@pytest.mark.parametrize("q", [(0.0, -0.4, 1.2, 0.8, 0.0), (0.3, -0.2, 0.9, 1.1, 0.7)])
def test_sensor_alone_closed_form(world, q):
    sensor = ForceTorqueSensor(world.plant)
    ctx = sensor.CreateDefaultContext()
    f_c = np.array([-1.5, 0.7, 10.0])
    tau_c = np.array([0.01, -0.02, 0.003])
    react, x, X_WB = fixed_inputs(world, np.array(q), f_c, tau_c)
    sensor.GetInputPort("reaction_forces").FixValue(ctx, react)
    sensor.GetInputPort("plant_state").FixValue(ctx, x)
    R_WD = X_WB.rotation().matrix()  # the tip frame is parallel to the tool frame
    assert_allclose(sensor.tool_pose(ctx).rotation().matrix(), R_WD, atol=1e-12)  # the chain's pose is Drake's
    assert sensor.GetOutputPort("lambda").Eval(ctx)[0] == pytest.approx(10.0, abs=1e-12)
    F_E = sensor.GetOutputPort("F_E").Eval(ctx)
    assert_allclose(F_E[:3], R_WD.T @ tau_c, atol=1e-12)
    assert_allclose(F_E[3:], R_WD.T @ (f_c - [0, 0, 10.0]), atol=1e-12)
    assert_allclose(sensor.GetOutputPort("wrench_D_W").Eval(ctx), np.concatenate([tau_c, f_c]), atol=1e-12)


def test_no_contact_reads_zero_after_tare(world):
    sensor = ForceTorqueSensor(world.plant)
    ctx = sensor.CreateDefaultContext()
    react, x, _ = fixed_inputs(world, np.array([2.0, 0.4, -1.0, 0.3, 0.2]), np.zeros(3), np.zeros(3))
    sensor.GetInputPort("reaction_forces").FixValue(ctx, react)
    sensor.GetInputPort("plant_state").FixValue(ctx, x)
    assert_allclose(sensor.GetOutputPort("wrench_D_W").Eval(ctx), np.zeros(6), atol=1e-14)


def test_low_pass_filter_is_first_order(world):
    fc, dt = 20.0, 0.001
    ideal = ForceTorqueSensor(world.plant)
    ideal_ctx = ideal.CreateDefaultContext()
    q_down = np.array(Scenario().robot.initial_q)
    q_down[3] = -np.pi / 2 - q_down[1] - q_down[2]  # the tool pointing straight down
    react, x, _ = fixed_inputs(world, q_down, np.array([0, 0, 10.0]), np.zeros(3))
    ideal.GetInputPort("reaction_forces").FixValue(ideal_ctx, react)
    ideal.GetInputPort("plant_state").FixValue(ideal_ctx, x)
    # The conditioning alone, on the ideal sensor's measurement of that wrench.
    sensor = SensorConditioning(SensorConfig(cutoff_frequency=fc), time_step=dt)
    ctx = sensor.CreateDefaultContext()
    sensor.GetInputPort("measurement").FixValue(ctx, ideal.GetOutputPort("measurement").Eval(ideal_ctx))
    assert ideal.GetOutputPort("lambda").Eval(ideal_ctx)[0] == pytest.approx(10.0, rel=1e-12)
    assert_allclose(MEASUREMENT.split(ideal.GetOutputPort("measurement").Eval(ideal_ctx))["w_D"][3:], [0, 0, -10.0],
                    atol=1e-12)  # the tip frame points down: the push is -z in D
    sim = Simulator(sensor, ctx)
    a = np.exp(-2 * np.pi * fc * dt)
    # Before any update the output already sees the present raw reading: y = (1 - a) 10.
    assert sensor.GetOutputPort("lambda").Eval(ctx)[0] == pytest.approx(10.0 * (1 - a), rel=1e-12)
    sim.AdvanceTo(0.0505)  # updates at 0, 1, ..., 50 ms: 51 of them, then the sample of 51 ms
    assert sensor.GetOutputPort("lambda").Eval(ctx)[0] == pytest.approx(10.0 * (1 - a**52), rel=1e-9)
    with pytest.raises(ValueError, match="SensorConditioning"):
        ForceTorqueSensor(world.plant, SensorConfig(cutoff_frequency=fc))


def contact_wrench_at_D(station, context):
    """The environment's wrench on the tool from ContactResults, shifted to D, world frame."""
    plant = station.plant
    pc = plant.GetMyContextFromRoot(context)
    cr = plant.get_contact_results_output_port().Eval(pc)
    inspector = station.world.scene_graph.model_inspector()
    p_WD = plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(pc).translation()
    total = np.zeros(6)
    for i in range(cr.num_hydroelastic_contacts()):
        info = cr.hydroelastic_contact_info(i)
        body_M = plant.GetBodyFromFrameId(inspector.GetFrameId(info.contact_surface().id_M()))
        F = info.F_Ac_W() if body_M.name() == TOOL_BODY else -info.F_Ac_W()
        F_D = F.Shift(p_WD - info.contact_surface().centroid())
        total += np.concatenate([F_D.rotational(), F_D.translational()])
    return total


def run_arm(paper, qdot_tip_x, duration, check, push_x=0.0):
    """The arm on the table held by the statics torque for 10 N, plus a push push_x along x.

    check(station, context, m_a) is called every 5 ms after 0.1 s, with m_a the tool's inertial
    force (its mass times the finite-difference acceleration of its centre of mass over the last
    step): the sensor, which neglects it, must differ from ContactResults by that much only.
    """
    station = build_diagram(paper)
    d, plant = station.diagram, station.plant
    ctx = d.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(ctx)
    q0 = np.array(paper.robot.initial_q)
    plant.SetPositions(pc, q0)
    tip = plant.GetFrameByName(TOOL_TIP_FRAME)
    W = plant.world_frame()
    for _ in range(20):  # the shoulder angle that puts D on the table top (Newton on z_D)
        J = plant.CalcJacobianTranslationalVelocity(pc, JacobianWrtVariable.kV, tip, np.zeros(3), W, W)
        q0[1] -= tip.CalcPoseInWorld(pc).translation()[2] / J[2, 1]
        plant.SetPositions(pc, q0)
    assert abs(tip.CalcPoseInWorld(pc).translation()[2]) < 1e-12
    plant.SetVelocities(pc, np.linalg.pinv(J) @ [qdot_tip_x, 0.0, 0.0])
    d.GetInputPort("actuation").FixValue(ctx, hold_torque(plant, pc, 10.0) + J[0] * push_x)
    tool = plant.GetBodyByName(TOOL_BODY)
    m, p_com = tool.default_mass(), tool.default_spatial_inertia().get_com()

    def v_com():
        Jc = plant.CalcJacobianTranslationalVelocity(pc, JacobianWrtVariable.kV, tool.body_frame(), p_com, W, W)
        return Jc @ plant.GetVelocities(pc)

    sim = Simulator(d, ctx)
    sim.Initialize()
    dt = paper.plant.time_step
    n_checks, v_prev = 0, v_com()
    for k in range(1, int(round(duration / dt)) + 1):
        sim.AdvanceTo(k * dt)
        v = v_com()
        if k * dt > 0.1 and k % 5 == 0:
            check(station, ctx, m * (v - v_prev) / dt)
            n_checks += 1
        v_prev = v
    assert n_checks > 10


def test_sensor_matches_contact_results_pressed(paper):
    def check(station, ctx, m_a):
        w = contact_wrench_at_D(station, ctx)
        assert w[5] == pytest.approx(10.0, rel=0.01)  # pressed, settled
        d = station.diagram
        assert d.GetOutputPort("lambda").Eval(ctx)[0] == pytest.approx(w[5], abs=1e-3)
        assert_allclose(d.GetOutputPort("wrench_D_W").Eval(ctx), w, atol=1e-3)
        assert_allclose(d.GetOutputPort("F_E").Eval(ctx), 0.0, atol=1e-2)

    run_arm(paper, 0.0, 0.3, check)


def test_sensor_matches_contact_results_sliding(paper):
    seen_sliding = []

    def check(station, ctx, m_a):
        d, plant = station.diagram, station.plant
        pc = plant.GetMyContextFromRoot(ctx)
        w = contact_wrench_at_D(station, ctx)
        w[3:] -= m_a  # what a sensor that neglects the tool's inertia reads
        lam = d.GetOutputPort("lambda").Eval(ctx)[0]
        assert lam == pytest.approx(w[5], abs=5e-3)
        # F_E in the tip frame against the contact wrench less its normal force, re-expressed.
        R_WD = plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(pc).rotation().matrix()
        rest = w.copy()
        rest[5] -= lam
        F_E = d.GetOutputPort("F_E").Eval(ctx)
        assert_allclose(F_E[3:], R_WD.T @ rest[3:], atol=5e-3)
        assert_allclose(F_E[:3], R_WD.T @ rest[:3], atol=2e-3)
        v_tip = plant.GetFrameByName(TOOL_TIP_FRAME).CalcSpatialVelocityInWorld(pc).translational()
        assert lam > 5.0  # in contact
        if v_tip[0] > 0.005:
            # Sliding along +x: the friction force on the tool opposes it and is about mu lambda
            # (the tool tilts by about 1.3 deg under this open-loop push, which shifts the ratio).
            f_W = R_WD @ F_E[3:]
            assert f_W[0] < -1.0
            assert np.hypot(f_W[0], f_W[1]) / lam == pytest.approx(0.2, rel=0.15)
            seen_sliding.append(True)

    run_arm(paper, 0.05, 0.2, check, push_x=2.5)
    assert len(seen_sliding) >= 5


@pytest.mark.parametrize("q", [(0.0, -0.065, -0.967, -0.539, 0.0), (0.3, -0.2, 0.9, 1.1, 0.7)])
def test_the_wrench_split_at_a_given_pose_is_the_sensors_formula_there(world, q):
    """WrenchSplit (the hardware mode's, before the controller): from a wrench at D in D and the
    joint angles it is given (the encoders'), lambda = f . (R_WD^T z_W), F_E = w less lambda n on
    its force, wrench_D_W = w in W, with R_WD from Drake's own kinematics at those angles."""
    from scorbot_drake.station.sensors import ForceTorqueSensor
    from scorbot_drake.station.wrench_split import WrenchSplit

    split = WrenchSplit(ForceTorqueSensor(world.plant))
    ctx = split.CreateDefaultContext()
    w = np.array([0.02, -0.03, 0.01, 1.5, -2.0, -9.0])  # [moment; force] at D in D
    split.GetInputPort("wrench_D").FixValue(ctx, w)
    split.GetInputPort("plant_state").FixValue(ctx, np.concatenate([q, np.full(5, 0.3)]))
    reading = READING.split(split.GetOutputPort("reading").Eval(ctx))
    pc = world.plant.CreateDefaultContext()
    world.plant.SetPositions(pc, q)
    R = world.plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(pc).rotation().matrix()
    n_D = R.T @ np.array([0.0, 0.0, 1.0])
    lam = w[3:] @ n_D
    assert_allclose(reading["lambda"], [lam], atol=1e-12)
    assert_allclose(reading["F_E"], np.concatenate([w[:3], w[3:] - lam * n_D]), atol=1e-12)
    assert_allclose(reading["wrench_D_W"], np.concatenate([R @ w[:3], R @ w[3:]]), atol=1e-12)
