"""The scenario: every number of a run, in one dataclass loaded from YAML.

`Scenario` embeds Drake's own `MultibodyPlantConfig` and `SimulatorConfig` beside the configs of
the project's components, each defined beside its component and checking its own keys: the
robot and table (model/world.py), joint friction and disturbance (station/friction.py), the tip (model/world.py:
`!Pad`, `!Ball`), the contact surface (model/surfaces/: `!Table`, `!Plane`, `!Sphere`, `!Cylinder`),
the sensor, the task (task/config.py, with its path from task/paths.py and its force profile from
force_profiles.py), the controller (control/registry.py: the law's gains and one section per
controller), faults and hardware.

Files live in `scenarios/` (inside the package when it is installed from a wheel);
`load_scenario("paper")` reads `scenarios/paper.yaml`, and any other path works too. Keys missing
from a file keep the defaults, which are the paper preset (SPEC sections 1, 2 and 6); a `base:`
names a scenario whose values are the defaults. A `!Tag` picks the kind of a tagged section, and
only that kind's keys are allowed. Unknown keys, wrong types and values out of range are refused
with a one-line `ScenarioError` that names the dotted key and what is allowed. A file in the flat
form of earlier versions is read and converted, with a warning that shows the new form
(legacy.py).
"""

from __future__ import annotations

import dataclasses
import typing
import warnings
from dataclasses import field
from pathlib import Path

from pydrake.common.yaml import (
    yaml_dump,
    yaml_dump_typed,
    yaml_load_data,
    yaml_load_typed,
)
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from ..common import plugins
from ..common.checks import (
    ScenarioError,
    check_yaml,
    config,
    nonneg,
    one_of,
    positive,
    tag_as_defaults,
    vector,
)
from ..common.resources import resolve, scenario_dir
from ..control.registry import ControllerConfig
from ..model import surfaces, world
from ..model.surfaces.plane import Table
from ..model.world import Pad, RobotConfig, TableConfig
from ..station.faults import FaultsConfig
from ..station.friction import DisturbanceConfig, JointFrictionConfig
from ..station.sampling import HardwareConfig
from ..station.sensors import SensorConfig
from ..task import force_profiles, paths
from ..task.config import TaskConfig
from . import legacy

SCENARIO_DIR = scenario_dir()
"""The shipped scenarios (common/resources.py: the repository's, or the installed package's)."""


@config
class ChecksConfig:
    """What ends a run that goes wrong, with status "failed" (scorbot_drake/runs/checkpoint.py)."""

    max_force: float = 0.0
    """The largest normal force [N] allowed after the force ramp; 0: 10 x the largest lambda_d."""
    max_contact_loss: float = 0.5
    """The longest time [s] the tool may be off the surface (lambda below a tenth of lambda_d)
    after the force ramp; 0: no limit."""
    max_force_error: float = 0.0
    """The largest |lambda_err| [N] allowed after the force ramp; 0: 3 x the largest lambda_d.
    A learning law that diverges (a force error of tens of newtons) ends as failed."""
    start_tolerance: float = 0.02
    """The controller behind the wire (`control`, wire/guard.py): the largest distance [rad] of
    any joint of the arm's first sample from the task's first pose."""
    max_pull: float = 0.0
    """`control`: the largest pull [N] the measured normal force may show (a contact only pushes:
    a pull means a flipped wrench sign); 0: the larger of 2 N and 6 x sensor.force_noise_std.
    `control` also ends the run on `max_force` at any time, the touchdown included."""
    max_depth: float = 0.005
    """`control`: the largest depth [m] of point D below the surface, at the encoders' pose."""
    max_speed: float = 1.5
    """`control`: the largest joint speed, as a multiple of each joint's URDF velocity limit."""
    max_saturation: float = 0.25
    """`control`: the longest time [s] a joint's command may stay at its drive's effort limit."""

    def check(self, key: str = "checks") -> None:
        nonneg(self.max_force, f"{key}.max_force")
        nonneg(self.max_contact_loss, f"{key}.max_contact_loss")
        nonneg(self.max_force_error, f"{key}.max_force_error")
        positive(self.start_tolerance, f"{key}.start_tolerance")
        nonneg(self.max_pull, f"{key}.max_pull")
        positive(self.max_depth, f"{key}.max_depth")
        positive(self.max_speed, f"{key}.max_speed")
        positive(self.max_saturation, f"{key}.max_saturation")


@config
class Scenario:
    """Everything a run needs. Defaults are the paper preset."""

    name: str = "paper"
    """The run's name in its files and plots (default: the file's stem)."""
    base: str = ""
    """A scenario this one starts from (a name in scenarios/ or a path): its values are the
    defaults that the keys of this file override. Empty: the defaults of this module."""
    plant: MultibodyPlantConfig = field(default_factory=lambda: MultibodyPlantConfig(
        time_step=0.001, contact_model="hydroelastic", discrete_contact_approximation="lagged"))
    simulator: SimulatorConfig = field(default_factory=lambda: SimulatorConfig(
        integration_scheme="explicit_euler", max_step_size=0.001, use_error_control=False))
    gravity: list[float] = field(default_factory=lambda: [0.0, 0.0, -9.81])
    """[m/s^2], world frame."""
    robot: RobotConfig = field(default_factory=RobotConfig)
    joint_friction: JointFrictionConfig = field(default_factory=JointFrictionConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    table: TableConfig = field(default_factory=TableConfig)
    tip: typing.Union[tuple(world.TIPS)] = field(default_factory=Pad)
    """The tool's tip (model/world.py): the flat pad, or a ball whose centre is point D."""
    surface: typing.Union[tuple(surfaces.SURFACES)] = field(default_factory=Table)
    """The task's contact surface (model/surfaces/): the table's top, or a solid beside it."""
    sensor: SensorConfig = field(default_factory=SensorConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    faults: FaultsConfig = field(default_factory=FaultsConfig)
    hardware: HardwareConfig = field(default_factory=HardwareConfig)
    checks: ChecksConfig = field(default_factory=ChecksConfig)
    log_period: float = 0.0
    """Logging period [s]; 0 logs every plant step (a 10 ms log hides a 500 Hz oscillation)."""
    visualize: bool = False
    """Meshcat visualisation; off by default (runs are headless)."""

    def urdf_path(self) -> Path:
        return resolve(self.robot.urdf)


# --- kinds of one's own ------------------------------------------------------------------------


def _register(kinds: list, cls, owner, field_name: str) -> type:
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls) and hasattr(cls, "build")):
        raise ScenarioError(f"{cls!r}: allowed a config dataclass (checks.config) with a build() method")
    same = [i for i, k in enumerate(kinds) if k.__name__ == cls.__name__]
    if same:  # a kind of that name again: it takes the place of the one before
        kinds[same[0]] = cls
    else:  # before any kind it derives from, so that a dump tags it as itself, not as its base
        bases = [i for i, k in enumerate(kinds) if issubclass(cls, k)]
        kinds.insert(bases[0] if bases else len(kinds), cls)
    owner.__dataclass_fields__[field_name].type = typing.Union[tuple(kinds)]
    plugins.remember(cls)
    return cls


def register_surface(cls):
    """Makes a surface config class (check(key), build(scenario) -> a model.surfaces.base.Surface; a subclass
    of surfaces.Body to add a solid to the world) a kind of `surface:`, by its class name as the
    YAML tag. Usable as a decorator."""
    return _register(surfaces.SURFACES, cls, Scenario, "surface")


def register_path(cls):
    """Makes a path config class (build(key) -> curves.Curve, lap_period(lap_period, curve)) a kind
    of `task.path:`. Usable as a decorator."""
    return _register(paths.PATHS, cls, TaskConfig, "path")


def register_force_profile(cls):
    """Makes a force profile config class (a `ramp_time` field, build(key) ->
    force_profiles.ForceProfile) a kind of `task.force_profile:`. Usable as a decorator."""
    return _register(force_profiles.FORCE_PROFILES, cls, TaskConfig, "force_profile")


# --- checks and loading ------------------------------------------------------------------------


def validate(s: Scenario) -> Scenario:
    """Range checks that the YAML types cannot express, each component checking its own keys.
    Returns s; raises ScenarioError."""
    p = s.plant
    positive(p.time_step, "plant.time_step")
    one_of(p.contact_model, "plant.contact_model", ("hydroelastic", "hydroelastic_with_fallback", "point"))
    one_of(p.discrete_contact_approximation, "plant.discrete_contact_approximation",
           ("tamsi", "sap", "similar", "lagged"))
    positive(s.simulator.max_step_size, "simulator.max_step_size")
    vector(s.gravity, "gravity", 3)
    for key in ("robot", "joint_friction", "disturbance", "table", "tip", "surface", "sensor", "task", "faults",
                "controller", "checks"):
        getattr(s, key).check(key)
    s.hardware.check("hardware", s.plant.time_step)
    nonneg(s.log_period, "log_period")
    return s


def available_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def resolve_scenario_path(path_or_name: str | Path) -> Path:
    """A name like "paper" means scenarios/paper.yaml; anything else is a file path."""
    s = str(path_or_name)
    if "/" not in s and not s.endswith((".yaml", ".yml")):
        path = SCENARIO_DIR / f"{s}.yaml"
        if not path.is_file():
            raise ScenarioError(f"scenario '{s}' not found: known names are {available_scenarios()} "
                                f"(in {SCENARIO_DIR}), or give a path to a .yaml file")
        return path
    path = Path(s).expanduser()
    if not path.is_file():
        raise ScenarioError(f"scenario file '{path}' does not exist or is not a file")
    return path


def _typed(data: dict, defaults: Scenario, where: str) -> Scenario:
    """data (a checked mapping) over defaults, by Drake's loader."""
    notes = legacy.convert(data, defaults)
    if notes:
        warnings.warn(f"{where}: the flat form of earlier versions, read as {'; '.join(notes)}", FutureWarning,
                      stacklevel=3)
    tag_as_defaults(data, Scenario, defaults)
    check_yaml(data, Scenario, "")
    try:
        return yaml_load_typed(schema=Scenario, data=yaml_dump(data), defaults=defaults)
    except Exception as e:  # what the checks above let through
        raise ScenarioError(str(e)) from None


def load_scenario(path_or_name: str | Path = "paper", _chain: tuple = ()) -> Scenario:
    """Reads a scenario by name (scenarios/NAME.yaml) or path, on top of its `base` if it names
    one, checks it, and returns it."""
    path = resolve_scenario_path(path_or_name)
    if path.resolve() in _chain:
        raise ScenarioError(f"{path}: 'base' goes round in a circle: {' -> '.join(str(p) for p in _chain)}")
    try:
        data = yaml_load_data(path.read_text())
    except Exception as e:  # a YAML syntax error
        raise ScenarioError(f"{path}: not valid YAML: {e}") from None
    if data is None or data == {}:  # almost always a mistake: the defaults are asked for by name
        raise ScenarioError(f"{path}: the file has no keys: write `base: paper` in it to run the paper's scenario, "
                            "then the keys that differ")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: the top level must be a mapping of keys, got {type(data).__name__}")
    defaults = Scenario()
    if data.get("base"):
        try:
            defaults = load_scenario(data["base"], _chain + (path.resolve(),))
        except ScenarioError as e:
            raise ScenarioError(f"{path}: base '{data['base']}': {e}") from None
    _files_beside(data, path)
    try:
        scenario = _typed(data, defaults, str(path))
        if "name" not in data:
            scenario.name = path.stem
        return validate(scenario)
    except ScenarioError as e:
        raise ScenarioError(f"{path}: {e}") from None


FILE_KEYS = (("robot", "urdf"), ("robot", "plant_urdf"), ("controller", "adaptive", "initial_urdf"))
"""The keys that name a file: a relative path there that names a file beside the scenario file
is that file (an identified.yaml and its identified.urdf move together)."""


def _files_beside(data: dict, path: Path) -> None:
    for keys in FILE_KEYS:
        node = data
        for key in keys[:-1]:
            node = node.get(key) if isinstance(node, dict) else None
        value = node.get(keys[-1]) if isinstance(node, dict) else None
        if isinstance(value, str) and value and "://" not in value and not Path(value).expanduser().is_absolute():
            beside = path.parent / value
            if beside.is_file():
                node[keys[-1]] = str(beside.resolve())


def as_scenario(scenario) -> Scenario:
    """A scenario's name or path loaded, or a Scenario checked again (code may have changed it)."""
    return validate(scenario) if isinstance(scenario, Scenario) else load_scenario(scenario)


def with_overrides(scenario: Scenario, overrides) -> Scenario:
    """The scenario with KEY=VALUE overrides applied (`task.path.radius=0.04`, `controller.K_D=[10,
    10, 10, 10, 10]`, `surface=!Sphere {radius: 0.09}`): each VALUE is YAML, read and checked as the
    same key in a file over the scenario would be. Of a key given twice the later wins, with a
    warning that says so."""
    data, given = {}, {}
    for text in overrides or ():
        key, sep, value = str(text).partition("=")
        if not sep or not key.strip():
            raise ScenarioError(f"--set '{text}': write KEY=VALUE, e.g. task.lap_period=12 or controller.K_F=2")
        if key.strip() in given:
            warnings.warn(f"--set {key.strip()} is given twice ({given[key.strip()]!r}, then {value!r}): the later "
                          "wins", stacklevel=2)
        given[key.strip()] = value
        *sections, name = key.strip().split(".")
        node = data
        for part in sections:
            node = node.setdefault(part, {})
        try:
            node[name] = yaml_load_data(f"v: {value}")["v"]
        except Exception as e:
            raise ScenarioError(f"--set '{text}': the value is not valid YAML: {e}") from None
    if not data:
        return scenario
    try:
        return validate(_typed(data, scenario, "--set"))
    except ScenarioError as e:
        raise ScenarioError(f"--set: {e}") from None


def former_key(key: str, scenario: Scenario) -> str | None:
    """The key of this version for a flat key of earlier versions (`task.radius` ->
    `task.path.radius` on a circle), or None (legacy.py, read until 0.3.0)."""
    return legacy.new_key(key, scenario)


def scenario_data(s: Scenario) -> dict:
    """The scenario as plain data (every field, every tagged section's kind under `_tag`)."""
    data = yaml_load_data(yaml_dump_typed(s))
    tag_as_defaults(data, Scenario, s)  # Drake leaves the first kind of a union untagged
    return data


def dump_scenario(s: Scenario) -> str:
    """The scenario as YAML text (every field, every tagged section with its tag), e.g. to hand
    it to another process."""
    return yaml_dump(scenario_data(s))


def scenario_from_text(text: str) -> Scenario:
    """A scenario from YAML text (as `dump_scenario` writes it), checked like `load_scenario`'s."""
    data = yaml_load_data(text)
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario text: the top level must be a mapping of keys, got {type(data).__name__}")
    try:
        return validate(_typed(data, Scenario(), "scenario text"))
    except ScenarioError as e:
        raise ScenarioError(f"scenario text: {e}") from None
