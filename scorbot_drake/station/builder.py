"""The one station builder: a scenario (and optionally a controller) in, a Drake Diagram out.

Systems: `plant`, `scene_graph`, `joint_friction`, `ft_sensor` (with sensor noise, a low-pass or
a dropout, the SensorConditioning after the ideal `ft_sensor_ideal`), `tool_push` with a push
fault; with a controller also `controller`, `reference` and `controller_actuation` (the C++
slice of its packed diagnostics that the plant reads); in the hardware mode `encoders`,
`hold_wrench`, `wrench_split` and `hold_actuation`; with log=True `log_signals` (the Multiplexer in front of the
one logger, `log`).

Outputs: `plant_state`, `contact_results`, `lambda`, `F_E`, `wrench_D_W` (all three packed,
`ft_sensor.reading`), `joint_friction`, `friction_energy`; with a controller its outputs
(`controller.actuation`, `controller.e`, ..., packed `controller.diagnostics`) and the
reference's (`reference.q_d`, ..., packed `reference.samples`). Inputs: the ports the station
leaves open, `actuation` without a controller, and those of the pieces StationParts leaves out.

The hardware mode (`hardware.control_period` T > 0; the systems are in sampling.py): the
controller reads the encoders' `plant_state`, the sensor's wrench at D in D held at t_k and split
into lambda and F_E at the encoders' pose (wrench_split.py: the pose a real controller knows),
and the reference sampled at t_k (lead 0); its torque reaches the plant through a zero-order
hold, one sample late.

`build_diagram` builds the station; `add_station` wires the same into a builder of one's own and
leaves the open ports (Station.inputs) to be fed, as the benchmarks feed their replays.
Headless unless given a Meshcat (or scenario.visualize is set): then the arm and the contact
forces are drawn in it as the diagram runs (visualizers.py).

The scenario is read by its sections' names (plant, robot, table, sensor, task, controller,
hardware, ...): its schema (scenario/schema.py) lies one layer up, where it gathers every part's
configuration, so the builder imports none of it.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, ZeroOrderHold

from ..common.arm import NUM_JOINTS
from ..common.ports import READING, REFERENCE
from ..model.surfaces.base import point_D_surface
from ..model.world import add_world, tip_frame_name
from ..task.reference import TaskReference, initial_state
from ..task.reference_source import ReferenceSource
from .faults import ToolPush
from .friction import JointFriction
from .parts import CONTROLLER_INPUTS, Station, StationParts, add_log, station_signals
from .sampling import EncoderSampler, control_period
from .sensors import ForceTorqueSensor, add_force_torque_sensor
from .wrench_split import WrenchSplit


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


def check_controller_ports(controller: LeafSystem, offered: dict[str, int], actuation_size: int = NUM_JOINTS) -> None:
    """Raises ValueError if controller lacks a port the station wires, naming the missing ones,
    the ports the station offers (name -> size) and those the controller declares."""
    missing = [f"input '{name}'" for name in offered if not controller.HasInputPort(name)]
    if not controller.HasOutputPort("actuation"):
        missing.append("output 'actuation'")
    if not missing:
        return
    declared_in = [controller.get_input_port(i).get_name() for i in range(controller.num_input_ports())]
    declared_out = [controller.get_output_port(i).get_name() for i in range(controller.num_output_ports())]
    name = controller.get_name() or type(controller).__name__
    raise ValueError(
        f"controller '{name}' lacks the port{'s' if len(missing) > 1 else ''} {', '.join(missing)} that the station "
        "wires; the station offers the inputs "
        + ", ".join(f"{port} ({size})" for port, size in offered.items())
        + f" and reads the output actuation ({actuation_size}); the controller declares the inputs "
        f"{', '.join(declared_in) or 'none'} and the outputs {', '.join(declared_out) or 'none'}")


def add_station(builder: DiagramBuilder, scenario, controller: LeafSystem | str | None = None,
                log: bool | Sequence[str] = False, reference: TaskReference | None = None,
                parts: StationParts = StationParts(), meshcat=None) -> Station:
    """Adds the station to builder and wires it (see build_diagram), exports nothing: the open
    ports are in Station.inputs, the signals in Station.outputs, and Station.diagram is None."""
    _warn_mass_scale(scenario)
    return _add_station(builder, scenario, controller, log, reference, parts, meshcat)


def build_diagram(scenario, controller: LeafSystem | str | None = None, log: bool | Sequence[str] = False,
                  reference: TaskReference | None = None, parts: StationParts = StationParts(),
                  meshcat=None, hardware: bool = False) -> Station:
    """Builds the station of scenario.

    controller: None (no controller; the plant's actuation is the input `actuation`), a name
    ("neural", "pd"), or a LeafSystem with the input ports `plant_state`, `sensor_reading`,
    `reference` and the output port `actuation` (a HybridForceController, or one of your own;
    a ValueError names what it lacks); the reference is then added and wired to it.
    log: True records every signal in one logger at scenario.log_period (the plant step if 0),
    or a sequence of signal names records those. reference: the scenario's TaskReference if one
    is at hand (its kinematics and its samples are then shared, not built again). parts: the
    pieces left out (StationParts; all in by default); the ports they fed are diagram inputs.
    meshcat: a pydrake Meshcat to draw the arm and the contact forces in as the diagram runs
    (visualizers.add_meshcat_visualizers; scenario.visualize starts one of its own); without either
    the diagram is headless.
    hardware: True puts the arm behind the wire (remote.py): the controller and the reference
    only, the arm's samples the open inputs `status_state` and `status_wrench_D` (what the status
    and force-torque messages carry, fed by wire/sides.py), the command its `actuation`.
    """
    _warn_mass_scale(scenario)
    builder = DiagramBuilder()
    if hardware:
        station = _add_remote(builder, scenario, controller, log, reference)
    else:
        station = _add_station(builder, scenario, controller, log, reference, parts, meshcat)
    for name, port in station.inputs.items():
        builder.ExportInput(port, name)
    for name, port in station.outputs.items():
        builder.ExportOutput(port, name)
    station.diagram = builder.Build()
    station.diagram.set_name("scorbot_station")
    return station


def _warn_mass_scale(scenario) -> None:
    if scenario.robot.mass_scale != 1.0:
        warnings.warn("robot.mass_scale scales the arm in a context (simulate and prepare do it), not in the "
                      "diagram's default context: a Simulator of your own runs the nominal masses unless you "
                      "call world.scale_arm_masses on its context", stacklevel=3)


def _named_controller(scenario, controller, task: TaskReference, phased: bool):
    """The controller itself: a LeafSystem passes, a name is built (imported only then)."""
    if not isinstance(controller, str):
        return controller
    from ..control.registry import make_controller

    return make_controller(scenario, controller, kinematics=task.kinematics, phased=phased)


def _add_remote(builder, scenario, controller, log, task) -> Station:
    """The controller's side of the wire (remote.py), checked and logged as the station is."""
    from .remote import add_remote_arm

    if controller is None:
        raise ValueError("hardware=True builds the controller's side of the wire: name a controller")
    task = task or TaskReference(scenario)
    controller = _named_controller(scenario, controller, task, phased=False)
    check_controller_ports(controller, {"plant_state": 2 * NUM_JOINTS, "sensor_reading": READING.size,
                                        "reference": REFERENCE.size})
    station = add_remote_arm(builder, scenario, controller, task)
    if log:
        add_log(builder, scenario, station, StationParts(), log)
    return station


def _add_station(builder, scenario, controller, log, task, parts, meshcat=None) -> Station:
    task = task or TaskReference(scenario)
    controller = _named_controller(scenario, controller, task, phased=_phased(task, parts))
    world = add_world(builder, scenario)
    plant, model = world.plant, world.model
    if controller is not None:
        check_controller_ports(controller, {"plant_state": plant.get_state_output_port(model).size(),
                                            "sensor_reading": READING.size, "reference": REFERENCE.size},
                               plant.get_actuation_input_port(model).size())
    inputs = {}  # the open ports: name -> port
    friction = sensor = source = None
    if parts.friction:
        friction = builder.AddNamedSystem("joint_friction", JointFriction(scenario.joint_friction, scenario.disturbance))
        builder.Connect(plant.get_state_output_port(model), friction.get_input_port())
        builder.Connect(friction.GetOutputPort("generalized_force"), plant.get_applied_generalized_force_input_port())
    else:
        inputs["applied_generalized_force"] = plant.get_applied_generalized_force_input_port()
    if parts.sensor:
        sensor = add_force_torque_sensor(builder, plant, scenario.sensor, time_step=scenario.plant.time_step,
                                         frame_name=tip_frame_name(scenario), surface=point_D_surface(scenario))
    if scenario.faults.push_force > 0 and scenario.faults.push_duration > 0:
        push = builder.AddNamedSystem("tool_push", ToolPush(plant, scenario.faults))
        builder.Connect(push.get_output_port(), plant.get_applied_spatial_force_input_port())
    visualizer = None
    if meshcat is not None or scenario.visualize:
        from .visualizers import add_meshcat_visualizers, start_meshcat

        visualizer = add_meshcat_visualizers(builder, world, meshcat or start_meshcat(), scenario.plant.time_step)
    # The default context is the scenario's start: at rest at the path's first point, touching.
    q0 = initial_state(scenario, task)[0]
    plant.SetDefaultPositions(model, q0)
    if controller is None:
        inputs["actuation"] = plant.get_actuation_input_port(model)
    else:
        builder.AddNamedSystem("controller", controller)
        T = control_period(scenario)
        if parts.reference:
            source = builder.AddNamedSystem("reference", ReferenceSource(
                scenario, task, period=T if T > 0 else scenario.plant.time_step, lead=0 if T > 0 else 1))
        _wire_controller(builder, scenario, world, sensor, controller, source, q0, parts, inputs)
    signals = station_signals(world, friction, sensor, controller, source)
    if builder.HasSubsystemNamed("mode_switch"):  # a phased task: the mode, and what drives the plant
        signals["controller.mode"] = builder.GetSubsystemByName("mode_switch").GetOutputPort("mode")
        signals["actuation"] = builder.GetSubsystemByName("free_space_law").get_output_port()
    station = Station(None, world, friction, sensor, controller, source, inputs=inputs, outputs=signals,
                      visualizer=visualizer)
    if log:
        add_log(builder, scenario, station, parts, log)
    return station


def _wire_controller(builder, scenario, world, sensor, controller, source, q0, parts, inputs) -> None:
    """Wires the controller to the plant, the sensor and the reference, in the hardware mode
    through the encoders and the holds; a port without a source, or unwired, goes into inputs."""
    plant, model = world.plant, world.model
    T = control_period(scenario)
    state = plant.get_state_output_port(model)
    reading = sensor.GetOutputPort("reading") if sensor is not None else None
    samples = source.GetOutputPort("samples") if source is not None else None
    into = {name: controller.GetInputPort(name) for name in CONTROLLER_INPUTS}
    actuation_in = plant.get_actuation_input_port(model)
    if T > 0:  # the hardware mode: the samplers between the plant and the controller
        if "plant_state" not in parts.unwired:
            encoders = builder.AddNamedSystem("encoders", EncoderSampler(scenario.hardware, q0, T))
            builder.Connect(state, encoders.get_input_port())
            state = encoders.get_output_port()
        if "sensor_reading" not in parts.unwired and sensor is None:  # a reading fed from outside, held
            hold = builder.AddNamedSystem("hold_reading", ZeroOrderHold(T, READING.size))
            builder.Connect(hold.get_output_port(), into["sensor_reading"])
            into["sensor_reading"] = hold.get_input_port()
        elif "sensor_reading" not in parts.unwired:  # the sensor's wrench held, split at the encoders' pose
            hold = builder.AddNamedSystem("hold_wrench", ZeroOrderHold(T, 6))
            ideal = sensor if isinstance(sensor, ForceTorqueSensor) else builder.GetSubsystemByName("ft_sensor_ideal")
            split = builder.AddNamedSystem("wrench_split", WrenchSplit(ideal))
            builder.Connect(hold.get_output_port(), split.GetInputPort("wrench_D"))
            builder.Connect(state, split.GetInputPort("plant_state"))
            builder.Connect(split.GetOutputPort("reading"), into["sensor_reading"])
            into["sensor_reading"], reading = hold.get_input_port(), sensor.GetOutputPort("wrench_D")
        hold_u = builder.AddNamedSystem("hold_actuation", ZeroOrderHold(T, NUM_JOINTS))
        builder.Connect(hold_u.get_output_port(), actuation_in)
        actuation_in = hold_u.get_input_port()
    for name, feed in zip(CONTROLLER_INPUTS, (state, reading, samples)):
        if feed is None or name in parts.unwired:
            inputs[name] = into[name]
        else:
            builder.Connect(feed, into[name])
    actuation = actuation_port(builder, controller) if parts.diagnostics else controller.GetOutputPort("actuation")
    if source is not None and sensor is not None and source.reference.plan.phased:  # the whole task (task/schedule.py)
        actuation = _add_phases(builder, scenario, world, sensor, controller, source, state, actuation)
    elif getattr(controller, "phased", False):
        raise ValueError("the controller was built with phased=True, but the station has no phases to wire its "
                         "`mode` to (a task without an approach and a lift-off, or no sensor or reference)")
    builder.Connect(actuation, actuation_in)


def _phased(task: TaskReference, parts: StationParts) -> bool:
    """Whether the station wires a phased task's mode switch (control/mode_switch.py) into the
    controller: the task has an approach or a lift-off, and the sensor and the reference are in."""
    return bool(parts.sensor and parts.reference and task.plan.phased)


def _add_phases(builder, scenario, world, sensor, controller, source, state, actuation):
    """The mode switch and the free-space law of a phased task between the controller and the
    plant; returns the port that drives the plant."""
    from pydrake.systems.primitives import ConstantVectorSource

    from ..control.mode_switch import FreeSpaceLaw, ModeSwitch
    from ..control.registry import effort_limits

    plan = source.reference.plan
    switch = builder.AddNamedSystem("mode_switch", ModeSwitch(plan, scenario.plant.time_step,
                                                              plan.t_touch + scenario.task.force_ramp_time))
    builder.Connect(sensor.GetOutputPort("lambda"), switch.get_input_port())
    if controller.HasInputPort("mode"):  # the hybrid law: no force error in free space
        if getattr(controller, "phased", True) is False:
            raise ValueError("the task is phased (an approach or a lift-off, control/mode_switch.py) and the "
                             "controller reads its `mode` input only when built with phased=True: "
                             "HybridForceController(..., phased=True), or name it (make_controller passes it)")
        builder.Connect(switch.GetOutputPort("mode"), controller.GetInputPort("mode"))
    law = builder.AddNamedSystem("free_space_law", FreeSpaceLaw(scenario.controller.free_space,
                                                               effort_limits(world.plant), scenario.controller.saturate))
    f_hat = controller.GetOutputPort("f_hat") if controller.HasOutputPort("f_hat") else \
        builder.AddSystem(ConstantVectorSource(np.zeros(NUM_JOINTS))).get_output_port()
    for name, port in (("plant_state", state), ("q_d", source.GetOutputPort("q_d")),
                       ("qdot_d", source.GetOutputPort("qdot_d")), ("f_hat", f_hat),
                       ("contact_actuation", actuation), ("blend", switch.GetOutputPort("blend"))):
        builder.Connect(port, law.GetInputPort(name))
    return law.get_output_port()
