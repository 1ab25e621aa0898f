"""Joint friction and disturbance of the plant: the nonlinearity the controllers must meet.

    tau_applied = -(b qdot + F_c tanh(qdot / v_s)) + tau_d(t)        (SPEC section 1)

`JointFriction` feeds the plant's applied_generalized_force input. The neural controller does
not know any of it; the adaptive one models only the viscous part b qdot.

The law is written once as symbolic expressions and evaluated by Drake's SymbolicVectorSystem,
in C++ (no Python callback per step). Its one continuous state is the energy the joint friction
has dissipated, E_f = int tau_f . qdot dt (J, never decreasing). (Why both: docs/performance.md.)
"""

from __future__ import annotations

from dataclasses import field

import numpy as np
from pydrake.symbolic import MakeVectorVariable, Variable, sin, tanh
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, SymbolicVectorSystem

from ..common.arm import NUM_JOINTS
from ..common.checks import check_finite, config, nonneg, positive, require, vector


@config
class JointFrictionConfig:
    """Plant joint friction tau_f = b qdot + F_c tanh(qdot / v_s) (SPEC section 1)."""

    viscous: list[float] = field(default_factory=lambda: [0.6, 0.8, 0.6, 0.15, 0.1])
    """b [N m s/rad], per joint."""
    coulomb: list[float] = field(default_factory=lambda: [0.4, 0.6, 0.4, 0.12, 0.08])
    """F_c [N m], per joint."""
    stribeck_velocity: float = 0.01
    """v_s [rad/s], the tanh smoothing velocity."""

    def check(self, key: str = "joint_friction") -> None:
        vector(self.viscous, f"{key}.viscous", NUM_JOINTS, nonneg)
        vector(self.coulomb, f"{key}.coulomb", NUM_JOINTS, nonneg)
        positive(self.stribeck_velocity, f"{key}.stribeck_velocity")


@config
class DisturbanceTerm:
    """One term amplitude sin(2 pi frequency t + phase) of the disturbance on one joint."""

    joint: int = 0
    """Joint index, 0 to 4."""
    amplitude: float = 0.0
    """[N m]"""
    frequency: float = 1.0
    """[Hz]"""
    phase: float = 0.0
    """[rad]"""

    def check(self, key: str) -> None:
        require(self.joint in range(NUM_JOINTS), f"{key}.joint", f"an integer 0 to {NUM_JOINTS - 1}", self.joint)
        check_finite(self.amplitude, f"{key}.amplitude")
        nonneg(self.frequency, f"{key}.frequency")
        check_finite(self.phase, f"{key}.phase")


@config
class DisturbanceConfig:
    """The bounded disturbance tau_d(t): a sum of sinusoids, none by default."""

    sinusoids: list[DisturbanceTerm] = field(default_factory=list)

    def check(self, key: str = "disturbance") -> None:
        for i, d in enumerate(self.sinusoids):
            d.check(f"{key}.sinusoids[{i}]")


class JointFriction(Diagram):
    """Viscous plus smooth Coulomb joint friction and a sum-of-sinusoids disturbance.

    Input  `plant_state` [q; qdot] (10).
    Output `generalized_force` (5): -tau_f(qdot) + tau_d(t), to the plant's applied force input.
    Output `friction` (5): tau_f(qdot) alone, for logging.
    Output `friction_energy` (1): E_f, the energy dissipated by tau_f since the start (J).
    State  E_f, with E_f_dot = tau_f . qdot >= 0.
    """

    def __init__(self, friction: JointFrictionConfig, disturbance: DisturbanceConfig | None = None):
        super().__init__()
        n = NUM_JOINTS
        self.b = np.asarray(friction.viscous, float)
        self.F_c = np.asarray(friction.coulomb, float)
        self.v_s = float(friction.stribeck_velocity)
        self.sinusoids = list(disturbance.sinusoids) if disturbance is not None else []

        x = MakeVectorVariable(2 * n, "x")
        t, E_f = Variable("t"), Variable("E_f")
        tau_f = self.friction_torque(x[n:], tanh)
        tau_d = self.disturbance_torque(t, sin)
        law = SymbolicVectorSystem(
            time=t if self.sinusoids else None,
            state=[E_f],
            input=x,
            dynamics=[sum(tau_f[j] * x[n + j] for j in range(n))],
            output=[-tau_f[j] + tau_d[j] for j in range(n)] + list(tau_f) + [E_f],
            time_period=0.0,
        )
        builder = DiagramBuilder()
        law = builder.AddNamedSystem("law", law)
        split = builder.AddNamedSystem("split", Demultiplexer([n, n, 1]))
        builder.Connect(law.get_output_port(), split.get_input_port())
        builder.ExportInput(law.get_input_port(), "plant_state")
        builder.ExportOutput(split.get_output_port(0), "generalized_force")
        builder.ExportOutput(split.get_output_port(1), "friction")
        builder.ExportOutput(split.get_output_port(2), "friction_energy")
        builder.BuildInto(self)

    def friction_torque(self, qdot, tanh_=np.tanh) -> list:
        """tau_f = b qdot + F_c tanh(qdot / v_s), per joint (numbers, or expressions with tanh_)."""
        return [self.b[j] * qdot[j] + self.F_c[j] * tanh_(qdot[j] / self.v_s) for j in range(NUM_JOINTS)]

    def disturbance_torque(self, t, sin_=np.sin) -> list:
        """tau_d(t) = sum of amplitude sin(2 pi frequency t + phase) on each term's joint."""
        tau = [0.0] * NUM_JOINTS
        for d in self.sinusoids:
            tau[d.joint] = tau[d.joint] + d.amplitude * sin_(2 * np.pi * d.frequency * t + d.phase)
        return tau
