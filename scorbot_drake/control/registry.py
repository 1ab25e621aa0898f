"""The controllers by name, and the one place a new one is added.

Every controller is the hybrid law (P-17) around its own compensator f_hat (hybrid.py). An entry
says how to build it from a scenario, which section of `controller:` configures it, whether its
random parts are stepped per seed by `compare --seeds`, its colour in the plots, and a line for
the docs and the command line; the CLI, compare, sweep, the plots and README's list read it.

A built-in controller is its module plus one `Entry` in `BUILTIN` below (its config section then
joins `ControllerConfig` by itself). A controller of one's own is registered at run time:

    register_controller("gravity", compensator=lambda scenario, kinematics: MyCompensator(...))

or named on the command line as FILE.py:FUNCTION / MODULE:FUNCTION, FUNCTION(scenario,
kinematics) returning the LeafSystem (ports `plant_state`, `sensor_reading`, `reference` in,
`actuation` out; most simply a HybridForceController around one's own Compensator).
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..common import plugins
from .adaptive import AdaptiveConfig, AdaptiveForceConfig, AdaptiveHybridController
from ..common.arm import NUM_JOINTS
from ..common.checks import ScenarioError, config, nonneg, one_of, positive, vector
from .compensators import (RBFConfig, RBFForceConfig, RBFHybridController, TwoLayerConfig, TwoLayerForceConfig,
                           TwoLayerHybridController, reference_ranges)
from .hybrid import HybridForceController, NoCompensator
from ..model.kinematics import ConstraintKinematics
from .neural import NeuralConfig, NeuralForceConfig, NeuralForceHybridController, NeuralHybridController
from ..task.phases import FreeSpaceConfig


def effort_limits(plant) -> np.ndarray:
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


@dataclass(frozen=True)
class Entry:
    """One controller: build(scenario, kinematics, effort_limits, profile) -> LeafSystem."""

    name: str
    build: Callable
    summary: str = ""
    section: str | None = None
    """Its section of `controller:` (e.g. "neural" for controller.neural), or None."""
    config: type | None = None
    """The section's config class (it checks itself: check(key))."""
    seed_section: str | None = None
    """The section whose `seed` `compare --seeds N` steps (None: no random parts)."""
    color: str | None = None


def _hybrid(make_compensator):
    def build(scenario, kinematics, limits, profile=False):
        return HybridForceController(kinematics, scenario.controller, make_compensator(scenario, kinematics), limits,
                                     profile)
    return build


BUILTIN = [
    Entry("neural", lambda s, k, lim, prof: NeuralHybridController(k, s.controller, lim, prof),
          "the paper's: per-joint neural networks adapted by (P-23)", "neural", NeuralConfig, "neural", "tab:blue"),
    Entry("adaptive", lambda s, k, lim, prof: AdaptiveHybridController(k, s.controller, lim, s.joint_friction.viscous,
                                                                        prof),
          "model-based: f_hat = Y a_hat, a_hat_dot = Gamma Y^T L s (SPEC section 5)", "adaptive", AdaptiveConfig,
          None, "tab:orange"),
    Entry("pd", _hybrid(lambda s, k: NoCompensator()), "the baseline: f_hat = 0 (hybrid PD with force feedback)",
          color="tab:green"),
    Entry("neural_force", lambda s, k, lim, prof: NeuralForceHybridController(k, s.controller, lim, prof),
          "the paper's networks adapted by r = L s - k_lambda J_h^T lambda_err (ours)", "neural_force",
          NeuralForceConfig, "neural", "tab:red"),
    Entry("rbf", lambda s, k, lim, prof: RBFHybridController(k, s.controller, lim, prof,
                                                              reference_range=reference_ranges(s, k)),
          "Gaussian RBF networks per joint over the reference's range, adapted by (P-23)", "rbf", RBFConfig, None,
          "tab:purple"),
    Entry("two_layer", lambda s, k, lim, prof: TwoLayerHybridController(k, s.controller, lim, prof),
          "one two-layer network, both layers tuned (Lewis, Yesildirek and Liu 1996)", "two_layer", TwoLayerConfig,
          "two_layer", "tab:brown"),
    # The force-aware learning signal r = L s - k_lambda J_h^T lambda_err for the other learning
    # compensators (neural_force above is the paper's networks'): each its own section with k_lambda.
    Entry("rbf_force", lambda s, k, lim, prof: RBFHybridController(k, s.controller, lim, prof,
                                                                    reference_range=reference_ranges(s, k),
                                                                    k_lambda=s.controller.rbf_force.k_lambda),
          "the rbf networks adapted by r = L s - k_lambda J_h^T lambda_err (ours)", "rbf_force", RBFForceConfig,
          None, "tab:pink"),
    Entry("two_layer_force", lambda s, k, lim, prof: TwoLayerHybridController(
              k, s.controller, lim, prof, k_lambda=s.controller.two_layer_force.k_lambda),
          "the two-layer network tuned with r = L s - k_lambda J_h^T lambda_err (ours)", "two_layer_force",
          TwoLayerForceConfig, "two_layer", "tab:olive"),
    Entry("adaptive_force", lambda s, k, lim, prof: AdaptiveHybridController(
              k, s.controller, lim, s.joint_friction.viscous, prof, k_lambda=s.controller.adaptive_force.k_lambda),
          "model-based, a_hat_dot = Gamma Y^T (L s - k_lambda J_h^T lambda_err) (ours)", "adaptive_force",
          AdaptiveForceConfig, None, "tab:cyan"),
]
CONTROLLERS: dict[str, Entry] = {e.name: e for e in BUILTIN}
SPARE_COLORS = ["tab:gray", "black", "gold", "navy", "teal", "crimson", "darkgreen", "slateblue"]
"""Plot colours for controllers with none of their own, none of them a built-in's."""


def controller_names() -> tuple[str, ...]:
    return tuple(CONTROLLERS)


def register_controller(name: str, build: Callable | None = None, *, compensator: Callable | None = None,
                        summary: str = "", color: str | None = None, seed_section: str | None = None) -> Entry:
    """Adds a controller by name: `build(scenario, kinematics, effort_limits, profile)` returning
    a LeafSystem, or `compensator(scenario, kinematics)` returning a Compensator that the hybrid
    law (P-17) is built around. Registering a name again replaces it."""
    if not (isinstance(name, str) and name.isidentifier()):
        raise ScenarioError(f"controller name {name!r}: allowed a Python identifier")
    if (build is None) == (compensator is None):
        raise ScenarioError(f"controller '{name}': give build= or compensator=, one of them")
    build = build or _hybrid(compensator)
    used = {e.color for e in CONTROLLERS.values()}
    color = color or next((c for c in SPARE_COLORS if c not in used), "black")
    entry = Entry(name, build, summary, None, None, seed_section, color)
    CONTROLLERS[name] = entry
    plugins.remember(build if compensator is None else compensator)
    return entry


# --- the gains of the law and every controller's section: scenario.controller ---------------


@config
class HybridGains:
    """Gains of the hybrid law (P-17) shared by every controller. Defaults: the paper's."""

    Lambda: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0, 1.0])
    """diag(Lambda), s = edot + Lambda e (P-12)."""
    K_D: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0, 1.0, 1.0])
    """diag(K_D), u_PD = K_D L s."""
    K_F: float = 3.0
    """Force error gain: u_F = J_h^T (lambda_d + K_F lambda_err + K_I int lambda_err)."""
    K_I: float = 0.0
    """Force integral gain [1/s]; 0 in the paper. Ours (the tuned preset) when > 0."""
    K_I_limit: float = 0.0
    """Anti-windup [N]: |K_I int lambda_err| is clamped at this, and the integral stops growing
    while it is; 0 is no clamp."""
    saturate: bool = True
    """Clamp u at the actuators' effort limits (the URDF's), and report it."""
    free_space: FreeSpaceConfig = field(default_factory=FreeSpaceConfig)
    """The joint-space law off the surface, in the approach and the lift-off (phases.py)."""
    sensor_fault: str = "stop"
    """When lambda or F_E is not finite: "stop" (an error naming the port and the time) or "hold"
    (hold the last finite reading, freeze the adaptation and the force integral until the sensor
    is back, and flag it on the `sensor_fault` output)."""

    def check(self, key: str = "controller") -> None:
        vector(self.Lambda, f"{key}.Lambda", NUM_JOINTS - 1, positive)
        vector(self.K_D, f"{key}.K_D", NUM_JOINTS, positive)
        for name in ("K_F", "K_I", "K_I_limit"):
            nonneg(getattr(self, name), f"{key}.{name}")
        one_of(self.sensor_fault, f"{key}.sensor_fault", ("stop", "hold"))
        self.free_space.check(f"{key}.free_space")
        for section in SECTIONS:
            getattr(self, section).check(f"{key}.{section}")


SECTIONS = {e.section: e.config for e in BUILTIN if e.section}
ControllerConfig = dataclasses.make_dataclass(
    "ControllerConfig", [(name, cls, field(default_factory=cls)) for name, cls in SECTIONS.items()],
    bases=(HybridGains,), namespace={"__doc__": HybridGains.__doc__ + " One section per controller that has a "
                                     "config (registry.BUILTIN)."})
ControllerConfig.__module__ = __name__


# --- naming and building ----------------------------------------------------------------------


def short_name(spec: str) -> str:
    """A controller's name in tables and legends: a registered name, or 'own.make' for
    '/path/own.py:make' (and 'module.make' for 'module:make')."""
    if ":" not in spec:
        return spec
    where, func = spec.rsplit(":", 1)
    return f"{Path(where).stem if where.endswith('.py') else where}.{func}"


def is_controller_spec(name) -> bool:
    """A registered name, or FILE.py:FUNCTION / MODULE:FUNCTION."""
    return isinstance(name, str) and (name in CONTROLLERS or (name.count(":") == 1 and all(name.split(":"))))


def check_controller_spec(name) -> None:
    if not is_controller_spec(name):
        raise ScenarioError(f"unknown controller '{name}': choose one of {', '.join(CONTROLLERS)}, "
                            "or FILE.py:FUNCTION / MODULE:FUNCTION for one's own")


def load_factory(spec: str):
    """FUNCTION of "FILE.py:FUNCTION" or "MODULE:FUNCTION"."""
    where, func = spec.split(":")
    if where.endswith(".py"):
        path = Path(where)
        if not path.is_file():
            raise ScenarioError(f"controller '{spec}': no file '{path}'")
        module = plugins.load_file(path)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as e:
            raise ScenarioError(f"controller '{spec}': cannot import '{where}': {e}") from None
    factory = getattr(module, func, None)
    if not callable(factory):
        raise ScenarioError(f"controller '{spec}': '{where}' has no function '{func}'")
    return factory


def make_controller(scenario, name: str = "neural", kinematics=None, profile: bool = False):
    """The named controller for scenario, with its own plant and kinematics; profile=True times
    a built-in controller's callbacks into its `stats` (profiling.CallStats)."""
    check_controller_spec(name)
    kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)
    if name in CONTROLLERS:
        return CONTROLLERS[name].build(scenario, kinematics, effort_limits(kinematics.plant), profile)
    controller = load_factory(name)(scenario, kinematics)
    if not isinstance(controller, LeafSystem):
        raise ScenarioError(f"controller '{name}' returned {type(controller).__name__}, not a LeafSystem")
    return controller
