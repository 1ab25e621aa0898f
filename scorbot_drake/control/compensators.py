"""Two more compensators of the one hybrid law (P-17): Gaussian RBF networks, and a two-layer
network with both layers tuned. Each is a `Compensator` (compensator.py), with its config
(RBFConfig, TwoLayerConfig) in this module; the registry builds the law around it (derivation
and measurements: docs/compensators.md).

Notation: x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (20, sig.x; theta1 = (q1, q3, q4,
q5)), r = L s (5, the reduced-coordinate error the law (P-17) feeds back; Lewis et al.'s r),
||r|| its Euclidean norm.

rbf: one Gaussian radial-basis network per joint j (ours, in the frame of the paper's P-18..P-23)
---------------------------------------------------------------------------------------------------

    f_hat_j = W_j^T phi_j(x_j),   phi_jk = exp(-||u(x_j) - c_jk||^2 / (2 w_j^2))  (k = 1..N_j)
    W_j_dot = F_W phi_j r_j - k_W F_W ||r|| W_j                                   (P-23's form)

plus, with `bias`, one constant unit phi_j0 = 1 per network (adapted like the others). x_j are
the paper's inputs of joint j (neural.PAPER_INPUTS, which index [x; 1]) less the constant 1:
10, 9, 9, 11 and 3 entries.

The centres and widths are fixed, computed once when the controller is built:

1. The box. For each entry of x: e in [-e_range, e_range], edot in [-edot_range, edot_range];
   theta1d, theta1d_dot, theta1d_ddot in [min - m (max - min), max + m (max - min)], min and max
   over the task's reference sampled every 0.01 s from 0 to its end (`reference_ranges`:
   TaskReference(scenario).sample), m = `margin`. An entry whose box is narrower than 1e-9
   (a reference part that never moves, e.g. a roll of amplitude 0) is left out of the distance.
2. Normalised coordinates u_i = (x_i - lo_i) / (hi_i - lo_i), the box mapped onto [0, 1]^d_j.
3. Centres: the first N_j points (n = 1..N_j) of the R_d low-discrepancy sequence in d_j =
   dim(x_j) dimensions, c_n = frac(1/2 + n alpha), alpha_i = g^-i (i = 1..d_j), g the positive
   root of g^(d_j + 1) = g + 1 (M. Roberts' generalised golden ratio; in one dimension the
   golden-ratio sequence). Deterministic (no seed).
4. Width: one per network, w_j = width_scale times the mean over its centres of the distance to
   the nearest other centre (in u). A network of one centre takes w_j = width_scale.

two_layer: one network for all five joints (Lewis, Yesildirek and Liu 1996)
---------------------------------------------------------------------------

F. L. Lewis, A. Yesildirek, K. Liu, "Multilayer neural-net robot controller with guaranteed
tracking performance", IEEE Trans. Neural Networks 7(2), 388-399, 1996: their tuning law with
the sigma' terms and the e-modification (the "augmented backprop" form), written here from the
paper's equations:

    f_hat = W^T sigma_hat,   sigma_hat = [1; sigma(z)],   z = V^T xbar,   xbar = [x_sel; 1]
    W_dot =  F sigma_hat r^T - F sigma_hat' V^T xbar r^T - kappa F ||r|| W
    V_dot =  G xbar (sigma_hat'^T W r)^T                 - kappa G ||r|| V

sigma the logistic sigmoid, sigma_hat' = d sigma_hat / dz the (N2 + 1) x N2 Jacobian at z: a
zero first row (the constant unit), then diag(sigma(z) (1 - sigma(z))). So, entry by entry,
sigma_hat' V^T xbar = [0; sigma (1 - sigma) z] and sigma_hat'^T W r = sigma (1 - sigma) * (W_1: r)
(W_1: the rows of W after the constant's). Signs: theirs (e = q_d - q, r = edot + Lambda e,
tau = f_hat + K_v r - v) are ours (e = theta1d - theta1, u = f_hat + K_D L s (P-17), r = L s).
F = F I, G = G I, kappa the config's. Their robustifying term v = -K_Z (||Z_hat||_F + Z_M) r is
left out: the paper's law (P-17) has none.

Sizes: xbar has x_sel (19 entries: the union of neural.PAPER_INPUTS, i.e. all of x but theta1d
of the base q1) and a 1; V is 20 x N2, W is (N2 + 1) x 5: one network for all joints, as in
Lewis et al. State: W row-major ((N2 + 1) x 5) then V row-major (20 x N2), stacked. W(0) = 0,
V(0) uniform in [-V_init, V_init], seeded with controller.two_layer.seed.
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np

from ..common.arm import NUM_JOINTS
from ..common.checks import config, integer, nonneg, positive, require
from ..model.kinematics import ConstraintKinematics
from .compensator import Compensator, ControlSignals
from .networks import adaptation, segment_dot
from .neural import ED, ONE, PAPER_INPUTS, TD, E


@config
class RBFConfig:
    """The rbf controller (scorbot_drake/control/compensators.py): one Gaussian radial-basis network per
    joint, f_hat_j = W_j^T phi_j(x_j), on the paper's inputs x_j (neural.PAPER_INPUTS), with
    fixed centres spread over the box the task's reference spans and W_j adapted by (P-23)."""

    centres: list[int] = field(default_factory=lambda: [40, 40, 40, 40, 12])
    """Gaussian units per joint network (1 to 1000 each), placed by the R_d low-discrepancy
    sequence in the input box."""
    bias: bool = True
    """A constant unit (phi = 1) in each network besides the Gaussians."""
    width_scale: float = 2.0
    """Each network's common width w_j = width_scale times the mean distance from a centre to its
    nearest neighbour, in the box's normalised coordinates."""
    e_range: float = 0.02
    """The box of the position errors e: [-e_range, e_range] [rad]."""
    edot_range: float = 0.1
    """The box of the rate errors edot: [-edot_range, edot_range] [rad/s]."""
    margin: float = 0.1
    """The reference's range of each input widened by this fraction of it on either side."""
    F_W: float = 10.0
    """Adaptation gain F_W of (P-23) on the RBF weights. 0 switches adaptation off."""
    k_W: float = 0.1
    """The e-modification gain k_W of (P-23)."""

    def check(self, key: str = "controller.rbf") -> None:
        require(len(self.centres) == NUM_JOINTS, f"{key}.centres", f"a list of {NUM_JOINTS} integers", self.centres)
        for i, h in enumerate(self.centres):
            integer(h, f"{key}.centres[{i}]", 1, 1000)
        for name in ("width_scale", "e_range", "edot_range"):
            positive(getattr(self, name), f"{key}.{name}")
        for name in ("margin", "F_W", "k_W"):
            nonneg(getattr(self, name), f"{key}.{name}")


@config
class TwoLayerConfig:
    """The two_layer controller (scorbot_drake/control/compensators.py): one network for all joints,
    f_hat = W^T sigma(V^T xbar), both layers tuned by the law of Lewis, Yesildirek and Liu
    (IEEE Trans. Neural Networks 7(2), 1996) with L s in place of their r."""

    hidden: int = 20
    """Hidden sigmoid neurons (1 to 1000); the output layer has them and a constant 1."""
    seed: int = 0
    """The seed of V(0) (`compare --seeds N` runs seed, seed + 1, ...)."""
    V_init: float = 1.0
    """V(0) uniform in [-V_init, V_init]; W(0) = 0."""
    F: float = 10.0
    """Output-layer gain F = F I. 0 switches its adaptation off."""
    G: float = 1.0
    """Hidden-layer gain G = G I. 0 switches its adaptation off (V stays V(0))."""
    kappa: float = 0.1
    """The e-modification gain kappa of both layers."""

    def check(self, key: str = "controller.two_layer") -> None:
        integer(self.hidden, f"{key}.hidden", 1, 1000)
        integer(self.seed, f"{key}.seed", 0)
        positive(self.V_init, f"{key}.V_init")
        for name in ("F", "G", "kappa"):
            nonneg(getattr(self, name), f"{key}.{name}")


RBF_INPUTS = [[i for i in ix if i != ONE] for ix in PAPER_INPUTS]
"""The entries of x (0..19) each joint's RBF network reads: the paper's, less the constant 1."""
TWO_LAYER_INPUTS = sorted({i for ix in RBF_INPUTS for i in ix})
"""The entries of x the two-layer network reads: the union of the paper's inputs (19)."""
REFERENCE_PARTS = slice(TD, ONE)
"""theta1d, theta1d_dot, theta1d_ddot within x (entries 8..19)."""
REFERENCE_DT = 0.01
"""The sampling of the reference for its ranges [s]."""
DEGENERATE = 1e-9
"""A box narrower than this is an input that does not move: left out of the distances."""


# --- rbf ---------------------------------------------------------------------------------------


def reference_ranges(scenario, kinematics: ConstraintKinematics | None = None,
                     dt: float = REFERENCE_DT) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of theta1d, theta1d_dot, theta1d_ddot (12 each, in the order of x's entries
    8..19) over the task's reference sampled every dt from 0 to its end (the end included)."""
    from ..task.reference import TaskReference

    ref = TaskReference(scenario, kinematics)
    times = np.append(np.arange(0.0, ref.duration, dt), ref.duration)
    s = ref.sample(times)
    parts = np.hstack([s["theta1d"], s["theta1d_dot"], s["theta1d_ddot"]])
    return parts.min(axis=0), parts.max(axis=0)


def rd_sequence(n: int, d: int) -> np.ndarray:
    """The first n points (index 1..n) of the R_d sequence in [0, 1)^d (n x d)."""
    g = 2.0
    for _ in range(60):  # Newton on g^(d+1) - g - 1 = 0 from 2 (converges to the positive root)
        g -= (g ** (d + 1) - g - 1.0) / ((d + 1) * g**d - 1.0)
    alpha = g ** -np.arange(1.0, d + 1.0)
    return np.mod(0.5 + np.arange(1, n + 1)[:, None] * alpha[None, :], 1.0)


def mean_nearest_distance(points: np.ndarray) -> float:
    """Mean over the points of the distance to the nearest other point (nan for one point)."""
    if len(points) < 2:
        return float("nan")
    d2 = ((points[:, None, :] - points[None, :, :]) ** 2).sum(-1)
    np.fill_diagonal(d2, np.inf)
    return float(np.sqrt(d2.min(axis=1)).mean())


class RBFCompensator(Compensator):
    """Five Gaussian RBF networks with fixed centres and widths, W adapted by (P-23)'s form.

    reference_lo, reference_hi: the reference's range of x's entries 8..19 (`reference_ranges`).
    State: W_1 .. W_5 stacked, each its Gaussian units' weights then (with `bias`) the constant's.
    """

    def __init__(self, config: RBFConfig, reference_lo, reference_hi, k_lambda: float = 0.0):
        self.config = config
        self.F_W, self.k_W = float(config.F_W), float(config.k_W)
        self.k_lambda = float(k_lambda)
        lo, hi = np.zeros(ONE), np.zeros(ONE)
        lo[E:ED], hi[E:ED] = -config.e_range, config.e_range
        lo[ED:TD], hi[ED:TD] = -config.edot_range, config.edot_range
        r_lo, r_hi = np.asarray(reference_lo, float), np.asarray(reference_hi, float)
        spread = r_hi - r_lo
        lo[REFERENCE_PARTS], hi[REFERENCE_PARTS] = r_lo - config.margin * spread, r_hi + config.margin * spread
        self.lo, self.hi = lo, hi
        width = hi - lo
        moving = width > DEGENERATE
        scale = np.where(moving, 1.0 / np.where(moving, width, 1.0), 0.0)  # x -> u; 0: left out
        self.inputs = [list(ix) for ix in RBF_INPUTS]
        self.centres, self.widths, self.units = [], [], []
        rows_a, rows_b, rows_i, joint = [], [], [], []
        n_bias = 1 if config.bias else 0
        for j, (ix, n) in enumerate(zip(self.inputs, config.centres)):
            ix = np.array(ix)
            used = ix[moving[ix]]
            c = rd_sequence(int(n), len(used))  # centres in u of the moving inputs
            nn = mean_nearest_distance(c)
            w = config.width_scale * (nn if math.isfinite(nn) and nn > 0 else 1.0)
            self.centres.append(c)
            self.widths.append(w)
            self.units.append(int(n) + n_bias)
            for k in range(int(n)):
                # (u_i - c_ki) / w = x_i a_ki - b_ki with a = scale / w, b = (lo scale + c) / w
                rows_i.append(used)
                rows_a.append(scale[used] / w)
                rows_b.append((lo[used] * scale[used] + c[k]) / w)
                joint.append(j)
            if n_bias:  # the constant unit: no coordinates, distance 0, phi = exp(0) = 1
                rows_i.append(np.zeros(0, int))
                rows_a.append(np.zeros(0))
                rows_b.append(np.zeros(0))
                joint.append(j)
        # Padded to the widest network: a padding column reads x's entry 0 with a = b = 0.
        d_max = max(len(i) for i in rows_i)
        n_units = len(rows_i)
        self._index = np.zeros((n_units, d_max), int)
        self._a, self._b = np.zeros((n_units, d_max)), np.zeros((n_units, d_max))
        for h, (i, a, b) in enumerate(zip(rows_i, rows_a, rows_b)):
            self._index[h, : len(i)], self._a[h, : len(a)], self._b[h, : len(b)] = i, a, b
        self._joint = np.array(joint)
        self.num_states = n_units

    def split(self, W_flat) -> list[np.ndarray]:
        """The weight vectors W_1 .. W_5 of a stacked state."""
        return np.split(np.asarray(W_flat), np.cumsum(self.units)[:-1])

    def basis(self, x: np.ndarray) -> np.ndarray:
        """phi of every unit of every network, stacked (x: the 20 entries of x)."""
        t = np.asarray(x, float)[self._index] * self._a - self._b
        return np.exp(-0.5 * np.einsum("ij,ij->i", t, t))

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """phi, independent of W (once per sample)."""
        return self.basis(sig.x)

    def _phi(self, sig: ControlSignals) -> np.ndarray:
        return sig.features if sig.features is not None else self.basis(sig.x)

    def output(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat_j = W_j^T phi_j (the networks' segment sum, networks.py)."""
        return segment_dot(state, self._phi(sig), self._joint, NUM_JOINTS)

    def derivative(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """W_j_dot = F_W phi_j r_j - k_W F_W ||r|| W_j ((P-23)'s kernel, networks.py), r = L s, or
        with k_lambda the force-aware r = L s - k_lambda J_h^T lambda_err (ControlSignals)."""
        r, r_norm = sig.learning_signal(self.k_lambda)
        return adaptation(state, self._phi(sig), r, self._joint, self.F_W, self.k_W, r_norm)

    def evaluate(self, state, sig: ControlSignals, kinematics: ConstraintKinematics):
        return self.output(state, sig, kinematics), self.derivative(state, sig, kinematics)


# --- two_layer ---------------------------------------------------------------------------------


class TwoLayerCompensator(Compensator):
    """f_hat = W^T [1; sigma(V^T xbar)], W and V tuned by Lewis, Yesildirek and Liu's law.

    seed: of V(0) (the registry passes controller.two_layer.seed).
    """

    def __init__(self, config: TwoLayerConfig, seed: int, k_lambda: float = 0.0):
        self.config = config
        self.k_lambda = float(k_lambda)
        self.inputs = list(TWO_LAYER_INPUTS)
        self.n_in = len(self.inputs) + 1  # xbar, with the constant 1
        self.n_hidden = int(config.hidden)
        self.F, self.G, self.kappa = float(config.F), float(config.G), float(config.kappa)
        self.seed = int(seed)
        rng = np.random.default_rng(self.seed)
        self.V0 = rng.uniform(-config.V_init, config.V_init, size=(self.n_in, self.n_hidden))
        self._nW = (self.n_hidden + 1) * NUM_JOINTS
        self.num_states = self._nW + self.n_in * self.n_hidden
        self._sel = np.array(self.inputs)

    def initial_state(self) -> np.ndarray:
        return np.concatenate([np.zeros(self._nW), self.V0.ravel()])

    def split(self, state) -> tuple[np.ndarray, np.ndarray]:
        """(W ((N2 + 1) x 5), V (20 x N2)), views of a stacked state."""
        state = np.asarray(state)
        return state[: self._nW].reshape(self.n_hidden + 1, NUM_JOINTS), state[self._nW :].reshape(self.n_in, self.n_hidden)

    def xbar(self, x: np.ndarray) -> np.ndarray:
        """[x_sel; 1] (20)."""
        return np.append(np.asarray(x, float)[self._sel], 1.0)

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """xbar, the one part independent of the state."""
        return self.xbar(sig.x)

    def _xbar(self, sig: ControlSignals) -> np.ndarray:
        return sig.features if sig.features is not None else self.xbar(sig.x)

    def output(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat = W^T [1; sigma(V^T xbar)]."""
        W, V = self.split(state)
        sigma = 1.0 / (1.0 + np.exp(-(self._xbar(sig) @ V)))
        return W[0] + sigma @ W[1:]

    def derivative(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """[W_dot; V_dot] by the law in the module's docstring, flattened like the state."""
        W, V = self.split(state)
        xbar = self._xbar(sig)
        r, r_norm = sig.learning_signal(self.k_lambda)  # L s, or the force-aware r
        leak = self.kappa * r_norm
        z = xbar @ V
        sigma = 1.0 / (1.0 + np.exp(-z))
        dsigma = sigma * (1.0 - sigma)
        # sigma_hat - sigma_hat' V^T xbar = [1; sigma - sigma (1 - sigma) z]
        a = np.concatenate([[1.0], sigma - dsigma * z])
        W_dot = self.F * (np.outer(a, r) - leak * W)
        back = dsigma * (W[1:] @ r)  # sigma_hat'^T W r
        V_dot = self.G * (np.outer(xbar, back) - leak * V)
        return np.concatenate([W_dot.ravel(), V_dot.ravel()])

    def evaluate(self, state, sig: ControlSignals, kinematics: ConstraintKinematics):
        return self.output(state, sig, kinematics), self.derivative(state, sig, kinematics)
