"""The controllers by name, and the one place a new one is added.

Every controller is the hybrid law (P-17) around its own compensator f_hat (hybrid.py): an entry
gives the compensator of a scenario, and `make_controller` builds the one HybridForceController
around it. An entry also says which section of `controller:` configures it, whether its random
parts are stepped per seed by `compare --seeds`, its colour and its place in the plots, the
studies that run it by default, and a line for the docs and the command line; the CLI, compare,
sweep, the plots and README's list read it. The force-aware sections share ForceAwareConfig,
each with its own default and bound (FORCE_AWARE).

A built-in controller is its module plus one `Entry` in `BUILTIN` below (its config section then
joins `ControllerConfig` by itself). A controller of one's own is registered at run time:

    register_controller("gravity", compensator=lambda scenario, kinematics: MyCompensator(...))

or named on the command line as FILE.py:FUNCTION / MODULE:FUNCTION, FUNCTION(scenario,
kinematics) returning the LeafSystem (ports `plant_state`, `sensor_reading`, `reference` in,
`actuation` out; most simply a HybridForceController around one's own Compensator).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..common import plugins
from ..common.arm import NUM_JOINTS
from ..common.checks import (
    ScenarioError,
    config,
    learning_gain,
    nonneg,
    one_of,
    positive,
    vector,
)
from ..model.kinematics import ConstraintKinematics
from .adaptive import AdaptiveCompensator, AdaptiveConfig, Regressor
from .compensator import NoCompensator
from .compensators import (
    RBFCompensator,
    RBFConfig,
    TwoLayerCompensator,
    TwoLayerConfig,
    reference_ranges,
)
from .hybrid import HybridForceController
from .mode_switch import FreeSpaceConfig
from .neural import NeuralCompensator, NeuralConfig, NeuralForceCompensator


def effort_limits(plant) -> np.ndarray:
    return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


@dataclass(frozen=True)
class Entry:
    """One controller: the hybrid law (P-17) around compensator(scenario, kinematics), or for one
    not built around it, build(scenario, kinematics, effort_limits, profile) -> LeafSystem."""

    name: str
    compensator: Callable | None = None
    """compensator(scenario, kinematics) -> its Compensator (hybrid.py builds the law around it)."""
    summary: str = ""
    section: str | None = None
    """Its section of `controller:` (e.g. "neural" for controller.neural), or None."""
    config: type | None = None
    """The section's config class (it checks itself: check(key))."""
    seed_section: str | None = None
    """The section whose `seed` `compare --seeds N` steps (None: no random parts)."""
    color: str | None = None
    build: Callable | None = None
    """build(scenario, kinematics, effort_limits, profile) -> LeafSystem, in place of compensator."""
    default_in: tuple[str, ...] = ()
    """The studies that run it when none are named: "simulate", "compare", "sweep"."""
    plot_zorder: float = 2.5
    """Its lines' place in the comparison overlay, the higher on top (the paper's controller)."""
    plot_alpha: float | None = None
    """Its lines' opacity there (None: a controller's first run opaque, further seeds faded)."""

    def make(self, scenario, kinematics, profile: bool = False, phased: bool = False):
        """The controller for scenario; phased: the station wires the `mode` input (mode_switch.py)."""
        limits = effort_limits(kinematics.plant)
        if self.build is not None:
            return self.build(scenario, kinematics, limits, profile)
        return HybridForceController(kinematics, scenario.controller, self.compensator(scenario, kinematics), limits,
                                     profile, phased)


def _adaptive(s, k, k_lambda: float = 0.0) -> AdaptiveCompensator:
    """The model-based compensator: a_true from the controller's own arm plant (the plant's URDF)
    and the scenario's joint_friction.viscous; a_hat(0) from controller.adaptive.initial_urdf's
    arm where it is set."""
    initial = None
    if s.controller.adaptive.initial_urdf:
        from pydrake.multibody.plant import MultibodyPlant

        from ..common.resources import resolve
        from ..model.inertial import link_parameters
        from ..model.world import add_arm

        plant = MultibodyPlant(0.0)
        add_arm(plant, s, str(resolve(s.controller.adaptive.initial_urdf)))
        plant.Finalize()
        initial = np.concatenate([link_parameters(plant), np.asarray(s.joint_friction.viscous, float)])
    return AdaptiveCompensator(Regressor(k.plant), s.controller.adaptive, s.joint_friction.viscous, k_lambda,
                               initial)


@config
class ForceAwareConfig:
    """A learning compensator adapted by the force-aware r = L s - k_lambda J_h^T lambda_err in
    place of L s (ControlSignals.learning_signal; ours): the section of neural_force (the paper's
    networks, controller.neural), rbf_force (controller.rbf), two_layer_force (controller.two_layer,
    its e-modification on ||r|| too) and adaptive_force (controller.adaptive, a_hat_dot = Gamma Y^T r)."""

    k_lambda: float = 0.0
    """The force error's weight in the learning [(rad/s) / (N m)]; 0 is the compensator's own law.
    Each section has its own default and its own largest value found stable, above which a warning
    (registry.FORCE_AWARE; the ranges measured: docs/neural.md, docs/compensators.md, docs/adaptive.md)."""

    def check(self, key: str) -> None:
        """key: controller.SECTION, whose bound (FORCE_AWARE[SECTION]) the warning reads."""
        bound = FORCE_AWARE[key.rpartition(".")[2]]
        learning_gain(self.k_lambda, f"{key}.k_lambda", bound.stable_k_lambda, bound.measured)


@dataclass(frozen=True)
class ForceAware:
    """A force-aware section's k_lambda: its default, the largest value found stable on the paper
    preset (benchmarks/force_aware.py; above it a warning) and the page giving the range measured."""

    k_lambda: float
    stable_k_lambda: float
    measured: str


FORCE_AWARE = {
    "neural_force": ForceAware(5.0, 7.0, "docs/neural.md"),
    "rbf_force": ForceAware(0.1, 0.8, "docs/compensators.md"),
    "two_layer_force": ForceAware(0.3, 2.0, "docs/compensators.md"),
    "adaptive_force": ForceAware(0.1, 0.3, "docs/adaptive.md"),
}
"""The sections of ForceAwareConfig, by name."""


BUILTIN = [
    Entry("neural", lambda s, k: NeuralCompensator(s.controller.neural),
          "the paper's: per-joint neural networks adapted by (P-23)", "neural", NeuralConfig, "neural", "tab:blue",
          default_in=("simulate", "compare", "sweep"), plot_zorder=3),
    Entry("adaptive", _adaptive,
          "model-based: f_hat = Y a_hat, a_hat_dot = Gamma Y^T L s (SPEC section 5)", "adaptive", AdaptiveConfig,
          None, "tab:orange", default_in=("compare", "sweep"), plot_zorder=2),
    Entry("pd", lambda s, k: NoCompensator(), "the baseline: f_hat = 0 (hybrid PD with force feedback)",
          color="tab:green", default_in=("compare",), plot_zorder=1, plot_alpha=0.5),
    Entry("neural_force", lambda s, k: NeuralForceCompensator(s.controller.neural, s.controller.neural_force.k_lambda),
          "the paper's networks adapted by r = L s - k_lambda J_h^T lambda_err (ours)", "neural_force",
          ForceAwareConfig, "neural", "tab:red", plot_zorder=2.8),
    Entry("rbf", lambda s, k: RBFCompensator(s.controller.rbf, *reference_ranges(s, k)),
          "Gaussian RBF networks per joint over the reference's range, adapted by (P-23)", "rbf", RBFConfig, None,
          "tab:purple"),
    Entry("two_layer", lambda s, k: TwoLayerCompensator(s.controller.two_layer, s.controller.two_layer.seed),
          "one two-layer network, both layers tuned (Lewis, Yesildirek and Liu 1996)", "two_layer", TwoLayerConfig,
          "two_layer", "tab:brown"),
    # The force-aware learning signal r = L s - k_lambda J_h^T lambda_err for the other learning
    # compensators (neural_force above is the paper's networks'): each its own section with k_lambda.
    Entry("rbf_force", lambda s, k: RBFCompensator(s.controller.rbf, *reference_ranges(s, k),
                                                   s.controller.rbf_force.k_lambda),
          "the rbf networks adapted by r = L s - k_lambda J_h^T lambda_err (ours)", "rbf_force", ForceAwareConfig,
          None, "tab:pink"),
    Entry("two_layer_force", lambda s, k: TwoLayerCompensator(s.controller.two_layer, s.controller.two_layer.seed,
                                                              s.controller.two_layer_force.k_lambda),
          "the two-layer network tuned with r = L s - k_lambda J_h^T lambda_err (ours)", "two_layer_force",
          ForceAwareConfig, "two_layer", "tab:olive"),
    Entry("adaptive_force", lambda s, k: _adaptive(s, k, s.controller.adaptive_force.k_lambda),
          "model-based, a_hat_dot = Gamma Y^T (L s - k_lambda J_h^T lambda_err) (ours)", "adaptive_force",
          ForceAwareConfig, None, "tab:cyan"),
]
CONTROLLERS: dict[str, Entry] = {e.name: e for e in BUILTIN}
SPARE_COLORS = ["tab:gray", "black", "gold", "navy", "teal", "crimson", "darkgreen", "slateblue"]
"""Plot colours for controllers with none of their own, none of them a built-in's."""


def controller_names() -> tuple[str, ...]:
    return tuple(CONTROLLERS)


def default_controllers(study: str) -> tuple[str, ...]:
    """The controllers a study runs when none are named ("simulate", "compare", "sweep"), in
    the registry's order."""
    return tuple(e.name for e in CONTROLLERS.values() if study in e.default_in)


def register_controller(name: str, build: Callable | None = None, *, compensator: Callable | None = None,
                        summary: str = "", color: str | None = None, seed_section: str | None = None) -> Entry:
    """Adds a controller by name: `build(scenario, kinematics, effort_limits, profile)` returning
    a LeafSystem, or `compensator(scenario, kinematics)` returning a Compensator that the hybrid
    law (P-17) is built around. Registering a name again replaces it."""
    if not (isinstance(name, str) and name.isidentifier()):
        raise ScenarioError(f"controller name {name!r}: allowed a Python identifier")
    if (build is None) == (compensator is None):
        raise ScenarioError(f"controller '{name}': give build= or compensator=, one of them")
    used = {e.color for e in CONTROLLERS.values()}
    color = color or next((c for c in SPARE_COLORS if c not in used), "black")
    entry = Entry(name, compensator, summary, None, None, seed_section, color, build)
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
    """The joint-space law off the surface, in the approach and the lift-off (task/schedule.py)."""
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


def _section_default(section: str, cls: type) -> Callable:
    """What builds a section's default: its class, with a force-aware section's own k_lambda."""
    if section in FORCE_AWARE:
        return functools.partial(cls, k_lambda=FORCE_AWARE[section].k_lambda)
    return cls


ControllerConfig = dataclasses.make_dataclass(
    "ControllerConfig", [(name, cls, field(default_factory=_section_default(name, cls)))
                         for name, cls in SECTIONS.items()],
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
    """A ScenarioError in one line unless name is a controller: a built-in one, or one's own
    whose file or module imports and has the function (imported here, once, before any work)."""
    if not is_controller_spec(name):
        raise ScenarioError(f"unknown controller '{name}': choose one of {', '.join(CONTROLLERS)}, "
                            "or FILE.py:FUNCTION / MODULE:FUNCTION for one's own")
    if isinstance(name, str) and name not in CONTROLLERS:
        load_factory(name)


def load_factory(spec: str):
    """FUNCTION of "FILE.py:FUNCTION" or "MODULE:FUNCTION"; a file that does not import is one
    line naming the file, the line and the error."""
    where, func = spec.split(":")
    if where.endswith(".py"):
        path = Path(where)
        if not path.is_file():
            raise ScenarioError(f"controller '{spec}': no file '{path}'")
        try:
            module = plugins.load_file(path)
        except SyntaxError as e:
            raise ScenarioError(f"controller '{spec}': {path}, line {e.lineno}: {type(e).__name__}: {e.msg}") from None
        except Exception as e:  # what the file raised as it ran: an import, a name, ...
            lines = [f.lineno for f in traceback.extract_tb(e.__traceback__) if Path(f.filename) == path.resolve()]
            at = f", line {lines[-1]}" if lines else ""
            raise ScenarioError(f"controller '{spec}': {path}{at} does not import: {type(e).__name__}: {e}") from None
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as e:
            raise ScenarioError(f"controller '{spec}': cannot import '{where}': {e}") from None
    factory = getattr(module, func, None)
    if not callable(factory):
        raise ScenarioError(f"controller '{spec}': '{where}' has no function '{func}'")
    return factory


def make_controller(scenario, name: str = "neural", kinematics=None, profile: bool = False, phased: bool = False):
    """The named controller for scenario, with its own plant and kinematics; profile=True times
    a built-in controller's callbacks into its `stats` (profiling.CallStats); phased=True: the
    hybrid law reads its `mode` input, which the station wires in a phased task (mode_switch.py)."""
    check_controller_spec(name)
    kinematics = kinematics or ConstraintKinematics.from_scenario(scenario)
    if name in CONTROLLERS:
        return CONTROLLERS[name].make(scenario, kinematics, profile, phased)
    controller = load_factory(name)(scenario, kinematics)
    if not isinstance(controller, LeafSystem):
        raise ScenarioError(f"controller '{name}' returned {type(controller).__name__}, not a LeafSystem")
    return controller
