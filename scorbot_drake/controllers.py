"""The controllers by name: every one is the hybrid law (P-17) with its own f_hat.

    neural   the paper's: per-joint neural networks adapted by (P-23)
    adaptive the model-based comparison (SPEC section 5): f_hat = Y a_hat + M_r qr_ddot with the
             regressor Y from Drake's inverse dynamics, a_hat_dot = Gamma Y^T L s
             (scorbot_drake/adaptive.py)
    pd       the baseline: f_hat = 0 (hybrid PD with force feedback)
"""

from __future__ import annotations

import numpy as np

from .adaptive import AdaptiveHybridController
from .hybrid import HybridForceController, NoCompensator
from .kinematics import ConstraintKinematics
from .neural import NeuralHybridController
from .scenario import Scenario, ScenarioError
from .world import make_arm_plant

CONTROLLER_NAMES = ("neural", "adaptive", "pd")


def effort_limits(plant) -> np.ndarray:
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


def make_controller(scenario: Scenario, name: str = "neural", kinematics: ConstraintKinematics | None = None):
    """The named controller for scenario, with its own plant and kinematics."""
    if name not in CONTROLLER_NAMES:
        raise ScenarioError(f"unknown controller '{name}': choose one of {list(CONTROLLER_NAMES)}")
    kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)
    limits = effort_limits(kinematics.plant)
    if name == "neural":
        return NeuralHybridController(kinematics, scenario.controller, limits)
    if name == "adaptive":
        return AdaptiveHybridController(kinematics, scenario.controller, limits, scenario.joint_friction.viscous)
    return HybridForceController(kinematics, scenario.controller, NoCompensator(), limits)


__all__ = ["CONTROLLER_NAMES", "make_controller", "effort_limits", "make_arm_plant"]
