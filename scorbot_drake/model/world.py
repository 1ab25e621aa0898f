"""The SCORBOT-ER 4pc and its world: the arm's plant, the compliant table and the tip pad.

The contact (SPEC section 2; the design's reasons and measurements: docs/world.md):

- The table is a compliant hydroelastic box, top at z = table.top_z, E = 1e7 Pa, 50 mm thick
  (TableConfig).
- The tip is a rigid hydroelastic 20 x 20 mm flat pad whose side walls are undercut (a 12-triangle
  frustum, 14 x 14 mm top 3 mm above the 20 x 20 mm face): its contact normals stay vertical,
  and its side walls take no part in the contact when the pad sinks into the table.
- The discrete contact approximation is 'lagged' with Hunt-Crossley dissipation 10 s/m on both
  geometries.
- mu is set on both geometries: Drake combines two friction coefficients as 2 mu1 mu2 / (mu1 + mu2),
  which is mu when both are equal.

Only the pad carries collision geometry on the arm.

A task on another surface (`surface: !Sphere {...}`, `!Plane`, `!Cylinder`;
scorbot_drake/model/surfaces/) adds that surface's solid as one more compliant hydroelastic geometry
beside the table, of its own modulus, mu and dissipation; the tip then takes the surface's mu. A
ball tip (`tip: !Ball {...}`) takes the pad's place on the tool: a sphere whose lowest point, with
the tool pointing down, is where the pad's face was, and point D is its centre (frame
`tool_ball_center`); the pad keeps its visual only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    ProximityProperties,
    Role,
    RoleAssign,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.systems.framework import DiagramBuilder

from ..common.arm import (
    BALL_CENTER_FRAME,
    BASE_BODY,
    NUM_JOINTS,
    SURFACE_GEOMETRY,
    TABLE_GEOMETRY,
    TOOL_BODY,
    TOOL_TIP_FRAME,
)
from ..common.checks import (
    between,
    check_finite,
    config,
    nonneg,
    positive,
    require,
    vector,
)
from ..common.resources import MODEL_URL, add_package, resolve
from .surfaces.base import Body, Material


@config
class RobotConfig:
    """The arm (SPEC section 1)."""

    urdf: str = MODEL_URL
    """The model: a package://scorbot_drake/... URL (the package's own), a path relative to the
    package's data folder (models/scorbot.urdf, as older files say), or any other file path."""

    plant_urdf: str = ""
    """The simulated arm, when it is not the model: another URDF of the same arm (its joints and
    frames by the same names), e.g. an identified one or one whose masses differ, as a real arm
    differs from its model. Empty: the simulated arm is `urdf`. The controllers always use `urdf`."""
    initial_q: list[float] = field(default_factory=lambda: [0.0, -0.0646, -0.9669, -0.5393, 0.0])
    """Joint angles at t = 0 when no task sets them [rad] (near the circle's first point)."""
    mass_scale: float = 1.0
    """Scales the mass and inertia of every moving link of the simulated arm (the plant truth;
    not the tool, for which the sensor is tared); the controllers keep the URDF's nominal
    model. For uncertainty studies."""

    def check(self, key: str = "robot") -> None:
        vector(self.initial_q, f"{key}.initial_q", NUM_JOINTS)
        require(resolve(self.urdf).is_file(), f"{key}.urdf", "a path to an existing URDF file", self.urdf)
        require(not self.plant_urdf or resolve(self.plant_urdf).is_file(), f"{key}.plant_urdf",
                "empty (the simulated arm is robot.urdf), or a path to an existing URDF file", self.plant_urdf)
        between(self.mass_scale, f"{key}.mass_scale", 0.1, 10)


@config
class TableConfig(Material):
    """The compliant hydroelastic table, its top at z = top_z (SPEC section 2), of its material."""

    top_z: float = 0.0
    """Height of the table top in the world frame [m]."""
    center_xy: list[float] = field(default_factory=lambda: [0.3, 0.0])
    size_xy: list[float] = field(default_factory=lambda: [0.8, 0.8])
    thickness: float = 0.05
    """[m]"""

    def check(self, key: str = "table") -> None:
        super().check(key)
        check_finite(self.top_z, f"{key}.top_z")
        vector(self.center_xy, f"{key}.center_xy", 2)
        vector(self.size_xy, f"{key}.size_xy", 2, positive)
        positive(self.thickness, f"{key}.thickness")


@config
class Pad:
    """The URDF's rigid 20 x 20 mm flat pad, point D its face's centre: for a tool held normal to
    the surface (`tip: !Pad {}`, the default)."""

    hunt_crossley_dissipation: float = 10.0
    """[s/m]"""
    relaxation_time: float = 0.0
    """[s], SAP only."""

    shape = "pad"
    rho = 0.0
    """How far point D lies off the surface it touches [m]."""
    frame_name = TOOL_TIP_FRAME
    """The frame whose origin is point D."""

    def check(self, key: str = "tip") -> None:
        nonneg(self.hunt_crossley_dissipation, f"{key}.hunt_crossley_dissipation")
        nonneg(self.relaxation_time, f"{key}.relaxation_time")


@config
class Ball:
    """A sphere of `radius` in the pad's place, its lowest point where the pad's face was and point
    D its centre: for a tool held at a fixed pitch (`tip: !Ball {radius: 0.01}`)."""

    radius: float = 0.01
    """[m]"""
    compliant: bool = False
    """Compliant hydroelastic (of hydroelastic_modulus) instead of rigid."""
    hydroelastic_modulus: float = 1.0e7
    """E [Pa] of a compliant ball."""
    resolution_hint: float = 0.002
    """[m], the ball's mesh resolution."""
    hunt_crossley_dissipation: float = 10.0
    """[s/m]"""
    relaxation_time: float = 0.0
    """[s], SAP only."""

    shape = "ball"
    frame_name = BALL_CENTER_FRAME

    @property
    def rho(self) -> float:
        return self.radius

    def check(self, key: str = "tip") -> None:
        between(self.radius, f"{key}.radius", 0.001, 0.05, "m")
        positive(self.hydroelastic_modulus, f"{key}.hydroelastic_modulus")
        positive(self.resolution_hint, f"{key}.resolution_hint")
        nonneg(self.hunt_crossley_dissipation, f"{key}.hunt_crossley_dissipation")
        nonneg(self.relaxation_time, f"{key}.relaxation_time")


TIPS = [Pad, Ball]
"""The tips a scenario may name by YAML tag; the first is the default."""


@dataclass
class World:
    """Handles to what `add_world` put in the plant."""

    plant: MultibodyPlant
    scene_graph: SceneGraph | None
    model: object  # ModelInstanceIndex of the arm


def _with_material(props: ProximityProperties, mu: float, dissipation: float, relaxation_time: float):
    """Coulomb mu (static and dynamic), Hunt-Crossley dissipation and SAP's relaxation time."""
    AddContactMaterial(dissipation=dissipation, friction=CoulombFriction(mu, mu), properties=props)
    props.AddProperty("material", "relaxation_time", relaxation_time)
    return props


def compliant_properties(resolution_hint: float, modulus: float, mu: float, dissipation: float,
                         relaxation_time: float) -> ProximityProperties:
    """A compliant hydroelastic body's proximity properties."""
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(resolution_hint=resolution_hint, hydroelastic_modulus=modulus, properties=props)
    return _with_material(props, mu, dissipation, relaxation_time)


def table_properties(scenario) -> ProximityProperties:
    t = scenario.table
    # A box's resolution hint is not used (its mesh is the minimal one that carries the field).
    return compliant_properties(1.0, t.hydroelastic_modulus, t.mu, t.hunt_crossley_dissipation, t.relaxation_time)


def contact_mu(scenario) -> float:
    """mu of the task's contact: the task surface's solid's, or the table's."""
    return getattr(scenario.surface, "mu", scenario.table.mu)


def tip_frame_name(scenario) -> str:
    """The frame whose origin is point D: the pad's face centre, or a ball tip's centre."""
    return scenario.tip.frame_name


def tip_properties(scenario) -> ProximityProperties:
    tip = scenario.tip
    mu = contact_mu(scenario)
    if isinstance(tip, Ball) and tip.compliant:
        return compliant_properties(tip.resolution_hint, tip.hydroelastic_modulus, mu, tip.hunt_crossley_dissipation,
                                    tip.relaxation_time)
    props = ProximityProperties()
    if isinstance(tip, Ball):
        AddRigidHydroelasticProperties(tip.resolution_hint, props)
    else:
        AddRigidHydroelasticProperties(properties=props)
    return _with_material(props, mu, tip.hunt_crossley_dissipation, tip.relaxation_time)


def surface_properties(scenario) -> ProximityProperties:
    """The task surface's compliant hydroelastic material (scenario.surface)."""
    f = scenario.surface
    return compliant_properties(f.resolution_hint, f.hydroelastic_modulus, f.mu, f.hunt_crossley_dissipation,
                                f.relaxation_time)


def add_surface(plant: MultibodyPlant, scenario):
    """Registers the task's surface (unless it is the table itself) as a compliant body on the
    world; returns its GeometryId, or None."""
    if not isinstance(scenario.surface, Body):
        return None
    shape, X_WS = scenario.surface.build(scenario).shape_and_pose()
    gid = plant.RegisterCollisionGeometry(plant.world_body(), X_WS, shape, SURFACE_GEOMETRY, surface_properties(scenario))
    plant.RegisterVisualGeometry(plant.world_body(), X_WS, shape, SURFACE_GEOMETRY + "_visual", np.array([0.35, 0.5, 0.6, 1.0]))
    return gid


def add_bump(plant: MultibodyPlant, scenario):
    """A bump on the table (faults.bump_*): a compliant slab, of the table's material, whose top
    rises from the table top at x = bump_x to bump_height at x = bump_x + bump_length, where it
    ends in a drop; it spans the table in y and sinks into the table below. Returns its GeometryId."""
    f, t = scenario.faults, scenario.table
    h, L = f.bump_height, f.bump_length
    theta = math.atan2(h, L)
    length, thick = math.hypot(L, h), 0.02
    n = np.array([-math.sin(theta), 0.0, math.cos(theta)])  # the slab's top normal
    top_mid = np.array([f.bump_x + L / 2, t.center_xy[1], t.top_z + h / 2])
    X_WB = RigidTransform(RotationMatrix.MakeYRotation(-theta), top_mid - 0.5 * thick * n)
    box = Box(length, t.size_xy[1], thick)
    gid = plant.RegisterCollisionGeometry(plant.world_body(), X_WB, box, "table_bump", table_properties(scenario))
    plant.RegisterVisualGeometry(plant.world_body(), X_WB, box, "table_bump_visual", np.array([0.45, 0.35, 0.25, 1.0]))
    return gid


def add_table(plant: MultibodyPlant, scenario):
    """Registers the table box on the world body; returns its GeometryId."""
    t = scenario.table
    X_WT = RigidTransform([t.center_xy[0], t.center_xy[1], t.top_z - t.thickness / 2])
    box = Box(t.size_xy[0], t.size_xy[1], t.thickness)
    gid = plant.RegisterCollisionGeometry(plant.world_body(), X_WT, box, TABLE_GEOMETRY, table_properties(scenario))
    plant.RegisterVisualGeometry(plant.world_body(), X_WT, box, "table_visual", np.array([0.55, 0.45, 0.35, 1.0]))
    return gid


def add_arm(plant: MultibodyPlant, scenario, urdf: str | None = None):
    """Parses the URDF (robot.urdf, or urdf), welds its base at the world origin; returns the
    model instance. With a ball tip, adds the frame of its centre (point D) on the tool."""
    parser = Parser(plant)
    add_package(parser.package_map())  # for a model of one's own that names package://scorbot_drake/...
    (model,) = parser.AddModels(str(resolve(urdf or scenario.robot.urdf)))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_BODY, model))
    if isinstance(scenario.tip, Ball):
        tip = plant.GetFrameByName(TOOL_TIP_FRAME, model)
        plant.AddFrame(FixedOffsetFrame(BALL_CENTER_FRAME, tip, RigidTransform([0.0, 0.0, -scenario.tip.radius])))
    return model


def set_tip_properties(plant: MultibodyPlant, scene_graph: SceneGraph, scenario) -> None:
    """Replaces the URDF's pad properties with the scenario's (mu, dissipation, relaxation); a
    ball tip takes the pad's proximity role and a sphere centred on point D is registered."""
    tool = plant.GetBodyByName(TOOL_BODY)
    props = tip_properties(scenario)
    if isinstance(scenario.tip, Ball):
        for gid in plant.GetCollisionGeometriesForBody(tool):
            scene_graph.RemoveRole(plant.get_source_id(), gid, Role.kProximity)
        X_TB = plant.GetFrameByName(BALL_CENTER_FRAME).GetFixedPoseInBodyFrame()
        ball = Sphere(scenario.tip.radius)
        plant.RegisterCollisionGeometry(tool, X_TB, ball, "tip_ball", props)
        plant.RegisterVisualGeometry(tool, X_TB, ball, "tip_ball_visual", np.array([0.8, 0.8, 0.8, 1.0]))
        return
    for gid in plant.GetCollisionGeometriesForBody(tool):
        scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def add_world(builder: DiagramBuilder, scenario) -> World:
    """Adds the plant (the simulated arm: robot.plant_urdf, else robot.urdf; the table, gravity,
    contact settings) and its SceneGraph to builder."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    model = add_arm(plant, scenario, scenario.robot.plant_urdf or None)
    add_table(plant, scenario)
    add_surface(plant, scenario)
    if scenario.faults.bump_height > 0:
        add_bump(plant, scenario)
    set_tip_properties(plant, scene_graph, scenario)
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(scenario.gravity, float))
    plant.Finalize()
    return World(plant, scene_graph, model)


def make_arm_plant(scenario) -> MultibodyPlant:
    """A continuous plant of the arm alone (no table, no SceneGraph), for kinematics and models.

    Controllers keep their own plant built from the same URDF and a private context.
    """
    plant = MultibodyPlant(time_step=0.0)
    add_arm(plant, scenario)
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(scenario.gravity, float))
    plant.Finalize()
    return plant


def scale_arm_masses(plant: MultibodyPlant, model, context, scale: float) -> None:
    """Multiplies the mass (and so the inertia: Drake keeps unit inertias) of every moving link
    of the arm by scale, in the plant's context (robot.mass_scale). The tool beyond the F/T
    sensor keeps its mass: the sensor is tared for it."""
    for index in plant.GetBodyIndices(model):
        body = plant.get_body(index)
        if body.name() not in (BASE_BODY, TOOL_BODY):
            body.SetMass(context, body.default_mass() * float(scale))
