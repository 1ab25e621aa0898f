"""The neural compensator of the paper's controller (`neural`: the hybrid law (P-17) around it).

One single-output network per joint j (P-18, P-19):

    f_hat_j = W_j^T sigma(D_j^T x_j)

sigma the logistic sigmoid, D_j fixed and random (uniform in [-1, 1], seeded; the paper's range
is lost), W_j adapted from zero by (P-23):

    W_j_dot = F_W sigma_j (L s)_j - k_W F_W ||L s|| W_j

The weights of all networks, W_1 .. W_5 one after the other, are the controller's continuous
state. All networks are evaluated at once: one product of x with the stack of the D_j (each
network's rows placed at the entries of x it reads), one sigmoid, and a segment sum.

Inputs x_j are chosen from x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (theta1 =
(q1, q3, q4, q5)) plus a constant 1 (PAPER_INPUTS; the "paper" preset, 11, 10, 10, 12, 4 inputs;
the reasoning, from what each joint's share of f (P-16) depends on: docs/neural.md):

- base q1 (11): e1, edot1, q3d, q4d, the rates and accelerations of q1d, q3d, q4d, 1.
- shoulder q2 (10): e3, e4, q3d, q4d, the rates of q1d, q3d, q4d, the accelerations of q3d,
  q4d, 1.
- elbow q3 (10): e3, edot3, q3d, q4d, the rates of q1d, q3d, q4d, the accelerations of q3d,
  q4d, 1.
- wrist pitch q4 (12): e4, edot4, q3d, q4d, q5d, the rates of q1d, q3d, q4d, q5d, the
  accelerations of q3d, q4d, 1.
- roll q5 (4): e5, edot5, the acceleration of q5d, 1.

The "full" preset gives every network all 20 entries of x and the constant 1.
"""

from __future__ import annotations

from dataclasses import field

import numpy as np

from ..common.arm import NUM_JOINTS, THETA1_INDEX
from ..common.checks import config, integer, nonneg, one_of, require
from ..model.kinematics import ConstraintKinematics
from .compensator import Compensator, ControlSignals
from .law_kernel import SIGNALS, X
from .networks import adaptation, hidden_layer, segment_dot


@config
class NeuralConfig:
    """The per-joint networks f_hat_j = W_j^T sigma(D_j^T x_j) (P-18, P-19)."""

    inputs: str = "paper"
    """Input selection: "paper" (11, 10, 10, 12, 4 inputs with the constant 1; see
    docs/neural.md for the reasoning) or "full" (each network takes all of x and 1)."""
    hidden: list[int] = field(default_factory=lambda: [15, 15, 15, 15, 9])
    """Hidden neurons per joint network."""
    seed: int = 0
    """Seed of the fixed random input weights D_j, uniform in [-1, 1]."""
    F_W: float = 4.0
    """Adaptation gain, F_W = F_W I (P-23). 0 switches adaptation off."""
    k_W: float = 0.1
    """The sigma-modification gain k_W of (P-23)."""

    def check(self, key: str = "controller.neural") -> None:
        one_of(self.inputs, f"{key}.inputs", ("paper", "full"))
        require(len(self.hidden) == NUM_JOINTS, f"{key}.hidden", f"a list of {NUM_JOINTS} integers", self.hidden)
        for i, h in enumerate(self.hidden):
            integer(h, f"{key}.hidden[{i}]", 1)
        nonneg(self.F_W, f"{key}.F_W")
        nonneg(self.k_W, f"{key}.k_W")


# Offsets of the blocks of x in SIGNALS, the constant 1 after x, and the place of each theta1
# joint (q1, q3, q4, q5) within a block.
E, ED, TD, TDD, TDDD = (SIGNALS.start(name) for name in ("e", "edot", "theta1d", "theta1d_dot", "theta1d_ddot"))
ONE = X.stop
E_ALL = range(ONE)  # the 20 entries of x
Q1, Q3, Q4, Q5 = (THETA1_INDEX.index(j) for j in (0, 2, 3, 4))

PAPER_INPUTS = [
    [E + Q1, ED + Q1, TD + Q3, TD + Q4, TDD + Q1, TDD + Q3, TDD + Q4, TDDD + Q1, TDDD + Q3, TDDD + Q4, ONE],
    [E + Q3, E + Q4, TD + Q3, TD + Q4, TDD + Q1, TDD + Q3, TDD + Q4, TDDD + Q3, TDDD + Q4, ONE],
    [E + Q3, ED + Q3, TD + Q3, TD + Q4, TDD + Q1, TDD + Q3, TDD + Q4, TDDD + Q3, TDDD + Q4, ONE],
    [E + Q4, ED + Q4, TD + Q3, TD + Q4, TD + Q5, TDD + Q1, TDD + Q3, TDD + Q4, TDD + Q5, TDDD + Q3, TDDD + Q4, ONE],
    [E + Q5, ED + Q5, TDDD + Q5, ONE],
]
FULL_INPUTS = [list(range(ONE + 1))] * NUM_JOINTS


def sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


class NeuralCompensator(Compensator):
    """Five single-output networks with the adaptive law (P-23); state: W_1 .. W_5 stacked."""

    def __init__(self, config: NeuralConfig):
        self.config = config
        self.inputs = [list(ix) for ix in (PAPER_INPUTS if config.inputs == "paper" else FULL_INPUTS)]
        self.hidden = [int(h) for h in config.hidden]
        rng = np.random.default_rng(config.seed)
        self.D = [rng.uniform(-1.0, 1.0, size=(len(ix), h)) for ix, h in zip(self.inputs, self.hidden)]
        self.F_W = float(config.F_W)
        self.k_W = float(config.k_W)
        # Vectorised form. x_j picks entries of [x; 1], so D_j^T x_j of every network at once is
        # one product: [x; 1] with the stack of the D_j, each block's rows placed at its inputs'
        # indices (D_x for x, the row of the constant 1 as a bias b).
        n_h = sum(self.hidden)
        D_stack = np.zeros((len(E_ALL) + 1, n_h))
        c = 0
        for ix, D in zip(self.inputs, self.D):
            D_stack[ix, c : c + D.shape[1]] = D  # a network's inputs are distinct: no overlap
            c += D.shape[1]
        self._D_x, self._b = D_stack[:-1].copy(), D_stack[-1].copy()
        self._joint_of_neuron = np.repeat(np.arange(NUM_JOINTS), self.hidden)
        self.num_states = n_h

    @property
    def input_sizes(self) -> list[int]:
        return [len(ix) for ix in self.inputs]

    def split(self, W_flat: np.ndarray) -> list[np.ndarray]:
        """The weight vectors W_1 .. W_5 of a stacked state."""
        return np.split(np.asarray(W_flat), np.cumsum(self.hidden)[:-1])

    def hidden_outputs(self, x: np.ndarray) -> np.ndarray:
        """sigma(D_j^T x_j) of every network, stacked (one entry per hidden neuron)."""
        return hidden_layer(np.asarray(x, float), self._D_x, self._b)

    def f_hat(self, W_flat: np.ndarray, x: np.ndarray) -> np.ndarray:
        """f_hat_j = W_j^T sigma(D_j^T x_j) (P-19)."""
        return segment_dot(np.asarray(W_flat, float), self.hidden_outputs(x), self._joint_of_neuron, NUM_JOINTS)

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """sigma, the hidden outputs: they do not depend on W (once per sample)."""
        return hidden_layer(sig.x, self._D_x, self._b)

    def output(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat_j = W_j^T sigma_j (P-19), every network at once."""
        return segment_dot(state, self._sigma(sig), self._joint_of_neuron, NUM_JOINTS)

    def derivative(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """W_j_dot = F_W sigma_j (L s)_j - k_W F_W ||L s|| W_j (P-23)."""
        return adaptation(state, self._sigma(sig), sig.L_s, self._joint_of_neuron, self.F_W, self.k_W, sig.L_s_norm)

    def evaluate(self, state, sig: ControlSignals, kinematics: ConstraintKinematics):
        return self.output(state, sig, kinematics), self.derivative(state, sig, kinematics)

    def _sigma(self, sig: ControlSignals) -> np.ndarray:
        return sig.features if sig.features is not None else self.features(sig, None)


class NeuralForceCompensator(NeuralCompensator):
    """The paper's networks with a law that also learns from the force error (ours):

        W_j_dot = F_W sigma_j r_j - k_W F_W ||r|| W_j,   r = L s - k_lambda J_h^T lambda_err

    so that f_hat also takes up the part of f along J_h^T, which (P-23) cannot see (J_h L = 0);
    k_lambda = 0 is (P-23). Why, and the Lyapunov argument: docs/neural.md.
    """

    def __init__(self, config: NeuralConfig, k_lambda: float):
        super().__init__(config)
        self.k_lambda = float(k_lambda)

    def derivative(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """(P-23)'s kernel with r in place of L s."""
        r, r_norm = sig.learning_signal(self.k_lambda)
        return adaptation(state, self._sigma(sig), r, self._joint_of_neuron, self.F_W, self.k_W, r_norm)
