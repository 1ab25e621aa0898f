"""Joint friction and disturbance of the plant: the nonlinearity the controllers must meet.

    tau_applied = -(b qdot + F_c tanh(qdot / v_s)) + tau_d(t)        (SPEC section 1)

`JointFriction` feeds the plant's applied_generalized_force input. The neural controller does
not know any of it; the adaptive one models only the viscous part b qdot.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .scenario import NUM_JOINTS, DisturbanceConfig, JointFrictionConfig


class JointFriction(LeafSystem):
    """Viscous plus smooth Coulomb joint friction and a sum-of-sinusoids disturbance.

    Input  `plant_state` [q; qdot] (10).
    Output `generalized_force` (5): -tau_f(qdot) + tau_d(t), to the plant's applied force input.
    Output `friction` (5): tau_f(qdot) alone, for logging.
    """

    def __init__(self, friction: JointFrictionConfig, disturbance: DisturbanceConfig | None = None):
        super().__init__()
        n = NUM_JOINTS
        self.b = np.asarray(friction.viscous, float)
        self.F_c = np.asarray(friction.coulomb, float)
        self.v_s = float(friction.stribeck_velocity)
        terms = disturbance.sinusoids if disturbance is not None else []
        self._dist_joint = np.array([d.joint for d in terms], int)
        self._dist_amp = np.array([d.amplitude for d in terms], float)
        self._dist_omega = np.array([2 * np.pi * d.frequency for d in terms], float)
        self._dist_phase = np.array([d.phase for d in terms], float)

        self._state_port = self.DeclareVectorInputPort(name="plant_state", size=2 * n)
        tickets = {self._state_port.ticket()}
        if len(terms):
            tickets.add(self.time_ticket())
        self.DeclareVectorOutputPort(
            name="generalized_force", size=n, calc=self.CalcGeneralizedForce, prerequisites_of_calc=tickets
        )
        self.DeclareVectorOutputPort(
            name="friction", size=n, calc=self.CalcFriction, prerequisites_of_calc={self._state_port.ticket()}
        )

    def friction_torque(self, qdot: np.ndarray) -> np.ndarray:
        """tau_f = b qdot + F_c tanh(qdot / v_s)."""
        return self.b * qdot + self.F_c * np.tanh(qdot / self.v_s)

    def disturbance_torque(self, t: float) -> np.ndarray:
        """tau_d(t) = sum of amplitude sin(omega t + phase) on each term's joint."""
        tau = np.zeros(NUM_JOINTS)
        if len(self._dist_joint):
            np.add.at(tau, self._dist_joint, self._dist_amp * np.sin(self._dist_omega * t + self._dist_phase))
        return tau

    def CalcFriction(self, context, output: BasicVector):
        qdot = self._state_port.Eval(context)[NUM_JOINTS:]
        output.SetFromVector(self.friction_torque(qdot))

    def CalcGeneralizedForce(self, context, output: BasicVector):
        qdot = self._state_port.Eval(context)[NUM_JOINTS:]
        output.SetFromVector(-self.friction_torque(qdot) + self.disturbance_torque(context.get_time()))
