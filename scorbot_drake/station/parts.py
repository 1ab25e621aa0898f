"""The station's parts and signals: which pieces are in (StationParts), the named systems and
ports of a built station (Station), the signals it exports and the one logger that records them.
Read by the station builder (builder.py) and the controller's side of the wire (remote.py)."""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import (
    Diagram,
    InputPort,
    LeafSystem,
    OutputPort,
    PortDataType,
)
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

from ..common.ports import READING, REFERENCE
from ..model.world import World
from ..task.reference_source import ReferenceSource
from .friction import JointFriction
from .sensors import ForceTorqueSensor, SensorConditioning

CONTROLLER_INPUTS = ("plant_state", "sensor_reading", "reference")
"""The controller input ports the station wires, in order."""


@dataclass(frozen=True)
class StationParts:
    """The pieces of the station, all in by default. A piece left out leaves open the port it
    fed: Station.inputs holds it under the name below, and build_diagram exports it."""

    friction: bool = True
    """The joint friction (out: the plant's `applied_generalized_force` is open)."""
    sensor: bool = True
    """The F/T sensor (out: the controller's `sensor_reading` is open, or in the hardware mode
    its hold's input; the plant then computes no reaction forces either)."""
    reference: bool = True
    """With a controller, the reference source (out: the controller's `reference` is open)."""
    diagnostics: bool = True
    """The plant's actuation sliced from the controller's packed `diagnostics`, which the log
    records (out: the controller's `actuation` port drives the plant and is logged instead)."""
    unwired: tuple[str, ...] = ()
    """Controller input ports (of CONTROLLER_INPUTS) left open, their sources kept."""

    def __post_init__(self):
        bad = [name for name in self.unwired if name not in CONTROLLER_INPUTS]
        if bad:
            raise ValueError(f"parts.unwired = {bad!r} is out of range: allowed {', '.join(CONTROLLER_INPUTS)}")


@dataclass
class Station:
    """The station's named systems and ports; `diagram` once built (build_diagram)."""

    diagram: Diagram | None
    world: World | None
    """The arm's plant and scene; None on the controller's side of the wire (remote.py)."""
    joint_friction: JointFriction | None
    ft_sensor: ForceTorqueSensor | SensorConditioning | None
    """The system whose outputs are the sensor's reading (with noise, a low-pass or a dropout, the
    SensorConditioning after the ideal sensor, which is then `ft_sensor_ideal`)."""
    controller: LeafSystem | None = None
    reference: ReferenceSource | None = None
    loggers: dict = field(default_factory=dict)
    """name -> VectorLogSink (with log: one, "log", that records every logged signal)."""
    packed: dict = field(default_factory=dict)
    """logger name -> [(signal name, size), ...]: the signals a logger records, in order, one
    after the other (`collect_log` splits them back)."""
    inputs: dict[str, InputPort] = field(default_factory=dict)
    """The open ports: name -> port (the diagram's inputs once built)."""
    outputs: dict[str, OutputPort] = field(default_factory=dict)
    """The signals: name -> port (the diagram's outputs once built)."""
    visualizer: object | None = None
    """With a Meshcat, its MeshcatVisualizer (visualizers.py); else None."""

    @property
    def plant(self):
        return self.world.plant


def station_signals(world, friction, sensor, controller, source) -> dict:
    """The station's signals: exported name -> output port (world None: no plant's)."""
    signals = {}
    for system in (controller, source):
        if system is not None:
            for i in range(system.num_output_ports()):
                port = system.get_output_port(i)
                signals[f"{system.get_name()}.{port.get_name()}"] = port
    if world is not None:
        signals["plant_state"] = world.plant.get_state_output_port(world.model)
        signals["contact_results"] = world.plant.get_contact_results_output_port()
    if sensor is not None:
        for name, _ in READING:
            signals[name] = sensor.GetOutputPort(name)
        signals["ft_sensor.reading"] = sensor.GetOutputPort("reading")
    if friction is not None:
        signals["joint_friction"] = friction.GetOutputPort("friction")
        signals["friction_energy"] = friction.GetOutputPort("friction_energy")
    return signals


def add_log(builder, scenario, station: Station, parts: StationParts, log) -> None:
    """One logger of the signals (log: True, every one; or their names), through one Multiplexer
    (one publish event per sample instead of one per signal), packed ports in place of their
    pieces (the pieces' names come back in collect_log). Why: docs/performance.md."""
    signals, controller = station.outputs, station.controller
    packed = {}
    for packed_name, layout, prefix in (
        ("controller.diagnostics", getattr(controller, "DIAGNOSTICS", None), "controller."),
        ("reference.samples", REFERENCE, "reference."),
        ("ft_sensor.reading", READING, ""),
    ):
        if packed_name in signals and layout is not None:
            packed[packed_name] = [(f"{prefix}{name}", size) for name, size in layout]
    if isinstance(log, bool):
        logged = dict(signals)
        if not parts.diagnostics and "controller.diagnostics" in packed:
            for name, _ in packed.pop("controller.diagnostics"):  # the actuation port stays, alone
                if name != "controller.actuation":
                    del logged[name]
            del logged["controller.diagnostics"]
        for name in packed:
            for piece, _ in packed[name]:
                del logged[piece]  # logged through the packed port
    else:
        log = (log,) if isinstance(log, str) else tuple(log)
        unknown = [name for name in log if name not in signals]
        if unknown:
            raise ValueError(f"log = {unknown!r}: no such signal; the station's signals are {', '.join(signals)}")
        logged = {name: signals[name] for name in log}
    entries = [(name, port) for name, port in logged.items()
               if port.get_data_type() == PortDataType.kVectorValued and port.size() > 0]
    period = scenario.log_period or scenario.plant.time_step
    if len(entries) == 1:
        logger = LogVectorOutput(entries[0][1], builder, period)
    else:
        mux = builder.AddNamedSystem("log_signals", Multiplexer([port.size() for _, port in entries]))
        for i, (_, port) in enumerate(entries):
            builder.Connect(port, mux.get_input_port(i))
        logger = LogVectorOutput(mux.get_output_port(), builder, period)
    logger.set_name("log")
    station.loggers["log"] = logger
    station.packed["log"] = [part for name, port in entries for part in packed.get(name, [(name, port.size())])]
