"""The reference task (SPEC section 6) from scenario.task.

Pinned: the paper task lasts 21 s and psi runs from 0 to 4 pi, starting and ending at rest; psi
is the integral of omega sigma; sigma and lambda_d are C2 at their joins; the circle starts at
(0.40, 0) and runs counter-clockwise; along the path h(q_d) = 0, the tool points down, the elbow
is up and q5d = 0.5 sin(psi); qdot_d and qddot_d equal finite differences of q_d and qdot_d and
obey (P-7) and (P-8); the ReferenceSource's ports equal the functions and follow the time;
validation refuses an off-reach circle, a too-fast lap, a joint beyond its range, a path off the
table and overlapping ramps, naming time, point and limit; the initial state touches the table at
rest; the .npz holds the 1 ms samples; Fig. 3 is written headless.
"""

import copy
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.framework import DiagramBuilder

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.task.config import (
    desired_force,
    path_angle,
    path_speed_profile,
    reference_duration,
)
from scorbot_drake.task.paths import Circle
from scorbot_drake.task.reference import SAMPLE_KEYS, TaskReference, initial_state
from scorbot_drake.task.reference_source import ReferenceSource
from scorbot_drake.task.validation import validate_reference, write_reference
from scorbot_drake.views.plots import plot_reference


@pytest.fixture(scope="module")
def paper():
    return load_scenario("paper")


@pytest.fixture(scope="module")
def ref(paper):
    return TaskReference(paper)


@pytest.fixture(scope="module")
def samples(paper, ref):
    """The whole paper reference at the plant step, validated."""
    return validate_reference(paper, reference=ref)


def with_task(scenario, **task):
    s = copy.deepcopy(scenario)
    for k, v in task.items():
        setattr(s.task, k, v)
    return s


# --- timing laws --------------------------------------------------------------------------------


def test_paper_task_lasts_21_s_and_psi_runs_0_to_4_pi(paper):
    task = paper.task
    assert reference_duration(task) == 21.0
    assert path_angle(0.0, task) == (0.0, 0.0, 0.0)
    assert path_angle(-1.0, task) == (0.0, 0.0, 0.0)
    for t in (21.0, 30.0):
        psi, psi_dot, psi_ddot = path_angle(t, task)
        assert_allclose(psi, 4 * math.pi, rtol=0, atol=1e-12)
        assert psi_dot == 0.0 and psi_ddot == 0.0
    assert_allclose(path_angle(5.0, task)[1], 2 * math.pi / 10, rtol=0, atol=1e-15)


@pytest.mark.parametrize("laps, lap_period, ramp_time", [(2.0, 10.0, 1.0), (0.5, 3.0, 0.7), (3.0, 0.5, 1.5)])
def test_psi_is_the_integral_of_omega_sigma_and_ends_at_2_pi_laps(paper, laps, lap_period, ramp_time):
    task = with_task(paper, laps=laps, lap_period=lap_period, ramp_time=ramp_time).task
    T = reference_duration(task)
    assert_allclose(T, laps * lap_period + ramp_time, rtol=0, atol=1e-15)
    t = np.linspace(0, T, 20001)
    psi_dot = np.array([path_angle(x, task)[1] for x in t])
    integral = np.concatenate([[0], np.cumsum((psi_dot[1:] + psi_dot[:-1]) / 2 * np.diff(t))])
    psi = np.array([path_angle(x, task)[0] for x in t])
    assert_allclose(psi, integral, rtol=0, atol=1e-6)
    assert_allclose(psi[-1], 2 * math.pi * laps, rtol=0, atol=1e-12)
    # psi_ddot is the derivative of psi_dot.
    d = 1e-6
    for x in np.linspace(0.01, T - 0.01, 37):
        fd = (path_angle(x + d, task)[1] - path_angle(x - d, task)[1]) / (2 * d)
        assert_allclose(path_angle(x, task)[2], fd, rtol=0, atol=1e-7)


@pytest.mark.parametrize("join", [0.0, 1.0, 20.0, 21.0])
def test_sigma_is_C2_at_its_joins(paper, join):
    eps = 1e-7
    left = np.array(path_speed_profile(join - eps, paper.task))
    right = np.array(path_speed_profile(join + eps, paper.task))
    assert_allclose(left, right, rtol=0, atol=1e-5)
    at = np.array(path_speed_profile(join, paper.task))
    assert_allclose(at[1:], [0.0, 0.0], rtol=0, atol=1e-12)  # speed and acceleration of sigma vanish
    assert at[0] == (1.0 if join in (1.0, 20.0) else 0.0)


def test_sigma_holds_one_between_the_ramps_and_rises_monotonically(paper):
    task = paper.task
    assert all(path_speed_profile(t, task)[0] == 1.0 for t in np.linspace(1.0, 20.0, 101))
    rise = [path_speed_profile(t, task)[0] for t in np.linspace(0, 1, 101)]
    assert np.all(np.diff(rise) > 0)
    assert_allclose(path_speed_profile(0.5, task)[0], 0.5, rtol=0, atol=1e-15)


def test_desired_force_ramps_to_10_N_in_1_s_and_is_C2(paper):
    task = paper.task
    assert desired_force(0.0, task) == 0.0
    assert_allclose(desired_force(0.5, task), 5.0, rtol=0, atol=1e-14)
    assert all(desired_force(t, task) == 10.0 for t in (1.0, 5.0, 21.0, 40.0))
    d = 1e-4
    for join in (0.0, 1.0):
        # Slope and curvature vanish at the joins: second differences are O(d^3).
        left = desired_force(join - d, task) - desired_force(join, task)
        right = desired_force(join + d, task) - desired_force(join, task)
        assert abs(left) < 1e-10 and abs(right) < 1e-10


# --- the desired path and joints ---------------------------------------------------------------


def test_circle_starts_at_0_40_and_runs_counter_clockwise(samples):
    p = samples["p_d"]
    assert_allclose(p[0], [0.40, 0.0], rtol=0, atol=1e-15)
    assert_allclose(p[-1], [0.40, 0.0], rtol=0, atol=1e-12)
    assert_allclose(np.linalg.norm(p - [0.35, 0.0], axis=1), 0.05, rtol=0, atol=1e-15)
    angle = np.unwrap(np.arctan2(p[:, 1], p[:, 0] - 0.35))
    assert np.all(np.diff(angle) >= 0) and angle[-1] - angle[0] > 4 * math.pi - 1e-9
    assert p[1000, 1] > 0  # moving to +y first


def test_q_d_keeps_the_tip_on_the_table_with_the_tool_down(ref, samples):
    kin = ref.kinematics
    q = samples["q_d"]
    assert_allclose(q[:, 1] + q[:, 2] + q[:, 3], -math.pi / 2, rtol=0, atol=1e-14)
    assert np.all(q[:, 2] < 0)  # elbow up
    assert_allclose(q[:, 4], 0.5 * np.sin(samples["psi"]), rtol=0, atol=1e-15)
    for k in range(0, len(q), 250):
        X = kin.tool_pose(q[k])
        assert abs(kin.h(q[k])) < 1e-12
        assert_allclose(X.translation()[:2], samples["p_d"][k], rtol=0, atol=1e-9)
        assert_allclose(X.rotation().matrix()[:, 2], [0, 0, -1], rtol=0, atol=1e-12)


def test_q_d_starts_and_ends_at_rest_at_the_same_pose(samples):
    assert_allclose(samples["q_d"][-1], samples["q_d"][0], rtol=0, atol=1e-12)
    for key in ("qdot_d", "qddot_d"):
        assert_allclose(samples[key][[0, -1]], 0.0, rtol=0, atol=1e-12)


def test_qdot_d_and_qddot_d_match_finite_differences(ref):
    d = 1e-5
    for t in np.linspace(0.05, 20.95, 60):
        a, b, c = ref.at(t - d), ref.at(t), ref.at(t + d)
        assert_allclose(b.qdot_d, (c.q_d - a.q_d) / (2 * d), rtol=0, atol=1e-9)
        assert_allclose(b.qddot_d, (c.qdot_d - a.qdot_d) / (2 * d), rtol=0, atol=1e-8)


def test_q_d_obeys_P7_and_P8(ref):
    kin = ref.kinematics
    for t in np.linspace(0.2, 20.8, 25):
        s = ref.at(t)
        L = kin.L(s.q_d)
        assert_allclose(s.theta1d, s.q_d[[0, 2, 3, 4]], rtol=0, atol=0)
        assert_allclose(L @ s.theta1d_dot, s.qdot_d, rtol=0, atol=1e-14)
        qddot = L @ s.theta1d_ddot + kin.Ldot(s.q_d, s.theta1d_dot) @ s.theta1d_dot
        assert_allclose(qddot, s.qddot_d, rtol=0, atol=1e-13)


# --- the source system -------------------------------------------------------------------------


def test_reference_source_outputs_equal_the_functions_at_fixed_times(paper, ref):
    builder = DiagramBuilder()
    source = builder.AddNamedSystem("reference", ReferenceSource(paper, ref))
    diagram = builder.Build()
    assert diagram.GetSubsystemByName("reference") is source
    assert source.num_input_ports() == 0
    context = source.CreateDefaultContext()
    assert context.num_total_states() == 0
    ports = ["theta1d", "theta1d_dot", "theta1d_ddot", "lambda_d", "q_d", "qdot_d", "qddot_d"]
    assert [source.get_output_port(i).get_name() for i in range(source.num_output_ports())] == ports + ["samples"]
    for t in (0.0, 0.37, 5.0, 12.345, 20.5, 21.0):
        context.SetTime(t)
        expected = ref.at(t)
        for name in ports:
            got = source.GetOutputPort(name).Eval(context)
            assert_allclose(got, np.atleast_1d(getattr(expected, name)), rtol=0, atol=0)
        packed = source.GetOutputPort("samples").Eval(context)
        assert_allclose(packed, np.concatenate([np.atleast_1d(getattr(expected, n)) for n in ports]), rtol=0, atol=0)


def test_sampled_reference_holds_the_next_plant_step_over_each_step(paper, ref):
    """period = h: k = 0 at the start (the reference of t = 0), and the update at t_k = k h puts
    the reference of t_k+1 on the outputs; between updates nothing changes with time."""
    from pydrake.systems.analysis import Simulator

    h = paper.plant.time_step
    source = ReferenceSource(paper, ref, period=h)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    port = source.GetOutputPort("samples")
    assert context.num_discrete_state_groups() == 2  # k and the packed samples: one write per step
    assert_allclose(source.GetOutputPort("lambda_d").Eval(context), [ref.at(0.0).lambda_d], atol=0)
    for k in (1, 7, 1234, 20999, 21000, 21005):  # the last ones past the task's end: held at rest
        simulator.AdvanceTo(k * h - 0.25 * h)  # the update at (k - 1) h has happened
        assert source.sample_time(context) == pytest.approx(k * h, abs=1e-12)
        got = port.Eval(context).copy()
        expected = ref.at(k * h)
        assert_allclose(got[:4], expected.theta1d, rtol=0, atol=1e-12)
        assert_allclose(got[12], expected.lambda_d, rtol=0, atol=1e-12)
        assert_allclose(got[13:18], expected.q_d, rtol=0, atol=1e-12)
        assert_allclose(source.GetOutputPort("qddot_d").Eval(context), expected.qddot_d, rtol=0, atol=1e-12)
        t_now = context.get_time()
        context.SetTime(k * h - 0.9 * h)  # elsewhere within the step: the same outputs
        assert_allclose(port.Eval(context), got, rtol=0, atol=0)
        context.SetTime(t_now)


# --- validation --------------------------------------------------------------------------------


def test_validation_refuses_an_off_reach_circle(paper):
    s = with_task(paper, path=Circle(center=[0.7, 0.0]))
    with pytest.raises(ScenarioError, match=r"t = 0\.000 s.*\(0\.7500, 0\.0000, 0\.0000\).*out of reach.*0\.4420 m"):
        validate_reference(s, dt=0.01)


def test_validation_refuses_a_too_fast_lap(paper):
    s = with_task(paper, lap_period=0.5)
    pattern = (
        r"t = 0\.\d+ s, tip point \(x, y\) = \(0\.\d+, 0\.\d+\) m: joint '\w+' speed \d\.\d+ rad/s .* "
        r"exceeds its datasheet speed \d\.\d+ rad/s \(\d+ deg/s, the URDF velocity limit\).*lap_period = 0\.5 s"
    )
    with pytest.raises(ValueError, match=pattern):
        validate_reference(s, dt=0.01)


def test_validation_refuses_a_joint_beyond_its_range(paper):
    s = with_task(paper, roll_amplitude=10.5, lap_period=40.0, laps=0.25)
    pattern = r"t = \d+\.\d+ s.*joint 'wrist_roll' q = 9\.9\d+ rad .*URDF range \[-9\.9484, 9\.9484\] rad"
    with pytest.raises(ScenarioError, match=pattern):
        validate_reference(s, dt=0.01)


def test_validation_refuses_a_path_off_the_table(paper):
    s = with_task(paper, path=Circle(center=[-0.3, 0.0]))
    with pytest.raises(ScenarioError, match=r"t = 0\.000 s.*\(-0\.2500, 0\.0000\).*off the table"):
        validate_reference(s, dt=0.01)


def test_overlapping_speed_ramps_are_refused(paper):
    with pytest.raises(ScenarioError, match="task.ramp_time"):
        TaskReference(with_task(paper, laps=0.05))


def test_paper_reference_is_valid_and_within_the_limits(ref, samples):
    plant = ref.kinematics.plant
    assert samples["t"].shape == (21001,)
    assert np.all(np.abs(samples["qdot_d"]) <= plant.GetVelocityUpperLimits())
    assert np.all(samples["q_d"] >= plant.GetPositionLowerLimits())
    assert np.all(samples["q_d"] <= plant.GetPositionUpperLimits())


# --- initial state, file, figure ---------------------------------------------------------------


def test_initial_state_touches_the_table_at_rest(paper, ref):
    q0, v0 = initial_state(paper)
    assert_allclose(q0, ref.at(0.0).q_d, rtol=0, atol=0)
    assert_allclose(v0, np.zeros(5), rtol=0, atol=0)
    assert abs(ref.kinematics.h(q0)) < 1e-12
    assert_allclose(ref.kinematics.tool_pose(q0).translation(), [0.40, 0.0, 0.0], rtol=0, atol=1e-9)


def test_write_reference_npz_holds_the_1_ms_samples(paper, ref, tmp_path):
    path = write_reference(paper, tmp_path / "reference.npz")
    with np.load(path) as f:
        data = {k: f[k] for k in f.files}
    assert set(data) == set(SAMPLE_KEYS)
    n = 21001
    shapes = {"t": (n,), "psi": (n,), "p_d": (n, 2), "lambda_d": (n,), "p_D_d": (n, 3), "gamma_d": (n,),
              "elevation": (n,)}  # 0 throughout: the paper's task has no approach or lift-off
    shapes.update({k: (n, 5) for k in ("q_d", "qdot_d", "qddot_d")})
    shapes.update({k: (n, 4) for k in ("theta1d", "theta1d_dot", "theta1d_ddot")})
    assert {k: v.shape for k, v in data.items()} == shapes
    assert_allclose(np.diff(data["t"]), paper.plant.time_step, rtol=0, atol=1e-12)
    assert data["t"][0] == 0.0 and data["t"][-1] == 21.0
    assert not np.any(data["elevation"])
    for k in (0, 1234, 10000, n - 1):
        s = ref.at(data["t"][k])
        for key in SAMPLE_KEYS[1:]:
            assert_allclose(data[key][k], getattr(s, key), rtol=0, atol=0)
    assert_allclose(data["theta1d_dot"], data["qdot_d"][:, [0, 2, 3, 4]], rtol=0, atol=0)
    png = plot_reference(path, tmp_path / "fig3.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_reference_from_samples_and_refuses_incomplete_data(samples, tmp_path):
    png = plot_reference(samples, tmp_path / "fig3.png")
    assert png.stat().st_size > 10_000
    with pytest.raises(ValueError, match="p_d"):
        plot_reference({"t": samples["t"]}, tmp_path / "bad.png")


@pytest.mark.parametrize("name", ["paper", "table_figure8", "table_square", "incline", "pipe", "ball"])
def test_samples_at_once_equal_the_samples_one_by_one(name):
    """Every task is sampled all at once (validation and the source's table): on the table, on
    the incline, round the pipe, over the ball (ball tip, fixed pitch); every key equals `at`
    at every time to rounding."""
    from scorbot_drake.task.reference import SAMPLE_KEYS, stack_samples

    ref = TaskReference(load_scenario(name))
    times = ref.sample_times(0.01)
    at_once = ref._samples_at_once(times)
    assert at_once is not None
    samples = [ref.at(t) for t in times]
    one_by_one = stack_samples(samples)
    for key in SAMPLE_KEYS:
        assert_allclose(at_once[key], one_by_one[key], rtol=0, atol=1e-13, err_msg=key)
    assert_allclose(at_once["out_of_plane"], [s.out_of_plane for s in samples], rtol=0, atol=1e-14)
    assert ref.stacked_every(0.01)["q_d"].shape == (len(times), 5)
    assert np.ptp(at_once["q_d"], axis=0).max() > 0.1  # a real motion
