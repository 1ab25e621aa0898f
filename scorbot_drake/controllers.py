"""The controllers by name: every one is the hybrid law (P-17) with its own f_hat.

    neural   the paper's: per-joint neural networks adapted by (P-23)
    adaptive the model-based comparison (SPEC section 5): f_hat = Y a_hat + M_r qr_ddot with the
             regressor Y from Drake's inverse dynamics, a_hat_dot = Gamma Y^T L s
             (scorbot_drake/adaptive.py)
    pd       the baseline: f_hat = 0 (hybrid PD with force feedback)
    neural_force  the paper's networks with a law that also learns from the force error
             (ours; scorbot_drake/neural.py, NeuralForceCompensator)
    rbf      Gaussian RBF networks per joint, fixed centres over the reference's range, weights
             adapted by (P-23)'s law (scorbot_drake/compensators.py)
    two_layer  one two-layer network, both layers tuned by the law of Lewis, Yesildirek and
             Liu 1996 (scorbot_drake/compensators.py)

A controller of one's own goes by the same road as "FILE.py:FUNCTION" or "MODULE:FUNCTION":
FUNCTION(scenario, kinematics) returns the LeafSystem (with the ports of HybridForceController:
`plant_state`, `sensor_reading`, `reference` in, `actuation` out, or the former `lambda`, `F_E`,
`theta1d`, `theta1d_dot`, `theta1d_ddot`, `lambda_d` in place of the two packed ones; most
simply a HybridForceController around one's own Compensator). `simulate`, `compare` and
the command line then take it beside the built-in names.
"""

from __future__ import annotations

import numpy as np

from .adaptive import AdaptiveHybridController
from .compensators import RBFHybridController, TwoLayerHybridController, reference_ranges
from .hybrid import HybridForceController, NoCompensator
from .kinematics import ConstraintKinematics
from .neural import NeuralForceHybridController, NeuralHybridController
from .scenario import Scenario, ScenarioError
from .world import make_arm_plant

CONTROLLER_NAMES = ("neural", "adaptive", "pd", "neural_force", "rbf", "two_layer")


def effort_limits(plant) -> np.ndarray:
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


def is_controller_spec(name) -> bool:
    """A built-in name, or FILE.py:FUNCTION / MODULE:FUNCTION."""
    return isinstance(name, str) and (name in CONTROLLER_NAMES or (name.count(":") == 1 and all(name.split(":"))))


def check_controller_spec(name) -> None:
    if not is_controller_spec(name):
        raise ScenarioError(f"unknown controller '{name}': choose one of {', '.join(CONTROLLER_NAMES)}, "
                            "or FILE.py:FUNCTION / MODULE:FUNCTION for one's own")


def load_factory(spec: str):
    """FUNCTION of "FILE.py:FUNCTION" or "MODULE:FUNCTION"."""
    import importlib
    import importlib.util
    from pathlib import Path

    where, func = spec.split(":")
    if where.endswith(".py"):
        path = Path(where)
        if not path.is_file():
            raise ScenarioError(f"controller '{spec}': no file '{path}'")
        module_spec = importlib.util.spec_from_file_location(f"_controller_{path.stem}", path)
        module = importlib.util.module_from_spec(module_spec)
        module_spec.loader.exec_module(module)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as e:
            raise ScenarioError(f"controller '{spec}': cannot import '{where}': {e}") from None
    factory = getattr(module, func, None)
    if not callable(factory):
        raise ScenarioError(f"controller '{spec}': '{where}' has no function '{func}'")
    return factory


def make_controller(scenario: Scenario, name: str = "neural", kinematics: ConstraintKinematics | None = None,
                    profile: bool = False):
    """The named controller for scenario, with its own plant and kinematics; profile=True times
    a built-in controller's callbacks into its `stats` (profiling.CallStats)."""
    check_controller_spec(name)
    kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)
    if name not in CONTROLLER_NAMES:
        from pydrake.systems.framework import LeafSystem

        controller = load_factory(name)(scenario, kinematics)
        if not isinstance(controller, LeafSystem):
            raise ScenarioError(f"controller '{name}' returned {type(controller).__name__}, not a LeafSystem")
        return controller
    limits = effort_limits(kinematics.plant)
    if name == "neural":
        return NeuralHybridController(kinematics, scenario.controller, limits, profile)
    if name == "neural_force":
        return NeuralForceHybridController(kinematics, scenario.controller, limits, profile)
    if name == "rbf":
        return RBFHybridController(kinematics, scenario.controller, limits, profile,
                                   reference_range=reference_ranges(scenario, kinematics))
    if name == "two_layer":
        return TwoLayerHybridController(kinematics, scenario.controller, limits, profile)
    if name == "adaptive":
        return AdaptiveHybridController(kinematics, scenario.controller, limits, scenario.joint_friction.viscous, profile)
    return HybridForceController(kinematics, scenario.controller, NoCompensator(), limits, profile)


__all__ = ["CONTROLLER_NAMES", "make_controller", "check_controller_spec", "load_factory", "effort_limits", "make_arm_plant"]
