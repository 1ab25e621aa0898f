"""One builder: a scenario (and optionally a controller) in, a Drake Diagram out.

Systems are named `plant`, `scene_graph`, `joint_friction`, `ft_sensor` (with sensor noise, a
low-pass or a dropout, the SensorConditioning after the ideal `ft_sensor_ideal`), with a
controller also `controller` and `reference`, and with log=True `log_signals` (the Multiplexer in
front of the one logger). Without a controller the plant's actuation is exported as the diagram
input `actuation`. The measured signals are exported as outputs `plant_state`, `lambda`, `F_E`,
`wrench_D_W` (and all three packed, `ft_sensor.reading`), `contact_results`, `joint_friction`,
`friction_energy`; with a controller, its diagnostics (`controller.e`, `controller.L_s`, ...) and
the reference's (`reference.q_d`, ..., packed `reference.samples`) too.
Headless unless scenario.visualize is set.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, PortDataType
from pydrake.systems.primitives import Demultiplexer, LogVectorOutput, Multiplexer

from .friction import JointFriction
from .hardware import add_sampled_io, control_period
from .hybrid import LEGACY_INPUTS
from .reference import REFERENCE, ReferenceSource, TaskReference, initial_state
from .scenario import Scenario
from .sensors import READING, ForceTorqueSensor, SensorConditioning, add_force_torque_sensor
from .surfaces import point_D_surface
from .world import World, add_world, tip_frame_name


@dataclass
class Station:
    """The built diagram with handles to its named systems."""

    diagram: Diagram
    world: World
    joint_friction: JointFriction
    ft_sensor: ForceTorqueSensor | SensorConditioning
    """The system whose outputs are the sensor's reading (with noise, a low-pass or a dropout, the
    SensorConditioning after the ideal sensor, which is then `ft_sensor_ideal`)."""
    controller: LeafSystem | None = None
    reference: ReferenceSource | None = None
    loggers: dict = field(default_factory=dict)
    """name -> VectorLogSink (with log=True: one, "log", that records every signal)."""
    packed: dict = field(default_factory=dict)
    """logger name -> [(signal name, size), ...]: the signals a logger records, in order, one
    after the other (`collect_log` splits them back)."""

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
    surface = point_D_surface(scenario)
    sensor = add_force_torque_sensor(builder, plant, scenario.sensor, time_step=scenario.plant.time_step,
                                     frame_name=tip_frame_name(scenario), surface=surface)
    if scenario.faults.push_force > 0 and scenario.faults.push_duration > 0:
        from .faults import ToolPush

        push = builder.AddNamedSystem("tool_push", ToolPush(plant, scenario.faults))
        builder.Connect(push.get_output_port(), plant.get_applied_spatial_force_input_port())
    if scenario.visualize:
        from pydrake.geometry import MeshcatVisualizer, StartMeshcat

        MeshcatVisualizer.AddToBuilder(builder, world.scene_graph, StartMeshcat())
    return world, friction, sensor


def actuation_port(builder: DiagramBuilder, controller: LeafSystem):
    """The port to wire the plant's actuation from. A controller whose packed `diagnostics`
    output starts with the actuation (a HybridForceController: DIAGNOSTICS) is read through a
    C++ Demultiplexer of that output, so the plant's step costs no Python callback of its own
    (the diagnostics are computed once per step anyway, for the log); any other controller
    through its `actuation` port."""
    layout = getattr(controller, "DIAGNOSTICS", None)
    if layout is None or not controller.HasOutputPort("diagnostics") or layout.names[0] != "actuation":
        return controller.GetOutputPort("actuation")
    n = layout.size_of("actuation")
    split = builder.AddNamedSystem(f"{controller.get_name()}_actuation", Demultiplexer([n, layout.size - n]))
    builder.Connect(controller.GetOutputPort("diagnostics"), split.get_input_port())
    return split.get_output_port(0)


def uses_legacy_inputs(controller: LeafSystem) -> bool:
    """Whether a controller declares the former one-signal input ports (`lambda`, `F_E`,
    `theta1d`, ...) instead of the packed `sensor_reading` and `reference`."""
    return not controller.HasInputPort("sensor_reading") and controller.HasInputPort("lambda")


def connect_sensor(builder: DiagramBuilder, sensor_port_of, controller: LeafSystem) -> None:
    """Wires the sensor's reading into the controller: `reading` into `sensor_reading`, or each
    signal into its own port (the former ports). sensor_port_of is the sensor (or any system
    with the sensor's output port names, e.g. a hold of them)."""
    if uses_legacy_inputs(controller):
        for name in ("lambda", "F_E"):
            builder.Connect(sensor_port_of.GetOutputPort(name), controller.GetInputPort(name))
    else:
        builder.Connect(sensor_port_of.GetOutputPort("reading"), controller.GetInputPort("sensor_reading"))


def connect_reference(builder: DiagramBuilder, reference: ReferenceSource, controller: LeafSystem) -> None:
    """Wires the reference into the controller: `samples` into `reference`, or the former ports."""
    if uses_legacy_inputs(controller):
        for name in LEGACY_INPUTS:
            if name in REFERENCE:
                builder.Connect(reference.GetOutputPort(name), controller.GetInputPort(name))
    else:
        builder.Connect(reference.GetOutputPort("samples"), controller.GetInputPort("reference"))


def build_diagram(scenario: Scenario, controller: LeafSystem | str | None = None, log: bool = False,
                  reference: TaskReference | None = None) -> Station:
    """Builds the diagram of scenario.

    controller: None (plant only; actuation exported), a name ("neural", "pd"), or a
    LeafSystem with the input ports `plant_state`, `sensor_reading`, `reference` (or the former
    `lambda`, `F_E`, `theta1d`, `theta1d_dot`, `theta1d_ddot`, `lambda_d`) and the output port
    `actuation` (a HybridForceController, or one of your own); the reference is then added and
    wired to it. reference: the scenario's TaskReference if one is at hand (its kinematics and
    its samples are then shared, not built again).
    """
    task = reference or TaskReference(scenario)
    if isinstance(controller, str):
        from .controllers import make_controller

        controller = make_controller(scenario, controller, kinematics=task.kinematics)
    builder = DiagramBuilder()
    world, friction, sensor = add_station(builder, scenario)
    plant = world.plant
    # The default context is the scenario's start: at rest at the path's first point, touching.
    plant.SetDefaultPositions(world.model, initial_state(scenario, task)[0])
    if scenario.robot.mass_scale != 1.0:
        warnings.warn("robot.mass_scale scales the arm in a context (simulate and prepare do it), not in the "
                      "diagram's default context: a Simulator of your own runs the nominal masses unless you "
                      "call world.scale_arm_masses on its context", stacklevel=2)
    reference = None
    signals = {}  # exported name -> output port
    if controller is None:
        builder.ExportInput(plant.get_actuation_input_port(world.model), "actuation")
    else:
        builder.AddNamedSystem("controller", controller)
        T = control_period(scenario)
        h = T if T > 0 else scenario.plant.time_step
        reference = builder.AddNamedSystem("reference", ReferenceSource(scenario, task, period=h, lead=0 if T > 0 else 1))
        if T > 0:  # the hardware mode: encoders, holds, a sampled reference (hardware.py)
            add_sampled_io(builder, scenario, plant, world.model, sensor, controller)
        else:
            builder.Connect(plant.get_state_output_port(world.model), controller.GetInputPort("plant_state"))
            connect_sensor(builder, sensor, controller)
            builder.Connect(actuation_port(builder, controller), plant.get_actuation_input_port(world.model))
        connect_reference(builder, reference, controller)
        for system in (controller, reference):
            for i in range(system.num_output_ports()):
                port = system.get_output_port(i)
                signals[f"{system.get_name()}.{port.get_name()}"] = port
    signals["plant_state"] = plant.get_state_output_port(world.model)
    signals["contact_results"] = plant.get_contact_results_output_port()
    for name, _ in READING:
        signals[name] = sensor.GetOutputPort(name)
    signals["ft_sensor.reading"] = sensor.GetOutputPort("reading")
    signals["joint_friction"] = friction.GetOutputPort("friction")
    signals["friction_energy"] = friction.GetOutputPort("friction_energy")
    # What is logged through one packed port instead of one logger per signal (fewer Python
    # callbacks per step: the unpacked names come back in collect_log).
    packed, logged = {}, dict(signals)
    for packed_name, layout, prefix in (
        ("controller.diagnostics", getattr(controller, "DIAGNOSTICS", None), "controller."),
        ("reference.samples", REFERENCE, "reference."),
        ("ft_sensor.reading", READING, ""),
    ):
        if packed_name not in signals or layout is None:
            continue
        packed[packed_name] = [(f"{prefix}{name}", size) for name, size in layout]
        for name, _ in packed[packed_name]:
            del logged[name]  # logged through the packed port, which `signals` already holds
    loggers, layouts = {}, {}
    period = scenario.log_period or scenario.plant.time_step
    for name, port in signals.items():
        builder.ExportOutput(port, name)
    if log:
        # Every vector signal through one Multiplexer into one logger: one publish event per
        # sample instead of one per signal (each logger costs some 10 us a step at 1 kHz).
        entries = [(name, port) for name, port in logged.items()
                   if port.get_data_type() == PortDataType.kVectorValued and port.size() > 0]
        mux = builder.AddNamedSystem("log_signals", Multiplexer([port.size() for _, port in entries]))
        for i, (_, port) in enumerate(entries):
            builder.Connect(port, mux.get_input_port(i))
        loggers["log"] = LogVectorOutput(mux.get_output_port(), builder, period)
        loggers["log"].set_name("log")
        layouts["log"] = [part for name, port in entries for part in packed.get(name, [(name, port.size())])]
    diagram = builder.Build()
    diagram.set_name("scorbot_station")
    return Station(diagram, world, friction, sensor, controller, reference, loggers, layouts)
