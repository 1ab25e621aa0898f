"""The controller's diagram when the arm is behind the wire: `build_diagram(scenario, controller,
hardware=True)`.

The controller sees what it sees in the hardware mode of one process (sampling.py), the same
ports fed from the wire instead of the plant: `ArmLink` (arm_link.py) holds the arm's status and
force-torque messages of sample k over [t_k, t_k+1) as the encoders and the wrench's hold did,
`WrenchSplit` splits the held wrench at the encoders' pose, and the reference is sampled at t_k
(lead 0). The loop that speaks LCM (wire/sides.py) feeds the open inputs `status_state` and
`status_wrench_D` and sends the controller's `actuation` as the command.

The station has no plant then (Station.world is None).
"""

from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder, LeafSystem

from ..task.reference import TaskReference, initial_state
from ..task.reference_source import ReferenceSource
from .arm_link import ArmLink
from .parts import Station, station_signals
from .sampling import control_period
from .wrench_split import WrenchSplit, split_sensor


def check_split_task(scenario, task: TaskReference) -> None:
    """Raises ValueError unless the scenario can run with the arm behind the wire: the hardware
    mode on (hardware.control_period > 0) and a task without phases."""
    if control_period(scenario) <= 0:
        raise ValueError("hardware.control_period = 0 is out of range for an arm behind the wire: allowed a "
                         "period from 0.001 to 0.1 s (the rate of the status and the commands), e.g. base: hardware")
    if task.plan.phased:
        raise ValueError("task.approach_height / task.retract_height: a phased task (an approach or a lift-off) "
                         "does not run across the wire yet; set both to 0")


def add_remote_arm(builder: DiagramBuilder, scenario, controller: LeafSystem, task: TaskReference) -> Station:
    """Adds the controller, the reference, the arm link and the split to builder (the module's
    docstring); the open inputs are `status_state` and `status_wrench_D`."""
    check_split_task(scenario, task)
    T = control_period(scenario)
    ideal = split_sensor(scenario)
    q0 = initial_state(scenario, task)[0]
    link = builder.AddNamedSystem("arm_link", ArmLink(scenario.hardware, q0, T))
    split = builder.AddNamedSystem("wrench_split", WrenchSplit(ideal))
    source = builder.AddNamedSystem("reference", ReferenceSource(scenario, task, period=T, lead=0))
    builder.AddNamedSystem("controller", controller)
    builder.Connect(link.GetOutputPort("plant_state"), split.GetInputPort("plant_state"))
    builder.Connect(link.GetOutputPort("wrench_D"), split.GetInputPort("wrench_D"))
    builder.Connect(link.GetOutputPort("plant_state"), controller.GetInputPort("plant_state"))
    builder.Connect(split.GetOutputPort("reading"), controller.GetInputPort("sensor_reading"))
    builder.Connect(source.GetOutputPort("samples"), controller.GetInputPort("reference"))
    signals = {name: port for name, port in station_signals(None, None, None, controller, source).items()}
    signals["plant_state"] = link.GetOutputPort("plant_state")
    signals["wrench_D"] = link.GetOutputPort("wrench_D")
    inputs = {"status_state": link.GetInputPort("status_state"),
              "status_wrench_D": link.GetInputPort("status_wrench_D")}
    return Station(None, None, None, None, controller, source, inputs=inputs, outputs=signals)


__all__ = ["add_remote_arm", "check_split_task"]
