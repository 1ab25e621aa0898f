"""The wrist's wrench split into the controller's signals at the pose the controller knows.

A real controller reads the F/T sensor's wrench in the tool frame and knows the tool's pose only
from its encoders. `WrenchSplit` does what it does: from the held wrench at D in D (the sensor's
`wrench_D`, 6, [moment; force]) and the encoders' joint angles, it computes the reading the law
reads (READING: lambda = f . n with n the surface normal at D in D, F_E = the rest of the wrench
in D, wrench_D_W = the wrench in the world; SPEC section 2) by the sensor's own formulas
(`sensors.pack_reading`), at the encoders' pose instead of the true one. The station builder
puts it in front of the controller in the hardware mode (sampling.py), and the same split is
what the controller's side of the wire does with a force-torque message (wire/messages.py).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from ..common.arm import NUM_JOINTS
from ..common.ports import READING
from ..model.surfaces.base import point_D_surface
from ..model.world import add_world, tip_frame_name
from .sensors import ForceTorqueSensor, pack_reading


def split_sensor(scenario) -> ForceTorqueSensor:
    """The controller's model of the wrist sensor, for a split away from the simulated plant (the
    controller's side of the wire, an imported log): its kinematics and surface only, from a
    plant built for them and never simulated."""
    world = add_world(DiagramBuilder(), scenario)
    return ForceTorqueSensor(world.plant, None, scenario.plant.time_step, frame_name=tip_frame_name(scenario),
                             surface=point_D_surface(scenario))


class WrenchSplit(LeafSystem):
    """Inputs `wrench_D` (6) and `plant_state` ([q; qdot], 10: the encoders'). Output `reading`
    (13, READING) at the pose of that q, by `sensor`'s chain and surface (`pose_and_normal`)."""

    def __init__(self, sensor: ForceTorqueSensor):
        super().__init__()
        self._sensor = sensor
        self._wrench = self.DeclareVectorInputPort(name="wrench_D", size=6)
        self._state = self.DeclareVectorInputPort(name="plant_state", size=2 * NUM_JOINTS)
        self.DeclareVectorOutputPort(name="reading", size=READING.size, calc=self.CalcReading,
                                     prerequisites_of_calc={self._wrench.ticket(), self._state.ticket()})

    def CalcReading(self, context, output: BasicVector):
        R_WD, n_W = self._sensor.pose_and_normal(self._state.Eval(context)[:NUM_JOINTS])
        pack_reading(np.asarray(self._wrench.Eval(context), float), R_WD, np.asarray(n_W, float),
                      output.get_mutable_value())
