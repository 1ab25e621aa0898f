"""Excitation trajectories: a finite Fourier series per joint (Swevers, Ganseman, Tukel, De
Schutter and Van Brussel, "Optimal robot excitation and identification", IEEE TRA 1997), its
coefficients chosen for the condition number of the base regressor along it.

    q_j(t) = q0_j + sum_l [ a_jl / (w l) sin(w l t) - b_jl / (w l) cos(w l t) ],   w = 2 pi / T_f

The series starts and ends each period at rest, without a jump in acceleration: sum_l a_jl = 0
(qdot(0) = 0) and sum_l l b_jl = 0 (qddot(0) = 0), imposed on the last harmonic's coefficients.
`design_excitation` draws candidates at random and refines the best by random steps of shrinking
size, keeping a candidate only if, over a period sampled every 20 ms, every joint stays within
90% of its range and of its velocity limit, the prior model's torque within 80% of the drive's
limit, and the tool tip and the wrist 5 cm above the table and the tip 12 cm from the base's axis
(clear of the arm's own base); it minimises the condition number of the base regressor stacked
over the period, its columns scaled to unit length.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from ..common.arm import NUM_JOINTS
from ..model.world import make_arm_plant
from .base import BaseParameters, arm_base_parameters
from .model import ArmRegressor, prior_parameters

CLEARANCE = 0.05
"""How far above the table's top the tool tip and the wrist stay [m]."""
BASE_RADIUS = 0.12
"""How far from the base's axis the tool tip stays [m]."""


@dataclass
class FourierExcitation:
    """The series of the module's docstring: period T_f [s], q0 (5), a and b (5 x harmonics)."""

    period: float
    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    condition: float = math.inf
    """The condition number of the scaled base regressor along one period (design_excitation's)."""

    def at(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qdot, qddot) at the times t (n x 5 each)."""
        t = np.atleast_1d(np.asarray(t, float))[:, None, None]
        w = 2.0 * math.pi / self.period
        l = np.arange(1, self.a.shape[1] + 1)[None, None, :]
        s, c = np.sin(w * l * t), np.cos(w * l * t)
        a, b = self.a[None], self.b[None]
        q = self.q0[None] + np.sum(a / (w * l) * s - b / (w * l) * c, axis=2)
        qdot = np.sum(a * c + b * s, axis=2)
        qddot = np.sum(w * l * (-a * s + b * c), axis=2)
        return q, qdot, qddot

    def as_dict(self) -> dict:
        return {"period": self.period, "q0": self.q0.tolist(), "a": self.a.tolist(), "b": self.b.tolist(),
                "condition": self.condition}

    @staticmethod
    def from_dict(d: dict) -> FourierExcitation:
        return FourierExcitation(float(d["period"]), np.asarray(d["q0"], float), np.asarray(d["a"], float),
                                 np.asarray(d["b"], float), float(d.get("condition", math.inf)))


def _at_rest_at_start(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """a and b with the last harmonic set so that qdot(0) = qddot(0) = 0."""
    a, b = a.copy(), b.copy()
    L = a.shape[1]
    a[:, -1] = -a[:, :-1].sum(axis=1)
    b[:, -1] = -(np.arange(1, L) * b[:, :-1]).sum(axis=1) / L
    return a, b


@dataclass
class ExcitationLimits:
    """What a candidate must keep to (the module's docstring), from the scenario's arm."""

    scenario: object
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    vmax: np.ndarray = field(init=False)
    effort: np.ndarray = field(init=False)

    def __post_init__(self):
        from ..control.registry import effort_limits
        from ..model.screw import ScrewChain

        plant = make_arm_plant(self.scenario)
        lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        self.lower, self.upper = mid - 0.9 * half, mid + 0.9 * half
        self.vmax = 0.9 * plant.GetVelocityUpperLimits()
        self.effort = 0.8 * effort_limits(plant)
        from ..common.arm import JOINT_NAMES, TOOL_TIP_FRAME

        self._tip = ScrewChain.from_plant(plant, JOINT_NAMES, plant.GetFrameByName(TOOL_TIP_FRAME))
        self._wrist = ScrewChain.from_plant(plant, JOINT_NAMES[:4], plant.GetFrameByName("wrist_pitch_link"))
        self.table_top = float(self.scenario.table.top_z)

    def violation(self, q, qdot, tau) -> str | None:
        """Why the sampled motion breaks a limit, or None."""
        if np.any(q < self.lower) or np.any(q > self.upper):
            return "joint range"
        if np.any(np.abs(qdot) > self.vmax):
            return "velocity"
        if np.any(np.abs(tau) > self.effort):
            return "torque"
        tips = self._tip.positions(q)
        wrists = self._wrist.positions(q[:, :4])
        if np.any(tips[:, 2] < self.table_top + CLEARANCE) or np.any(wrists[:, 2] < self.table_top + CLEARANCE):
            return "table"
        if np.any(np.hypot(tips[:, 0], tips[:, 1]) < BASE_RADIUS):
            return "base"
        return None


def excitation_condition(regressor: ArmRegressor, base: BaseParameters, q, qdot, qddot) -> float:
    """The condition number of the base regressor stacked over the states, columns scaled."""
    return scaled_condition(base.columns(regressor.stack(q, qdot, qddot)))


def scaled_condition(Wb: np.ndarray) -> float:
    """The condition number of Wb with its columns scaled to unit length (inf: a column of zeros)."""
    norms = np.linalg.norm(Wb, axis=0)
    if np.any(norms == 0):
        return math.inf
    return float(np.linalg.cond(Wb / norms))


def design_excitation(scenario, period: float = 10.0, harmonics: int = 5, tries: int = 60, refine: int = 120,
                      seed: int = 0, q0=None) -> FourierExcitation:
    """The excitation of the module's docstring, around q0 (default: the middle of the joints'
    ranges, the wrist turned up)."""
    rng = np.random.default_rng(seed)
    limits = ExcitationLimits(scenario)
    regressor, base = ArmRegressor(scenario), arm_base_parameters(scenario)
    theta = prior_parameters(scenario)
    q0 = np.asarray(q0 if q0 is not None else [0.0, 0.6, -0.9, 0.3, 0.0], float)
    t = np.arange(0.0, period, 0.02)
    amplitude = limits.vmax[:, None] / harmonics
    broken = Counter()  # the limits the candidates broke, by name

    def score(a, b):
        a, b = _at_rest_at_start(a, b)
        ex = FourierExcitation(period, q0, a, b)
        q, qd, qdd = ex.at(t)
        W = regressor.stack(q, qd, qdd)
        tau = (W @ theta).reshape(-1, NUM_JOINTS)
        why = limits.violation(q, qd, tau)
        if why is not None:
            broken[why] += 1
            return math.inf, ex
        ex.condition = scaled_condition(base.columns(W))
        return ex.condition, ex

    best, best_ab = math.inf, None
    for _ in range(tries):
        a, b = rng.uniform(-1, 1, (2, NUM_JOINTS, harmonics)) * amplitude
        c, _ = score(a, b)
        if c < best:
            best, best_ab = c, (a, b)
    if best_ab is None:
        why = (", ".join(f"{name} {count}" for name, count in broken.most_common()) if broken
               else "none; each left a base parameter unexcited")
        raise ValueError(f"no excitation within the limits in {tries} tries (the limits broken: {why}): fewer "
                         "harmonics, a longer period, or another q0")
    step = 0.3
    for k in range(refine):
        a, b = (x + step * rng.normal(size=x.shape) * amplitude for x in best_ab)
        c, _ = score(a, b)
        if c < best:
            best, best_ab = c, (a, b)
        if k % 40 == 39:
            step *= 0.5
    return score(*best_ab)[1]


__all__ = ["ExcitationLimits", "FourierExcitation", "design_excitation", "excitation_condition", "scaled_condition"]
