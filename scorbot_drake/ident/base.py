"""The base parameters: the combinations of theta that the arm's torques determine.

Many of the 65 parameters never reach a joint's torque (a link's inertia about an axis that
never turns) or only ever together (a distal link's mass with its proximal neighbour's first
moment). The identifiable combinations, beta = P theta, are read off the regressor numerically:
Y stacked over random states W (5 n x 65) is taken column by column in theta's order, and a
column is kept when what it adds, beyond the kept ones, is more than a relative 1e-7 of its own
length (and the column itself more than 1e-9 of the longest: rounding's columns are dropped) (a QR decomposition without pivoting, Gautier 1990, "Numerical calculation of the base
inertial parameters of robots"); the others are fitted as W_dep = W_kept K by least squares.
Then tau = W_kept beta with beta = theta_kept + K theta_dep, and P = [I K] in theta's order.

Why numerically and not Drake's DecomposeLumpedParameters: the latter needs the inverse dynamics
as a symbolic expression of all 65 parameters, which the numerical route never builds; the
numerical route also says which combinations the given states excite, not only which exist.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.arm import NUM_JOINTS
from .model import PARAMETER_NAMES, ArmRegressor

TOLERANCE = 1e-7
"""A column is kept when its part beyond the kept columns is more than this of its own length."""


@dataclass
class BaseParameters:
    """beta = P theta (the module's docstring)."""

    kept: np.ndarray
    """The indices of theta that the base parameters are named after (r)."""
    P: np.ndarray
    """r x 65: beta = P theta."""

    @property
    def count(self) -> int:
        return len(self.kept)

    def of(self, theta) -> np.ndarray:
        """beta of a full parameter vector."""
        return self.P @ np.asarray(theta, float)

    def columns(self, W) -> np.ndarray:
        """The base regressor W_kept (rows x r): W theta = W_kept beta."""
        return np.asarray(W)[:, self.kept]

    def expressions(self, digits: int = 4) -> list[str]:
        """Each base parameter as readable text, e.g. 'mcx3 + 0.22*m4 + 0.22*m5'."""
        out = []
        for row in self.P:
            terms = []
            for j in np.flatnonzero(np.abs(row) > 1e-10):
                c = row[j]
                name = PARAMETER_NAMES[j]
                if abs(c - 1.0) < 1e-12:
                    terms.append(f"+ {name}")
                elif abs(c + 1.0) < 1e-12:
                    terms.append(f"- {name}")
                else:
                    terms.append(f"{'+' if c > 0 else '-'} {abs(c):.{digits}g}*{name}")
            text = " ".join(terms)
            out.append(text[2:] if text.startswith("+ ") else text)
        return out


def random_states(scenario, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, qdot, qddot) (n x 5 each): q uniform within the joint limits, qdot within the velocity
    limits, qddot within +-2 rad/s^2."""
    from ..model.world import make_arm_plant

    plant = make_arm_plant(scenario)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    vmax = plant.GetVelocityUpperLimits()
    rng = np.random.default_rng(seed)
    q = rng.uniform(lo, hi, (n, NUM_JOINTS))
    return q, rng.uniform(-vmax, vmax, (n, NUM_JOINTS)), rng.uniform(-2.0, 2.0, (n, NUM_JOINTS))


def base_parameters(W: np.ndarray, tolerance: float = TOLERANCE) -> BaseParameters:
    """The base parameters of the stacked regressor W (the module's docstring)."""
    W = np.asarray(W, float)
    kept, basis = [], []
    floor = 1e-9 * np.linalg.norm(W, axis=0).max()  # below it a column is rounding's, not the arm's
    for j in range(W.shape[1]):
        col = W[:, j]
        norm = np.linalg.norm(col)
        if norm <= floor:
            continue
        rest = col.copy()
        for _ in range(2):  # twice: Gram-Schmidt's second pass keeps the basis orthogonal
            for u in basis:
                rest -= (u @ rest) * u
        if np.linalg.norm(rest) > tolerance * norm:
            kept.append(j)
            basis.append(rest / np.linalg.norm(rest))
    kept = np.asarray(kept, int)
    P = np.zeros((len(kept), W.shape[1]))
    P[np.arange(len(kept)), kept] = 1.0
    dep = np.setdiff1d(np.arange(W.shape[1]), kept)
    if dep.size:
        K, *_ = np.linalg.lstsq(W[:, kept], W[:, dep], rcond=None)
        K[np.abs(K) < 1e-10] = 0.0
        P[:, dep] = K
    return BaseParameters(kept, P)


def arm_base_parameters(scenario, n: int = 300, seed: int = 0) -> BaseParameters:
    """The base parameters of the scenario's arm, from n random states."""
    return base_parameters(ArmRegressor(scenario).stack(*random_states(scenario, n, seed)))


__all__ = ["BaseParameters", "arm_base_parameters", "base_parameters", "random_states"]
