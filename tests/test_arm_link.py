"""The two ends of the wire inside the diagrams (station/arm_link.py), each on a context of its own.

Pinned: ArmLink starts as the encoders and the wrench's hold do (the quantised q0 at rest, no
wrench), and its update latches exactly its inputs; CommandPort's actuation is its command input
and reads nothing else.
"""

import numpy as np

from scorbot_drake.common.ports import READING, REFERENCE
from scorbot_drake.station.arm_link import ArmLink, CommandPort
from scorbot_drake.station.sampling import HardwareConfig, count_sizes, quantise

Q0 = np.array([0.1, -0.3, -0.36, -0.9, 0.01])


def test_arm_link_starts_as_the_encoders_and_latches_its_inputs():
    config = HardwareConfig(control_period=0.002)
    link = ArmLink(config, Q0, 0.002)
    context = link.CreateDefaultContext()
    start = link.GetOutputPort("plant_state").Eval(context)
    assert np.array_equal(start[:5], quantise(Q0, count_sizes(config))) and not np.array_equal(start[:5], Q0)
    assert np.all(start[5:] == 0) and np.all(link.GetOutputPort("wrench_D").Eval(context) == 0)
    state, wrench = np.arange(10) * 0.1, np.array([0.1, 0.2, 0.3, 1.0, 2.0, -10.0])
    link.GetInputPort("status_state").FixValue(context, state)
    link.GetInputPort("status_wrench_D").FixValue(context, wrench)
    assert np.array_equal(link.GetOutputPort("plant_state").Eval(context), start)  # held until the update
    updated = link.EvalUniquePeriodicDiscreteUpdate(context)
    assert np.array_equal(updated.get_vector(0).CopyToVector(), state)
    assert np.array_equal(updated.get_vector(1).CopyToVector(), wrench)
    assert link.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.002


def test_command_port_outputs_its_command_and_depends_on_nothing_else():
    port = CommandPort()
    context = port.CreateDefaultContext()
    tau = np.array([1.0, -2.0, 3.0, -0.5, 0.25])
    port.GetInputPort("command").FixValue(context, tau)
    for name, size in (("plant_state", 10), ("sensor_reading", READING.size), ("reference", REFERENCE.size)):
        port.GetInputPort(name).FixValue(context, np.full(size, np.nan))  # wired, never read
    assert np.array_equal(port.GetOutputPort("actuation").Eval(context), tau)
    feedthrough = [i for i in range(port.num_input_ports()) if port.HasDirectFeedthrough(i, 0)]
    assert feedthrough == [port.GetInputPort("command").get_index()]
