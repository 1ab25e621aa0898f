"""The controller an excitation runs under: computed torque on the prior model, a PD on top.

    u = Y(q_d, qdot_d, qddot_d) theta_prior + K_p (q_d - q) + K_d (qdot_d - qdot)

clipped to the drives' limits, with q_d(t) the excitation (excitation.py). The gains put each
joint's error dynamics at a natural frequency omega, critically damped, on the joint's inertia
at the excitation's start (the prior's mass matrix diagonal, its rotor inertia included).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.arm import NUM_JOINTS
from ..common.ports import READING, REFERENCE
from .excitation import FourierExcitation
from .model import ArmRegressor, prior_parameters


class JointTracker(LeafSystem):
    """Inputs `plant_state` (10), and `sensor_reading` and `reference` (wired by the station, not
    read). Output `actuation` (5): the module's law at the context's time."""

    def __init__(self, scenario, excitation: FourierExcitation, omega: float = 20.0):
        super().__init__()
        from ..control.registry import effort_limits
        from ..model.world import make_arm_plant

        plant = make_arm_plant(scenario)
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, excitation.at(0.0)[0][0])
        inertia = np.diag(plant.CalcMassMatrix(context))
        self.K_p, self.K_d = inertia * omega**2, 2.0 * inertia * omega
        self.excitation = excitation
        self._regressor, self._theta = ArmRegressor(scenario), prior_parameters(scenario)
        self._limits = effort_limits(plant)
        self._state = self.DeclareVectorInputPort("plant_state", 2 * NUM_JOINTS)
        self.DeclareVectorInputPort("sensor_reading", READING.size)
        self.DeclareVectorInputPort("reference", REFERENCE.size)
        self.DeclareVectorOutputPort("actuation", NUM_JOINTS, self._CalcActuation,
                                     prerequisites_of_calc={self.time_ticket(), self._state.ticket()})

    def torque(self, t: float, x) -> np.ndarray:
        """u at time t and state x = [q; qdot] (the module's docstring)."""
        q_d, qdot_d, qddot_d = (v[0] for v in self.excitation.at(t))
        u = self._regressor.rows(q_d, qdot_d, qddot_d) @ self._theta
        u += self.K_p * (q_d - x[:NUM_JOINTS]) + self.K_d * (qdot_d - x[NUM_JOINTS:])
        return np.clip(u, -self._limits, self._limits)

    def _CalcActuation(self, context, output: BasicVector):
        output.SetFromVector(self.torque(context.get_time(), self._state.Eval(context)))


__all__ = ["JointTracker"]
