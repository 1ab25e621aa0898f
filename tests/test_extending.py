"""Extending the package without changing it: a surface, a path, a force profile and a
compensator, each defined here and registered through the public API, run through `simulate` (and
the compensator through `compare`, whose workers are fresh processes that load this file).

Pinned: each new kind is what the run used (the log's reference and geometry follow it), and the
closed loop's physics holds: a home-made horizontal plane at height h gives the same run as the
table moved to h (to 1%); the ellipse and the cosine force ramp are tracked; an exact gravity model
tracks the motion better than no model at all (hybrid PD)."""

import copy
import math
from dataclasses import field

import numpy as np
import pytest
from pydrake.geometry import Box
from pydrake.math import RigidTransform

import scorbot_drake
from scorbot_drake import load_scenario
from scorbot_drake.common.checks import config, positive
from scorbot_drake.control import Compensator
from scorbot_drake.model.surfaces.base import Body, Surface
from scorbot_drake.model.surfaces.sphere import Sphere
from scorbot_drake.runs.run_folder import load_run
from scorbot_drake.task.config import path_angle
from scorbot_drake.task.curves import Curve
from scorbot_drake.task.force_profiles import ForceProfile
from scorbot_drake.task.reference import TaskReference

DURATION = 1.0


# --- a surface: a horizontal plane written from scratch (not the package's PlaneSurface) --------


class LevelSurface(Surface):
    """phi = z - h; (u, v) = (x, y); the solid a 50 mm box of `size` under it (the table's thickness)."""

    kind = "level plane"

    def __init__(self, h, size=(0.4, 0.4), center=(0.35, 0.0)):
        self.h, self.size, self.center = float(h), np.asarray(size, float), np.asarray(center, float)

    def phi(self, p):
        return float(p[2] - self.h)

    def gradient(self, p):
        return np.array([0.0, 0.0, 1.0])

    def hessian(self, p):
        return np.zeros((3, 3))

    def offset(self, rho):
        return LevelSurface(self.h + rho, self.size, self.center)

    def point(self, uv):
        return np.array([uv[0], uv[1], self.h]), np.eye(3, 2), np.zeros((3, 2, 2))

    def normal_rates(self, p, p_dot, p_ddot):
        return np.array([0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3)

    def shape_and_pose(self):
        return Box(self.size[0], self.size[1], 0.05), RigidTransform([*self.center, self.h - 0.025])  # as the table


@config
class Level(Body):
    """`surface: !Level {height: ...}`: a slab whose top is the task's surface."""

    height: float = 0.01

    def check(self, key="surface"):
        super().check(key)
        positive(self.height, f"{key}.height")

    def build(self, scenario=None):
        return LevelSurface(self.height)


# --- a path: an ellipse ---------------------------------------------------------------------------


class EllipseCurve(Curve):
    def __init__(self, center, axes):
        self.o, (self.a, self.b) = np.asarray(center, float), axes
        self.length = 2 * math.pi * math.sqrt((self.a**2 + self.b**2) / 2)  # only for timing; not used here

    def at(self, psi):
        c, s = math.cos(psi), math.sin(psi)
        return (self.o + np.array([self.a * c, self.b * s]), np.array([-self.a * s, self.b * c]),
                np.array([-self.a * c, -self.b * s]))


@config
class Ellipse:
    center: list[float] = field(default_factory=lambda: [0.31, 0.0])
    axes: list[float] = field(default_factory=lambda: [0.04, 0.025])

    def build(self, key="task.path"):
        return EllipseCurve(self.center, self.axes)

    def lap_period(self, lap_period, curve):
        return lap_period


# --- a force profile: a half-cosine ramp -----------------------------------------------------------


class CosineRampProfile(ForceProfile):
    def __init__(self, force, ramp_time):
        self.force, self.ramp_time = force, ramp_time

    def at(self, t):
        u = min(max(t / self.ramp_time, 0.0), 1.0)
        return (self.force * 0.5 * (1 - math.cos(math.pi * u)),
                self.force * 0.5 * math.pi / self.ramp_time * math.sin(math.pi * u) if 0 < u < 1 else 0.0)


@config
class CosineRamp:
    force: float = 8.0
    ramp_time: float = 0.5

    def build(self, key="task.force_profile"):
        return CosineRampProfile(self.force, self.ramp_time)


# --- a compensator: the arm's exact gravity torques -------------------------------------------------


class GravityModel(Compensator):
    """f_hat = G(q) from the controller's own plant; no state, nothing learned."""

    def __init__(self, kinematics):
        self.plant = kinematics.plant
        self.context = self.plant.CreateDefaultContext()

    def output(self, state, sig, kinematics):
        self.plant.SetPositions(self.context, sig.q)
        return -self.plant.CalcGravityGeneralizedForces(self.context)

    def derivative(self, state, sig, kinematics):
        return np.zeros(0)


scorbot_drake.register_surface(Level)
scorbot_drake.register_path(Ellipse)
scorbot_drake.register_force_profile(CosineRamp)
scorbot_drake.register_controller("gravity_model", compensator=lambda scenario, kinematics: GravityModel(kinematics),
                                  summary="f_hat = G(q), the exact gravity torques")


def _yaml(tmp_path, text):
    path = tmp_path / "mine.yaml"
    path.write_text(text)
    return load_scenario(path)


def test_a_new_surface_from_yaml_runs_as_the_table_moved_to_its_height(tmp_path):
    mine = _yaml(tmp_path, "base: tuned\nsurface: !Level {height: 0.01}\n")
    assert isinstance(mine.surface, Level)
    raised = copy.deepcopy(load_scenario("tuned"))
    raised.table.top_z = 0.01
    a = scorbot_drake.simulate(mine, controller="neural", duration=DURATION, out_dir=tmp_path / "level")
    b = scorbot_drake.simulate(raised, controller="neural", duration=DURATION)
    assert a["status"] == b["status"] == "completed"
    assert a["eps_s"] == pytest.approx(b["eps_s"], rel=0.01)
    assert a["eps_lambda"] == pytest.approx(b["eps_lambda"], rel=0.01)
    log = load_run(tmp_path / "level")
    lam = log["lambda"].ravel()
    t = log["t"]
    assert np.all(np.abs(lam[t > 0.9] - 10.0) < 1.0)  # pressing on the slab at its height


def test_a_new_path_and_force_profile_are_what_the_run_tracks(tmp_path):
    s = _yaml(tmp_path, "base: tuned\ntask: {path: !Ellipse {axes: [0.04, 0.02]}, force_profile: !CosineRamp {}}\n")
    m = scorbot_drake.simulate(s, controller="neural", duration=DURATION, out_dir=tmp_path / "run")
    assert m["status"] == "completed"
    log = load_run(tmp_path / "run")
    t, lam_d = log["t"], log["reference.lambda_d"].ravel()
    np.testing.assert_allclose(lam_d, [CosineRampProfile(8.0, 0.5).at(x)[0] for x in t], atol=1e-12)
    lam = log["lambda"].ravel()
    assert abs(np.mean(lam[t > 0.8]) - 8.0) < 0.3  # the force follows the new profile
    ref = TaskReference(s)
    for x in (0.0, 0.5, 1.0):
        psi = path_angle(x, ref.task)[0]
        np.testing.assert_allclose(ref.at(x).p_d, [0.31 + 0.04 * math.cos(psi), 0.02 * math.sin(psi)], atol=1e-15)


def test_a_new_compensator_runs_by_name_in_simulate_and_compare(tmp_path):
    s = load_scenario("paper")
    model = scorbot_drake.simulate(s, controller="gravity_model", duration=DURATION)
    assert model["status"] == "completed"
    result = scorbot_drake.compare(s, tmp_path / "cmp", controllers=["gravity_model", "pd"], duration=DURATION,
                                   workers=2)
    runs = {name: c["runs"][0] for name, c in result["controllers"].items()}
    assert runs["gravity_model"]["status"] == runs["pd"]["status"] == "completed"
    assert runs["gravity_model"]["eps_s"] == pytest.approx(model["eps_s"], rel=1e-9)  # the same run in a worker
    assert runs["gravity_model"]["eps_s"] < 0.5 * runs["pd"]["eps_s"]  # the model holds the arm's weight
    from scorbot_drake.views.studies import draw_study

    assert draw_study(tmp_path / "cmp") == [tmp_path / "cmp" / "compare.png"]


def test_registering_a_kind_twice_replaces_it_and_bad_kinds_are_refused():
    from scorbot_drake.task import paths

    n = len(paths.PATHS)
    scorbot_drake.register_path(Ellipse)
    assert len(paths.PATHS) == n
    with pytest.raises(scorbot_drake.ScenarioError, match="config dataclass"):
        scorbot_drake.register_surface(LevelSurface)
    with pytest.raises(scorbot_drake.ScenarioError, match="identifier"):
        scorbot_drake.register_controller("my controller", compensator=lambda s, k: GravityModel(k))


def test_a_built_in_compensator_is_one_registry_entry():
    """Each built-in controller's section, seeding and colour come from its one entry."""
    from scorbot_drake.control.registry import BUILTIN, CONTROLLERS, ControllerConfig

    c = ControllerConfig()
    for e in BUILTIN:
        assert CONTROLLERS[e.name] is e and e.color and e.summary
        if e.section:
            assert isinstance(getattr(c, e.section), e.config)
    assert len({e.color for e in CONTROLLERS.values()}) == len(CONTROLLERS)  # no two alike


@config
class BigSphere(Sphere):
    """A kind derived from a built-in one."""

    scale: float = 1.0


scorbot_drake.register_surface(BigSphere)


def test_a_kind_derived_from_a_built_in_one_keeps_its_kind_through_yaml():
    from scorbot_drake.model.surfaces import SURFACES
    from scorbot_drake.scenario.schema import (
        Scenario,
        dump_scenario,
        scenario_from_text,
    )

    assert SURFACES.index(BigSphere) < SURFACES.index(Sphere) and SURFACES[0].__name__ == "Table"
    s = Scenario()
    s.surface = BigSphere(center=[0.35, 0.0, 0.2], radius=0.2, scale=2.0)
    t = scenario_from_text(dump_scenario(s))
    assert type(t.surface) is BigSphere and (t.surface.radius, t.surface.scale) == (0.2, 2.0)
    assert type(scenario_from_text(dump_scenario(Scenario())).surface).__name__ == "Table"


def test_a_run_with_a_kind_of_ones_own_is_drawn_later_by_a_fresh_process(tmp_path):
    import subprocess
    import sys

    s = _yaml(tmp_path, "base: tuned\nsurface: !Level {height: 0.01}\n")
    assert scorbot_drake.simulate(s, duration=0.1, out_dir=tmp_path / "run")["status"] == "completed"
    r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", "plot", str(tmp_path / "run")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-1500:]
    assert (tmp_path / "run" / "fig7_path.png").is_file()


def test_a_module_that_fails_to_load_is_not_kept_and_a_definition_without_a_file_is_not_carried(tmp_path):
    from scorbot_drake.common import plugins

    bad = tmp_path / "bad_kind.py"
    bad.write_text("raise RuntimeError('broken on purpose')\n")
    for _ in range(2):  # the second load fails the same way: nothing half-loaded was kept
        with pytest.raises(RuntimeError, match="broken on purpose"):
            plugins.load_file(bad)
    before = plugins.files()
    namespace = {}
    exec("def build(scenario, kinematics):\n    pass\n", namespace)  # as a REPL or `python -c` defines it
    namespace["build"].__module__ = "__main__"
    plugins.remember(namespace["build"])
    assert plugins.files() == before
