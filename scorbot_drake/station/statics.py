"""The arm held by a constant torque, pressing on the table: what statics says, and a run of it.

With the tool at rest on the table, the joint torque that makes the tip press down with a
normal force lambda (and nothing else) balances gravity and the contact force:

    u = -tau_g(q) - J_h(q)^T lambda

tau_g being Drake's gravity generalized force and J_h = d z_D / dq. `press()` applies it as a
constant actuation to the plant-only diagram and reports the force the sensor measures after
the contact settles, beside lambda, and the plant's cost per step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator

from ..common.arm import TOOL_TIP_FRAME
from ..common.checks import ScenarioError
from ..model.surfaces.plane import Table
from ..model.world import Pad
from .builder import build_diagram


def hold_torque(plant, plant_context, normal_force: float) -> np.ndarray:
    """u = -tau_g(q) - J_h^T lambda at the context's q (velocities taken as zero)."""
    tip = plant.GetFrameByName(TOOL_TIP_FRAME)
    J = plant.CalcJacobianTranslationalVelocity(
        plant_context, JacobianWrtVariable.kV, tip, np.zeros(3), plant.world_frame(), plant.world_frame()
    )
    return -plant.CalcGravityGeneralizedForces(plant_context) - J[2] * normal_force


@dataclass
class PressResult:
    normal_force: float
    """lambda commanded through statics [N]."""
    lambda_measured: float
    """The sensor's lambda at the end [N]."""
    contact_force_z: float
    """The same from ContactResults [N]."""
    lambda_min_after_settle: float
    tip_z: float
    """Height of point D at the end (negative: sunk into the table) [m]."""
    us_per_step: float


def press(scenario, normal_force: float = 10.0, duration: float = 1.0, q0=None) -> PressResult:
    """Holds the arm at q0 (default scenario.robot.initial_q) by the statics torque and runs.
    The torque presses the pad straight down on the table: a scenario on another surface, or
    with a ball tip, is refused."""
    if not isinstance(scenario.surface, Table) or not isinstance(scenario.tip, Pad):
        raise ScenarioError(f"press holds the pad on the table only: scenario '{scenario.name}' has surface "
                            f"!{type(scenario.surface).__name__} and tip !{type(scenario.tip).__name__}")
    station = build_diagram(scenario)
    diagram, plant = station.diagram, station.plant
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(pc, np.asarray(scenario.robot.initial_q if q0 is None else q0, float))
    u = hold_torque(plant, pc, normal_force)
    diagram.GetInputPort("actuation").FixValue(context, u)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    settle = min(0.5, duration / 2)
    t0 = time.perf_counter()
    simulator.AdvanceTo(settle)
    lam_min = np.inf
    dt = scenario.plant.time_step
    n = int(round((duration - settle) / (10 * dt)))
    for k in range(1, n + 1):  # sample every 10 steps: a 1/10 of the steps cost a Python call
        simulator.AdvanceTo(settle + 10 * k * dt)
        lam_min = min(lam_min, diagram.GetOutputPort("lambda").Eval(context)[0])
    wall = time.perf_counter() - t0
    lam = float(diagram.GetOutputPort("lambda").Eval(context)[0])
    cr = diagram.GetOutputPort("contact_results").Eval(context)
    fz = sum(abs(cr.hydroelastic_contact_info(i).F_Ac_W().translational()[2]) for i in range(cr.num_hydroelastic_contacts()))
    tip_z = plant.GetFrameByName(TOOL_TIP_FRAME).CalcPoseInWorld(pc).translation()[2]
    return PressResult(normal_force, lam, float(fz), float(lam_min), float(tip_z), 1e6 * wall / (duration / dt))
