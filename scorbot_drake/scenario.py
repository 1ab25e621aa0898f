"""The scenario: every number of a run, in one dataclass loaded from YAML.

`Scenario` embeds Drake's own `MultibodyPlantConfig` and `SimulatorConfig` beside the project's
sections (robot, joint friction, disturbance, table, tip, sensor, task). Files live in
`scenarios/` (inside the package when it is installed from a wheel: scorbot_drake/resources.py);
`load_scenario("paper")` reads `scenarios/paper.yaml`, and any other path works too.
Keys missing from a file keep the defaults below, which are the paper preset (SPEC sections 1, 2
and 6). Unknown keys, wrong types and values out of range are refused with a `ScenarioError` that
names the key (as a dotted path) and what is allowed.
"""


import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_data, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from .arm import NUM_JOINTS  # noqa: F401  (read from here too)
from .checks import ScenarioError, finite as _finite, nonneg as _nonneg, positive as _positive, require as _require
from .checks import vector as _vector
from .faults import FaultsConfig
from .friction import DisturbanceConfig, JointFrictionConfig, Sinusoid  # noqa: F401
from .hardware import HardwareConfig
from .resources import MODEL_URL, data_root, model_dir, resolve, scenario_dir
from .sensors import SensorConfig
from .world import RobotConfig, TableConfig

REPO_ROOT = data_root()
"""The folder holding models/ and scenarios/ (the repository, or the installed package)."""
SCENARIO_DIR = scenario_dir()
MODEL_DIR = model_dir()

@dataclass
class SurfaceConfig:
    """The task's contact surface (scorbot_drake/surfaces.py): the table's top by default, or a
    compliant hydroelastic plane, sphere or cylinder added to the world beside the table."""

    kind: str = "table"
    """"table" (the table's top plane; the other keys are unused), "plane", "sphere", "cylinder"."""
    point: list[float] = field(default_factory=lambda: [0.35, 0.0, 0.0])
    """plane: a point on it, the origin of its (u, v); sphere: the centre; cylinder: a point on
    the axis, the origin of u [m]."""
    normal: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    """plane: the outward normal (need not be unit)."""
    axis_u: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """plane: the direction of u, projected on the plane (zeros: world x, or y for a plane
    normal to x)."""
    axis: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    """cylinder: the axis direction."""
    radius: float = 0.1
    """sphere, cylinder [m]."""
    length: float = 0.4
    """cylinder: the body's length along its axis [m]."""
    size: list[float] = field(default_factory=lambda: [0.3, 0.3])
    """plane: the body's extent along u and v [m] ..."""
    center_uv: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """... centred at this (u, v) [m] ..."""
    thickness: float = 0.05
    """... and its thickness below the plane [m]."""
    hydroelastic_modulus: float = 1.0e7
    """E [Pa] of the compliant body."""
    resolution_hint: float = 0.005
    """[m], the tetrahedral mesh's edge length for a sphere or cylinder (a box needs none)."""
    mu: float = 0.2
    """Coulomb friction of the body, static and dynamic; the tip takes the same (the pair has mu)."""
    hunt_crossley_dissipation: float = 10.0
    """[s/m]"""
    relaxation_time: float = 0.0
    """[s], SAP only."""


@dataclass
class TipConfig:
    """The tool's tip: the rigid hydroelastic flat pad of the URDF, or a ball."""

    hunt_crossley_dissipation: float = 10.0
    """[s/m]"""
    relaxation_time: float = 0.0
    """[s], SAP only."""
    shape: str = "pad"
    """"pad" (the URDF's 20 x 20 mm flat pad, point D its face's centre: for a tool held normal
    to the surface) or "ball" (a sphere of `radius` in place of the pad, its lowest point where
    the pad's face was and point D its centre: for a tool held at a fixed pitch)."""
    radius: float = 0.01
    """The ball's radius [m]."""
    compliant: bool = False
    """The ball compliant hydroelastic (of hydroelastic_modulus) instead of rigid."""
    hydroelastic_modulus: float = 1.0e7
    """E [Pa] of a compliant ball."""
    resolution_hint: float = 0.002
    """[m], the ball's mesh resolution."""


@dataclass
class TaskConfig:
    """The reference task: a closed path in the surface's (u, v) coordinates (SPEC section 6's
    circle on the table by default), the tool's orientation, the roll and a force profile.

    Every path is a curve c(psi) traversed by the phase psi(t), psi_dot = omega sigma(t) with the
    quintic speed ramps of SPEC section 6, psi from 0 to 2 pi laps (scorbot_drake/paths.py)."""

    path: str = "circle"
    """"circle" (center_xy, radius), "figure_eight" (center_xy, amplitude: a 1:2 Lissajous),
    "oscillation" (back and forth: center_xy, direction, amplitude[0]) or "polyline"
    (waypoints, blend_radius, speed: a closed polygon with rounded corners at constant speed)."""
    center_xy: list[float] = field(default_factory=lambda: [0.35, 0.0])
    """The path's centre in the surface's (u, v) [m] (x, y on the table)."""
    radius: float = 0.05
    """circle [m]."""
    amplitude: list[float] = field(default_factory=lambda: [0.04, 0.03])
    """figure_eight: (A_u, A_v) [m]; oscillation: amplitude[0] [m]."""
    direction: list[float] = field(default_factory=lambda: [1.0, 0.0])
    """oscillation: the direction in (u, v)."""
    waypoints: list[list[float]] = field(default_factory=list)
    """polyline: the corners (u, v) [m], at least 3; the path closes back to the first."""
    blend_radius: float = 0.01
    """polyline: the size of each corner's rounding [m] (scorbot_drake/paths.py)."""
    speed: float = 0.0
    """polyline: the path speed [m/s] after the ramp; sets lap_period = length / speed (0: keep
    lap_period)."""
    laps: float = 2.0
    lap_period: float = 10.0
    """2 pi / omega [s]: the time of one lap at full path speed."""
    ramp_time: float = 1.0
    """Rise (and fall) time of the quintic path-speed profile [s]."""
    tool: str = "normal"
    """The tool's axis: "normal" to the surface (in the arm's pitch plane; the flat pad), or
    "fixed_pitch" at tool_pitch (a ball tip)."""
    tool_pitch: float = -90.0
    """fixed_pitch: q2 + q3 + q4 in degrees (-90 points the tool straight down)."""
    pitch_plane_tolerance: float = 2.0
    """tool "normal": the largest angle [deg] by which the surface normal may leave the arm's
    pitch plane (the vertical plane through the base axis and the tip) before the task is refused."""
    roll_amplitude: float = 0.5
    """q5d = roll_offset + roll_amplitude sin(roll_cycles psi) [rad]."""
    roll_offset: float = 0.0
    """[rad]"""
    roll_cycles: float = 1.0
    """Roll cycles per lap."""
    force_profile: str = "ramp_hold"
    """"ramp_hold" (force after a quintic ramp over force_ramp_time), "steps" (force_levels at
    force_times, each reached by a quintic ramp over force_ramp_time) or "sinusoid" (force as the
    mean, plus force_amplitude sin(2 pi force_frequency t), all ramped in over force_ramp_time)."""
    force: float = 10.0
    """Desired normal force lambda_d after its ramp [N] (the mean of a sinusoid)."""
    force_ramp_time: float = 1.0
    """[s]"""
    force_levels: list[float] = field(default_factory=list)
    """steps: the levels [N]."""
    force_times: list[float] = field(default_factory=list)
    """steps: when each level's ramp starts [s]; the first is 0."""
    force_amplitude: float = 0.0
    """sinusoid [N], below force."""
    force_frequency: float = 0.5
    """sinusoid [Hz]."""


@dataclass
class NeuralConfig:
    """The per-joint networks f_hat_j = W_j^T sigma(D_j^T x_j) (P-18, P-19)."""

    inputs: str = "paper"
    """Input selection: "paper" (11, 10, 10, 12, 4 inputs with the constant 1; see
    scorbot_drake/neural.py for the reasoning) or "full" (each network takes all of x and 1)."""
    hidden: list[int] = field(default_factory=lambda: [15, 15, 15, 15, 9])
    """Hidden neurons per joint network."""
    seed: int = 0
    """Seed of the fixed random input weights D_j, uniform in [-1, 1]."""
    F_W: float = 4.0
    """Adaptation gain, F_W = F_W I (P-23). 0 switches adaptation off."""
    k_W: float = 0.1
    """The sigma-modification gain k_W of (P-23)."""


@dataclass
class NeuralForceConfig:
    """The neural_force controller: the paper's networks (controller.neural) adapted by
    r = L s - k_lambda J_h^T lambda_err instead of L s (scorbot_drake/neural.py)."""

    k_lambda: float = 5.0
    """The force error's weight in the adaptation [(rad/s) / (N m)]; 0 is the paper's law."""


@dataclass
class RBFConfig:
    """The rbf controller (scorbot_drake/compensators.py): one Gaussian radial-basis network per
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


@dataclass
class TwoLayerConfig:
    """The two_layer controller (scorbot_drake/compensators.py): one network for all joints,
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


@dataclass
class AdaptiveConfig:
    """The model-based comparison: f_hat = Y(q, qdot, qr_dot, qr_ddot) a_hat (SPEC section 5)."""

    Gamma: float = 1.0
    """Adaptation gain, Gamma = Gamma I: a_hat_dot = Gamma Y^T L s. 0 switches adaptation off."""
    initial_fraction: float = 0.5
    """a_hat(0) = initial_fraction times the true parameters."""


@dataclass
class ControllerConfig:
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
    while it is (a lost contact would otherwise wind it up); 0 is no clamp."""
    saturate: bool = True
    """Clamp u at the actuators' effort limits (the URDF's), and report it."""
    sensor_fault: str = "stop"
    """What the controller does when lambda or F_E is not finite: "stop" (an error naming the
    port and the time) or "hold" (hold the last finite reading, freeze the adaptation and the
    force integral until the sensor is back, and flag it on the `sensor_fault` output)."""
    neural: NeuralConfig = field(default_factory=NeuralConfig)
    neural_force: NeuralForceConfig = field(default_factory=NeuralForceConfig)
    adaptive: AdaptiveConfig = field(default_factory=AdaptiveConfig)
    rbf: RBFConfig = field(default_factory=RBFConfig)
    two_layer: TwoLayerConfig = field(default_factory=TwoLayerConfig)


@dataclass
class ChecksConfig:
    """What ends a run that goes wrong, with status "failed" (scorbot_drake/checkpoint.py)."""

    max_force: float = 0.0
    """The largest normal force [N] allowed after the force ramp; 0: 10 x the largest lambda_d."""
    max_contact_loss: float = 0.5
    """The longest time [s] the tool may be off the surface (lambda below a tenth of lambda_d)
    after the force ramp; 0: no limit."""


@dataclass
class Scenario:
    """Everything a run needs. Defaults are the paper preset."""

    name: str = "paper"
    base: str = ""
    """A scenario this one starts from (a name in scenarios/ or a path): its values are the
    defaults that the keys of this file override. Empty: the defaults of this module."""
    plant: MultibodyPlantConfig = field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=0.001,
            contact_model="hydroelastic",
            discrete_contact_approximation="lagged",
        )
    )
    simulator: SimulatorConfig = field(
        default_factory=lambda: SimulatorConfig(
            integration_scheme="explicit_euler", max_step_size=0.001, use_error_control=False
        )
    )
    gravity: list[float] = field(default_factory=lambda: [0.0, 0.0, -9.81])
    robot: RobotConfig = field(default_factory=RobotConfig)
    joint_friction: JointFrictionConfig = field(default_factory=JointFrictionConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    table: TableConfig = field(default_factory=TableConfig)
    tip: TipConfig = field(default_factory=TipConfig)
    surface: SurfaceConfig = field(default_factory=SurfaceConfig)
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


def available_scenarios() -> list[str]:
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def resolve_scenario_path(path_or_name: str | Path) -> Path:
    """A name like "paper" means scenarios/paper.yaml; anything else is a file path."""
    s = str(path_or_name)
    if "/" not in s and not s.endswith((".yaml", ".yml")):
        path = SCENARIO_DIR / f"{s}.yaml"
        if not path.is_file():
            raise ScenarioError(
                f"scenario '{s}' not found: known names are {available_scenarios()} "
                f"(in {SCENARIO_DIR}), or give a path to a .yaml file"
            )
        return path
    path = Path(s).expanduser()
    if not path.is_file():
        raise ScenarioError(f"scenario file '{path}' does not exist or is not a file")
    return path


def _is_dataclass_type(t) -> bool:
    """A Python dataclass, or one of Drake's bound config structs (they carry __fields__)."""
    return isinstance(t, type) and (dataclasses.is_dataclass(t) or hasattr(t, "__fields__"))


def _schema_fields(schema) -> dict:
    if dataclasses.is_dataclass(schema):
        return typing.get_type_hints(schema)
    return {f.name: f.type for f in schema.__fields__}


_TYPE_NAMES = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}


def _check_type(value, t, path: str) -> None:
    """Refuse a value of the wrong type, naming the dotted key and the type allowed (the YAML
    loader's own message names neither)."""
    def refuse(allowed):
        raise ScenarioError(f"{path} = {value!r} is of the wrong type: allowed {allowed}")

    if _is_dataclass_type(t):
        if not isinstance(value, dict):
            refuse(f"a mapping of the keys of {t.__name__}")
        _check_keys(value, t, path)
    elif typing.get_origin(t) is list:
        if not isinstance(value, list):
            refuse("a list")
        (item,) = typing.get_args(t)
        for i, v in enumerate(value):
            _check_type(v, item, f"{path}[{i}]")
    elif t is float and (isinstance(value, bool) or not isinstance(value, (int, float))):
        refuse("a number")
    elif t is int and (isinstance(value, bool) or not isinstance(value, int)):
        refuse("an integer")
    elif t in (bool, str) and not isinstance(value, t):
        refuse(_TYPE_NAMES[t])


def _check_keys(data, schema, where: str) -> None:
    """Refuse keys unknown to the schema and values of the wrong type, naming the dotted path and
    what is allowed."""
    if not isinstance(data, dict):
        return
    hints = _schema_fields(schema)
    names = list(hints)
    for key, value in data.items():
        if str(key).startswith("_"):  # "_tag" of a !Tag, or a private anchor
            continue
        path = f"{where}.{key}" if where else str(key)
        if key not in names:
            raise ScenarioError(f"unknown key '{path}': allowed keys here are {names}")
        _check_type(value, hints[key], path)












SURFACE_KINDS = ("table", "plane", "sphere", "cylinder")
TIP_SHAPES = ("pad", "ball")
PATHS = ("circle", "figure_eight", "oscillation", "polyline")
TOOL_MODES = ("normal", "fixed_pitch")
FORCE_PROFILES = ("ramp_hold", "steps", "sinusoid")


def _nonzero_vector(value, key):
    _vector(value, key, 3)
    _require(math.hypot(*value) > 1e-9, key, "a non-zero 3-vector", value)


def _validate_surface(s: Scenario) -> None:
    f = s.surface
    _require(f.kind in SURFACE_KINDS, "surface.kind", f"one of {SURFACE_KINDS}", f.kind)
    _vector(f.point, "surface.point", 3)
    _nonzero_vector(f.normal, "surface.normal")
    _vector(f.axis_u, "surface.axis_u", 3)
    _nonzero_vector(f.axis, "surface.axis")
    _positive(f.radius, "surface.radius")
    _positive(f.length, "surface.length")
    _vector(f.size, "surface.size", 2, _positive)
    _vector(f.center_uv, "surface.center_uv", 2)
    _positive(f.thickness, "surface.thickness")
    _positive(f.hydroelastic_modulus, "surface.hydroelastic_modulus")
    _positive(f.resolution_hint, "surface.resolution_hint")
    _require(_finite(f.mu) and 0 <= f.mu <= 2, "surface.mu", "0 <= mu <= 2", f.mu)
    _nonneg(f.hunt_crossley_dissipation, "surface.hunt_crossley_dissipation")
    _nonneg(f.relaxation_time, "surface.relaxation_time")
    t = s.tip
    _require(t.shape in TIP_SHAPES, "tip.shape", f"one of {TIP_SHAPES}", t.shape)
    _require(_finite(t.radius) and 0.001 <= t.radius <= 0.05, "tip.radius", "0.001 to 0.05 m", t.radius)
    _positive(t.hydroelastic_modulus, "tip.hydroelastic_modulus")
    _positive(t.resolution_hint, "tip.resolution_hint")


def _validate_task(k: TaskConfig) -> None:
    _require(k.path in PATHS, "task.path", f"one of {PATHS}", k.path)
    _vector(k.center_xy, "task.center_xy", 2)
    _positive(k.radius, "task.radius")
    _vector(k.amplitude, "task.amplitude", 2)
    _vector(k.direction, "task.direction", 2)
    for i, w in enumerate(k.waypoints):
        _vector(w, f"task.waypoints[{i}]", 2)
    if k.path == "polyline":
        _require(len(k.waypoints) >= 3, "task.waypoints", "at least 3 points (u, v) for path 'polyline'", k.waypoints)
    if k.path == "oscillation":
        _require(math.hypot(*k.direction) > 1e-9, "task.direction", "a non-zero (u, v) direction", k.direction)
        _require(k.amplitude[0] > 0, "task.amplitude[0]", "> 0 for path 'oscillation'", k.amplitude[0])
    _positive(k.blend_radius, "task.blend_radius")
    _nonneg(k.speed, "task.speed")
    _positive(k.laps, "task.laps")
    _positive(k.lap_period, "task.lap_period")
    _positive(k.ramp_time, "task.ramp_time")
    _require(k.tool in TOOL_MODES, "task.tool", f"one of {TOOL_MODES}", k.tool)
    _require(_finite(k.tool_pitch) and -180 <= k.tool_pitch <= 180, "task.tool_pitch", "-180 to 180 deg", k.tool_pitch)
    _require(_finite(k.pitch_plane_tolerance) and 0 <= k.pitch_plane_tolerance <= 45, "task.pitch_plane_tolerance",
             "0 to 45 deg", k.pitch_plane_tolerance)
    _require(_finite(k.roll_amplitude), "task.roll_amplitude", "a finite number", k.roll_amplitude)
    _require(_finite(k.roll_offset), "task.roll_offset", "a finite number", k.roll_offset)
    _require(_finite(k.roll_cycles), "task.roll_cycles", "a finite number", k.roll_cycles)
    _require(k.force_profile in FORCE_PROFILES, "task.force_profile", f"one of {FORCE_PROFILES}", k.force_profile)
    _positive(k.force, "task.force")
    _positive(k.force_ramp_time, "task.force_ramp_time")
    for i, v in enumerate(k.force_levels):
        _nonneg(v, f"task.force_levels[{i}]")
    for i, v in enumerate(k.force_times):
        _nonneg(v, f"task.force_times[{i}]")
    if k.force_profile == "steps":
        _require(len(k.force_levels) >= 1 and len(k.force_levels) == len(k.force_times), "task.force_levels",
                 f"as many levels as task.force_times ({len(k.force_times)}), at least 1", k.force_levels)
    _nonneg(k.force_amplitude, "task.force_amplitude")
    if k.force_profile == "sinusoid":
        _require(k.force_amplitude < k.force, "task.force_amplitude", f"below task.force = {k.force} N (the tool "
                 "would lift off)", k.force_amplitude)
    _positive(k.force_frequency, "task.force_frequency")
    _check_path_and_force(k)


def _check_path_and_force(k: TaskConfig) -> None:
    """Builds the task's path and force profile (scorbot_drake/paths.py, plain geometry) so that
    what they refuse is named by its keys before anything runs."""
    from .reference import make_curve, make_force_profile  # reference imports this module

    make_curve(k)
    make_force_profile(k)


def validate(s: Scenario) -> Scenario:
    """Range checks that the YAML types cannot express. Returns s; raises ScenarioError."""
    p = s.plant
    _positive(p.time_step, "plant.time_step")
    allowed_models = ("hydroelastic", "hydroelastic_with_fallback", "point")
    _require(p.contact_model in allowed_models, "plant.contact_model", f"one of {allowed_models}", p.contact_model)
    allowed_approx = ("tamsi", "sap", "similar", "lagged")
    _require(
        p.discrete_contact_approximation in allowed_approx,
        "plant.discrete_contact_approximation",
        f"one of {allowed_approx}",
        p.discrete_contact_approximation,
    )
    _positive(s.simulator.max_step_size, "simulator.max_step_size")
    _vector(s.gravity, "gravity", 3)
    s.robot.check("robot")
    s.joint_friction.check("joint_friction")
    s.disturbance.check("disturbance")
    s.table.check("table")
    _nonneg(s.tip.hunt_crossley_dissipation, "tip.hunt_crossley_dissipation")
    _nonneg(s.tip.relaxation_time, "tip.relaxation_time")
    s.sensor.check("sensor")
    s.hardware.check("hardware", s.plant.time_step)
    s.faults.check("faults")
    _validate_surface(s)
    _validate_task(s.task)
    c = s.controller
    _vector(c.Lambda, "controller.Lambda", 4, _positive)
    _vector(c.K_D, "controller.K_D", NUM_JOINTS, _positive)
    _nonneg(c.K_F, "controller.K_F")
    _nonneg(c.K_I, "controller.K_I")
    _nonneg(c.K_I_limit, "controller.K_I_limit")
    _require(c.sensor_fault in ("stop", "hold"), "controller.sensor_fault", "'stop' or 'hold'", c.sensor_fault)
    n = c.neural
    allowed_inputs = ("paper", "full")
    _require(n.inputs in allowed_inputs, "controller.neural.inputs", f"one of {allowed_inputs}", n.inputs)
    _require(len(n.hidden) == NUM_JOINTS, "controller.neural.hidden", f"a list of {NUM_JOINTS} integers", n.hidden)
    for i, h in enumerate(n.hidden):
        _require(isinstance(h, int) and h >= 1, f"controller.neural.hidden[{i}]", "an integer >= 1", h)
    _nonneg(n.F_W, "controller.neural.F_W")
    _nonneg(n.k_W, "controller.neural.k_W")
    _nonneg(c.adaptive.Gamma, "controller.adaptive.Gamma")
    _nonneg(c.neural_force.k_lambda, "controller.neural_force.k_lambda")
    r = c.rbf
    _require(len(r.centres) == NUM_JOINTS, "controller.rbf.centres", f"a list of {NUM_JOINTS} integers", r.centres)
    for i, h in enumerate(r.centres):
        _require(isinstance(h, int) and 1 <= h <= 1000, f"controller.rbf.centres[{i}]", "an integer 1 to 1000", h)
    _positive(r.width_scale, "controller.rbf.width_scale")
    _positive(r.e_range, "controller.rbf.e_range")
    _positive(r.edot_range, "controller.rbf.edot_range")
    _nonneg(r.margin, "controller.rbf.margin")
    _nonneg(r.F_W, "controller.rbf.F_W")
    _nonneg(r.k_W, "controller.rbf.k_W")
    tl = c.two_layer
    _require(isinstance(tl.hidden, int) and 1 <= tl.hidden <= 1000, "controller.two_layer.hidden", "an integer 1 to 1000",
             tl.hidden)
    _require(isinstance(tl.seed, int) and tl.seed >= 0, "controller.two_layer.seed", "an integer >= 0", tl.seed)
    _positive(tl.V_init, "controller.two_layer.V_init")
    _nonneg(tl.F, "controller.two_layer.F")
    _nonneg(tl.G, "controller.two_layer.G")
    _nonneg(tl.kappa, "controller.two_layer.kappa")
    _require(_finite(c.adaptive.initial_fraction), "controller.adaptive.initial_fraction", "a finite number",
             c.adaptive.initial_fraction)
    _nonneg(s.log_period, "log_period")
    _nonneg(s.checks.max_force, "checks.max_force")
    _nonneg(s.checks.max_contact_loss, "checks.max_contact_loss")
    return s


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
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: the top level must be a mapping of keys, got {type(data).__name__}")
    try:
        _check_keys(data, Scenario, "")
    except ScenarioError as e:
        raise ScenarioError(f"{path}: {e}") from None
    defaults = Scenario()
    if data.get("base"):
        try:
            defaults = load_scenario(data["base"], _chain + (path.resolve(),))
        except ScenarioError as e:
            raise ScenarioError(f"{path}: base '{data['base']}': {e}") from None
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path), defaults=defaults)
    except Exception as e:  # wrong types
        raise ScenarioError(f"{path}: {e}") from None
    if "name" not in data:
        scenario.name = path.stem
    try:
        return validate(scenario)
    except ScenarioError as e:
        raise ScenarioError(f"{path}: {e}") from None


def dump_scenario(s: Scenario) -> str:
    """The scenario as YAML text (every field), e.g. to hand it to another process."""
    return yaml_dump_typed(s)


def scenario_from_text(text: str) -> Scenario:
    """A scenario from YAML text (as `dump_scenario` writes it), checked like `load_scenario`'s."""
    data = yaml_load_data(text)
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario text: the top level must be a mapping of keys, got {type(data).__name__}")
    _check_keys(data, Scenario, "")
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text, defaults=Scenario())
    except Exception as e:
        raise ScenarioError(f"scenario text: {e}") from None
    return validate(scenario)
