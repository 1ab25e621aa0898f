"""One builder: a scenario (and optionally a controller) in, a Drake Diagram out.

Systems are named `plant`, `scene_graph`, `joint_friction`, `ft_sensor` (and `controller`,
`reference` where given). Without a controller the plant's actuation is exported as the diagram
input `actuation`; the measured signals are exported as outputs `plant_state`, `lambda`, `F_E`,
`wrench_D_W`, `contact_results`, `joint_friction`. Headless unless scenario.visualize is set.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem

from .friction import JointFriction
from .scenario import Scenario
from .sensors import ForceTorqueSensor
from .world import World, add_world


@dataclass
class Station:
    """The built diagram with handles to its named systems."""

    diagram: Diagram
    world: World
    joint_friction: JointFriction
    ft_sensor: ForceTorqueSensor
    controller: LeafSystem | None = None

    @property
    def plant(self):
        return self.world.plant


def add_station(builder: DiagramBuilder, scenario: Scenario):
    """Adds plant, scene graph, joint friction and sensor to builder and wires them."""
    world = add_world(builder, scenario)
    plant = world.plant
    friction = builder.AddNamedSystem("joint_friction", JointFriction(scenario.joint_friction, scenario.disturbance))
    builder.Connect(plant.get_state_output_port(world.model), friction.get_input_port())
    builder.Connect(friction.GetOutputPort("generalized_force"), plant.get_applied_generalized_force_input_port())
    sensor = builder.AddNamedSystem(
        "ft_sensor", ForceTorqueSensor(plant, scenario.sensor, time_step=scenario.plant.time_step)
    )
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    if scenario.visualize:
        from pydrake.geometry import MeshcatVisualizer, StartMeshcat

        MeshcatVisualizer.AddToBuilder(builder, world.scene_graph, StartMeshcat())
    return world, friction, sensor


def build_diagram(scenario: Scenario, controller: LeafSystem | None = None) -> Station:
    """Builds the diagram of scenario. A controller, if given, must have the input ports
    `plant_state`, `lambda`, `F_E` (and any others, connected by the caller beforehand is not
    possible here, so later issues extend this builder) and the output port `actuation`."""
    builder = DiagramBuilder()
    world, friction, sensor = add_station(builder, scenario)
    plant = world.plant
    if controller is None:
        builder.ExportInput(plant.get_actuation_input_port(world.model), "actuation")
    else:
        builder.AddNamedSystem("controller", controller)
        builder.Connect(plant.get_state_output_port(world.model), controller.GetInputPort("plant_state"))
        builder.Connect(sensor.GetOutputPort("lambda"), controller.GetInputPort("lambda"))
        builder.Connect(sensor.GetOutputPort("F_E"), controller.GetInputPort("F_E"))
        builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(world.model))
    builder.ExportOutput(plant.get_state_output_port(world.model), "plant_state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    for name in ("lambda", "F_E", "wrench_D_W"):
        builder.ExportOutput(sensor.GetOutputPort(name), name)
    builder.ExportOutput(friction.GetOutputPort("friction"), "joint_friction")
    diagram = builder.Build()
    diagram.set_name("scorbot_station")
    return Station(diagram, world, friction, sensor, controller)
