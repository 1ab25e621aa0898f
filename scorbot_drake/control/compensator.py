"""What a compensator is: the public face of the hybrid law (P-17) for a user's own f_hat.

`HybridForceController` (hybrid.py) evaluates

    u = f_hat + K_D L s - J_h^T (lambda_d + K_F lambda_err [+ K_I int lambda_err]) + nu   (P-17)

around a `Compensator`, which supplies f_hat and owns a continuous state with its time
derivative: the paper's neural networks (P-18..P-23, neural.py), the rbf and two-layer networks
(compensators.py), a regressor with its parameter estimate (adaptive.py), or nothing
(`NoCompensator`, the hybrid PD). At each sample the compensator is handed `ControlSignals`: what
the law computes before f_hat (e, s (P-11, P-12), L s, lambda_err (P-14), nu (P-24), ...), one
read-only view per signal of the packed SIGNALS (law_kernel.py). docs/extending.md shows one
written from scratch.
"""

from __future__ import annotations

import math

import numpy as np

from ..common.arm import NUM_JOINTS
from ..common.ports import READING, REFERENCE
from ..model.constraint_eval import ConstraintEval
from ..model.kinematics import ConstraintKinematics
from .law_kernel import INPUT_OFFSETS, SIGNALS, SIGNALS_SIZE, THETA1, X, law_signals

# Where ControlSignals reads the scalars of SIGNALS and what it keeps of the inputs.
_NORM, _ERR, _FORCE = (SIGNALS.start(name) for name in ("L_s_norm", "lambda_err", "force"))
_F_E = READING["F_E"]
_LAMBDA_D = REFERENCE.start("lambda_d")


class ControlSignals:
    """What the law computes before f_hat, handed to the compensator: the time, q, qdot, the
    kinematics at q, F_E and lambda_d, and the packed signals (SIGNALS) with one read-only view
    per name (e, edot, s, L_s, theta1r_dot, ...; L_s_norm and lambda_err as numbers)."""

    __slots__ = ("t", "q", "qdot", "kin", "F_E", "lambda_d", "packed", "features", "sensor_fault")

    def __init__(self, t, q, qdot, kin: ConstraintEval, F_E, lambda_d: float, packed: np.ndarray,
                 features=None, sensor_fault: bool = False):
        self.t, self.q, self.qdot, self.kin, self.F_E, self.lambda_d = t, q, qdot, kin, F_E, lambda_d
        self.packed = packed
        self.features = features  # what the compensator computed from these alone (Compensator.features)
        self.sensor_fault = sensor_fault  # the reading not finite: the last finite one stands in ("hold")

    @classmethod
    def compute(cls, t: float, plant_state: np.ndarray, sensor_reading: np.ndarray, reference: np.ndarray,
                kin: ConstraintEval, Lambda, K_D, K_F: float, sensor_fault: bool = False) -> "ControlSignals":
        """The signals of the three inputs (INPUTS) with the kinematics at q = plant_state[:5]."""
        p = np.empty(SIGNALS_SIZE)
        law_signals(plant_state, sensor_reading, reference, INPUT_OFFSETS, THETA1, kin.L, kin.J_h[0], kin.J_b,
                    Lambda, K_D, float(K_F), p)
        return cls(t, plant_state[:NUM_JOINTS], plant_state[NUM_JOINTS:], kin, sensor_reading[_F_E],
                   float(reference[_LAMBDA_D]), p, None, sensor_fault)

    @property
    def x(self) -> np.ndarray:
        """x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (P-16), 20 entries."""
        return self.packed[X]

    @property
    def L_s_norm(self) -> float:
        return float(self.packed[_NORM])

    @property
    def lambda_err(self) -> float:
        return float(self.packed[_ERR])

    def learning_signal(self, k_lambda: float = 0.0) -> tuple[np.ndarray, float]:
        """(r, ||r||): what a compensator learns from. k_lambda = 0: r = L s, (P-23)'s; else
        r = L s - k_lambda J_h^T lambda_err (ours), which also carries the force error along
        J_h^T, the direction L s cannot see (J_h L = 0): docs/neural.md."""
        if not k_lambda:
            return self.L_s, self.L_s_norm
        r = self.L_s - k_lambda * self.kin.J_h[0] * self.lambda_err
        return r, math.sqrt(r @ r)

    @property
    def force(self) -> float:
        """lambda_d + K_F lambda_err: the force term of (P-17) without the integral."""
        return float(self.packed[_FORCE])

    def view(self, name: str) -> np.ndarray:
        """The packed signal `name` of SIGNALS, as an array (1 entry for the scalars)."""
        return self.packed[SIGNALS[name]]


def _signal_view(name):
    entries = SIGNALS[name]
    return property(lambda self: self.packed[entries], doc=f"{name} ({SIGNALS.size_of(name)}), a view.")


for _name in ("e", "edot", "theta1d", "theta1d_dot", "theta1d_ddot", "s", "theta1r_dot", "theta1r_ddot", "L_s",
              "u_PD", "nu", "u_known"):
    setattr(ControlSignals, _name, _signal_view(_name))


class Compensator:
    """f_hat and its adaptation. Subclasses set num_states and implement output() (f_hat) and
    derivative() (the state's time derivative), or evaluate() (both at once); the other side is
    derived. The controller asks for f_hat and for the derivative apart, at different states
    (after and before the integrator's step), so output() and derivative() are what it calls.
    Those whose work splits into a part of the signals alone and a part of the state put the
    first in features(), computed once per sample and handed on as sig.features. `state` is a
    read-only view of the context's continuous state, valid during the call: copy it to keep it."""

    num_states: int = 0
    needs_Ldot: bool = False

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.num_states)

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics):
        """The state-independent part of output() and derivative() (default: none)."""
        return None

    def evaluate(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics):
        """Returns (f_hat (5), state_dot (num_states)): output() and derivative()."""
        if not (_overrides(self, "output") and _overrides(self, "derivative")):
            self._not_implemented()
        return self.output(state, sig, kinematics), self.derivative(state, sig, kinematics)

    def output(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat (5); by default evaluate()'s."""
        if not _overrides(self, "evaluate"):
            self._not_implemented()
        return self.evaluate(state, sig, kinematics)[0]

    def derivative(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """The time derivative of the state (num_states); by default evaluate()'s."""
        if not _overrides(self, "evaluate"):
            self._not_implemented()
        return self.evaluate(state, sig, kinematics)[1]

    def _not_implemented(self):
        raise NotImplementedError(f"{type(self).__name__} is a Compensator: implement output(state, sig, kinematics) "
                                  f"(f_hat) and derivative(state, sig, kinematics) (the state's time derivative), "
                                  f"or evaluate(state, sig, kinematics) returning both")


def _overrides(compensator: Compensator, name: str) -> bool:
    """Whether the compensator's class implements the method `name` of Compensator itself."""
    return getattr(type(compensator), name) is not getattr(Compensator, name)


class NoCompensator(Compensator):
    """f_hat = 0: the hybrid PD baseline with force feedback."""

    def evaluate(self, state, sig, kinematics):
        return np.zeros(NUM_JOINTS), np.zeros(0)
