"""A test rig for the tip-table contact alone: the tool tip on a gantry, pressed and slid.

The arm's controller is not needed to measure the contact law itself, so the rig carries the
tip geometry (the URDF's pad mesh with the scenario's properties, or a sphere for comparison) on a
body that moves on prismatic x, y and z joints over the scenario's table, in the scenario's plant
config. A constant force presses it down by `normal_force`, and a velocity servo on x slides it
at `speed`. `slide()` reports the tangential/normal ratio and the normal force from
ContactResults in steady sliding, and the plant's cost per step.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Mesh,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from ..common.resources import model_dir
from ..model.world import add_table, tip_properties

SLIDER_MASS = 2.0


@dataclass
class TipSpec:
    """The tip under test: the project's pad, or a sphere (rigid or compliant)."""

    shape: str = "pad"  # "pad" or "sphere"
    radius: float = 0.01
    compliant: bool = False
    hydroelastic_modulus: float = 1e7
    resolution_hint: float = 0.002


@dataclass
class SlideResult:
    ratio: float
    """mean T / N over the steady window."""
    normal_force_mean: float
    normal_force_min: float
    normal_force_std: float
    speed: float
    """mean sliding speed over the window."""
    us_per_step: float
    """wall microseconds per plant step of the rig diagram, timed in one AdvanceTo."""
    contact_lost_steps: int


class _RigDriver(LeafSystem):
    """u = [c (v_d(t) - xdot), -c ydot, m g - N_d(t)] on the gantry's x, y, z actuators."""

    def __init__(self, normal_force, speed, t_press, t_slide, gain=1000.0):
        super().__init__()
        self._state = self.DeclareVectorInputPort(name="state", size=6)
        self.DeclareVectorOutputPort(name="u", size=3, calc=self._calc)
        self._N, self._v, self._t_press, self._t_slide, self._c = normal_force, speed, t_press, t_slide, gain

    def _calc(self, context, out: BasicVector):
        t = context.get_time()
        v = self._state.Eval(context)[3:]
        ramp = lambda t, T: float(np.clip(t / T, 0, 1))
        N = self._N * ramp(t, self._t_press)
        vd = self._v * ramp(t - self._t_press, self._t_slide)
        out.SetFromVector([self._c * (vd - v[0]), -self._c * v[1], SLIDER_MASS * 9.81 - N])


def build_rig(scenario, tip: TipSpec, normal_force: float, speed: float, t_press=0.2, t_slide=0.2):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    add_table(plant, scenario)
    inertia = SpatialInertia(SLIDER_MASS, np.zeros(3), UnitInertia.SolidCube(0.02))
    bodies = [plant.AddRigidBody(n, inertia) for n in ("gx", "gy")]
    slider = plant.AddRigidBody("slider", inertia)
    frames = [plant.world_frame(), bodies[0].body_frame(), bodies[1].body_frame(), slider.body_frame()]
    for i, axis in enumerate(np.eye(3)):
        j = plant.AddJoint(PrismaticJoint(f"p{i}", frames[i], frames[i + 1], axis))
        plant.AddJointActuator(f"a{i}", j)
    # The gantry's helper bodies are massless in effect: the slider carries the mass of interest.
    if tip.shape == "pad":
        props = tip_properties(scenario)
        # Same pose as in the URDF: mesh z into the pad, bottom face at the body origin.
        plant.RegisterCollisionGeometry(
            slider, RigidTransform(RollPitchYaw(0, 0, 0), [0, 0, 0]), Mesh(str(model_dir() / "tip_pad.obj")), "tip", props
        )
    else:
        props = ProximityProperties()
        if tip.compliant:
            AddCompliantHydroelasticProperties(tip.resolution_hint, tip.hydroelastic_modulus, props)
        else:
            AddRigidHydroelasticProperties(tip.resolution_hint, props)
        AddContactMaterial(
            dissipation=scenario.tip.hunt_crossley_dissipation,
            friction=CoulombFriction(scenario.table.mu, scenario.table.mu),
            properties=props,
        )
        props.AddProperty("material", "relaxation_time", scenario.tip.relaxation_time)
        plant.RegisterCollisionGeometry(slider, RigidTransform([0, 0, tip.radius]), Sphere(tip.radius), "tip", props)
    plant.Finalize()
    driver = builder.AddNamedSystem("driver", _RigDriver(normal_force, speed, t_press, t_slide))
    builder.Connect(plant.get_state_output_port(), driver.get_input_port())
    builder.Connect(driver.get_output_port(), plant.get_actuation_input_port())
    diagram = builder.Build()
    return diagram, plant


def slide(
    scenario,
    tip: TipSpec | None = None,
    normal_force: float = 10.0,
    speed: float = 0.03,
    duration: float = 1.5,
    window: float = 0.5,
    x0: float = 0.3,
) -> SlideResult:
    """Presses the tip at normal_force, slides it at speed, measures over the last window."""
    tip = tip or TipSpec()
    scenario = copy.deepcopy(scenario)
    diagram, plant = build_rig(scenario, tip, normal_force, speed)
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(pc, [x0, 0.0, scenario.table.top_z])
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    dt = scenario.plant.time_step
    T, N, V = [], [], []
    lost = 0
    steps = int(round(duration / dt))
    for k in range(1, steps + 1):
        simulator.AdvanceTo(k * dt)
        if k * dt <= duration - window:
            continue
        cr = plant.get_contact_results_output_port().Eval(pc)
        f = np.zeros(3)
        for i in range(cr.num_hydroelastic_contacts()):
            info = cr.hydroelastic_contact_info(i)
            # Force on the body of geometry M; the slider's is M or N.
            sign = 1.0 if plant.GetBodyFromFrameId(
                diagram.GetSubsystemByName("scene_graph").model_inspector().GetFrameId(info.contact_surface().id_M())
            ).name() == "slider" else -1.0
            f += sign * info.F_Ac_W().translational()
        if f[2] <= 0:
            lost += 1
        T.append(np.hypot(f[0], f[1]))
        N.append(f[2])
        V.append(plant.GetVelocities(pc)[0])
    # Timing: a second run in one AdvanceTo, so that the Python loop above is not counted.
    context2 = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context2), [x0, 0.0, scenario.table.top_z])
    simulator2 = Simulator(diagram, context2)
    simulator2.Initialize()
    t_start = time.perf_counter()
    simulator2.AdvanceTo(duration)
    wall = time.perf_counter() - t_start
    T, N = np.array(T), np.array(N)
    return SlideResult(
        ratio=float(np.mean(T) / np.mean(N)) if np.mean(N) > 0 else float("nan"),
        normal_force_mean=float(np.mean(N)),
        normal_force_min=float(np.min(N)),
        normal_force_std=float(np.std(N)),
        speed=float(np.mean(V)),
        us_per_step=1e6 * wall / steps,
        contact_lost_steps=lost,
    )
