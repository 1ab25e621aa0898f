"""The two ends of the wire inside the diagrams (wire/messages.py, docs/hardware-interface.md).

On the controller's side, `ArmLink` stands where the arm's encoders and the wrench's hold stood
in the hardware mode (sampling.py): it holds, from t_k to t_k+1, the sample k that the arm's
status and force-torque messages carried, exactly as the encoders and the hold do in one process
(a periodic discrete update at t_k latches what its inputs hold then). The loop that reads the
wire (wire/sides.py) sets the inputs to sample k before the update at t_k.

On the arm's side, `CommandPort` stands where the controller stood: its `actuation` is the
command that came over the wire (its input `command`, set by the loop), and the station builder
wires it as it wires any controller, through the encoders, the holds and the torque's hold.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.arm import NUM_JOINTS
from ..common.ports import READING, REFERENCE
from .sampling import count_sizes, quantise


class ArmLink(LeafSystem):
    """Inputs `status_state` [q_k; v_k] (10) and `status_wrench_D` (6, [moment; force] at D in D):
    sample k as it came over the wire. Outputs `plant_state` (10) and `wrench_D` (6): the sample
    latched at the last t_k. Discrete state [q; v; wrench], updated every T from t = 0; it starts
    as the encoders do (the quantised q0, at rest) and the wrench's hold does (zero)."""

    def __init__(self, hardware, q0, period: float):
        super().__init__()
        self.period = float(period)
        q0 = quantise(np.asarray(q0, float), count_sizes(hardware))
        self._state_in = self.DeclareVectorInputPort("status_state", 2 * NUM_JOINTS)
        self._wrench_in = self.DeclareVectorInputPort("status_wrench_D", 6)
        self._state = self.DeclareDiscreteState(np.concatenate([q0, np.zeros(NUM_JOINTS)]))
        self._wrench = self.DeclareDiscreteState(6)
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._Latch)
        self.DeclareStateOutputPort("plant_state", self._state)
        self.DeclareStateOutputPort("wrench_D", self._wrench)

    def _Latch(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._state).SetFromVector(self._state_in.Eval(context))
        discrete_state.get_mutable_vector(self._wrench).SetFromVector(self._wrench_in.Eval(context))


class CommandPort(LeafSystem):
    """The controller's place on the arm's side. Inputs `plant_state` (10), `sensor_reading` (13)
    and `reference` (28), which the builder wires and it does not read; input `command` (5), the
    torque from the wire. Output `actuation` (5) = command."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorInputPort("plant_state", 2 * NUM_JOINTS)
        self.DeclareVectorInputPort("sensor_reading", READING.size)
        self.DeclareVectorInputPort("reference", REFERENCE.size)
        self._command = self.DeclareVectorInputPort("command", NUM_JOINTS)
        self.DeclareVectorOutputPort("actuation", NUM_JOINTS, self._CalcActuation,
                                     prerequisites_of_calc={self._command.ticket()})

    def _CalcActuation(self, context, output: BasicVector):
        output.SetFromVector(self._command.Eval(context))


__all__ = ["ArmLink", "CommandPort"]
