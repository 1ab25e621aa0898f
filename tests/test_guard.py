"""The controller checks the arm it meets (scorbot_drake/wire/guard.py, docs/hardware-interface.md).

Pinned, on fixed samples: each check trips at its bound and not below it, naming the value, the
bound and its key (the start pose, a joint's range and speed, point D's depth, the force reflex,
a pull, a torque held at a drive's limit, a wrench that is not finite with `sensor_fault: stop`;
with `hold` the wrench is counted and passed on); the closest approach to each bound is reported.
Across processes, through a relay that makes a driver's first-day mistake: a flipped wrench sign
ends the run in one line before the table feels 10 N; a start 0.08 rad off on the shoulder is
refused before sample 1; a NaN wrench ends the run in one line, or with `hold` rides through
counted; each without a traceback, the arm told and braked.
"""

import json
import sys

import numpy as np
import pytest
from test_lcm_processes import SCORBOT, TESTS, in_private_network

from scorbot_drake.model.screw import pose
from scorbot_drake.scenario.schema import load_scenario, with_overrides
from scorbot_drake.task.reference import TaskReference, initial_state
from scorbot_drake.wire.guard import ArmGuard, GuardTripped

T = 0.001


def _guard(*sets):
    scenario = with_overrides(load_scenario("hardware"), list(sets))
    return ArmGuard(scenario, TaskReference(scenario), T), initial_state(scenario)[0]


def _wrench_for(guard, q, lam):
    """The wrench at D in D whose normal force at q is lam (the table's normal, +z)."""
    c = guard.chain
    R_WD, _ = pose(np.ascontiguousarray(q), c.axes, c.points, c.R_M, c.p_M)
    return np.concatenate([np.zeros(3), lam * (R_WD.T @ np.array([0.0, 0.0, 1.0]))])


def _trips(guard, k, q, qdot=None, wrench=None):
    state = np.concatenate([q, np.zeros(5) if qdot is None else qdot])
    with pytest.raises(GuardTripped) as e:
        guard.sample(k, state, np.zeros(6) if wrench is None else wrench)
    return e.value


def test_the_start_pose_is_checked_on_sample_0_naming_the_joint_and_the_distance():
    guard, q0 = _guard()
    guard.sample(0, np.concatenate([q0 + 0.019, np.zeros(5)]), np.zeros(6))  # within 0.02 rad
    off = q0 + np.array([0.0, 0.08, 0.0, 0.0, 0.0])
    e = _trips(guard, 0, off)
    assert e.code == "start_pose" and e.brakes
    assert str(e).startswith("the arm starts 0.0800 rad from the task's first pose on the shoulder") and \
        "checks.start_tolerance = 0.02 rad" in str(e)
    guard.sample(1, np.concatenate([off, np.zeros(5)]), np.zeros(6))  # only sample 0's


def test_a_joint_outside_its_range_or_too_fast_ends_the_run_naming_it():
    guard, q0 = _guard()
    e = _trips(guard, 5, q0 + np.array([0.0, 0.0, 0.0, 0.0, 10.0]))
    assert e.code == "joint_range" and str(e).startswith("wrist_roll at ") and "the URDF's limits" in str(e)
    limit = guard.speed[0] / 1.5
    guard.sample(5, np.concatenate([q0, [1.49 * limit, 0, 0, 0, 0]]), np.zeros(6))
    e = _trips(guard, 5, q0, qdot=np.array([1.51 * limit, 0, 0, 0, 0]))
    assert e.code == "joint_speed" and "checks.max_speed = 1.5" in str(e)


def test_point_d_below_the_surface_ends_the_run_naming_the_depth():
    guard, q0 = _guard("table.top_z=0.0049")  # the table 4.9 mm above where the arm touches it
    guard.sample(1, np.concatenate([q0, np.zeros(5)]), np.zeros(6))
    guard, q0 = _guard("table.top_z=0.006")
    e = _trips(guard, 1, initial_state(load_scenario("hardware"))[0])
    assert e.code == "depth" and str(e).startswith("point D 6.0 mm below the surface")


def test_the_force_reflex_and_a_pull_end_the_run_and_the_closest_approach_is_reported():
    guard, q0 = _guard()
    state = np.concatenate([q0, np.zeros(5)])
    guard.sample(1, state, _wrench_for(guard, q0, 99.0))
    guard.sample(2, state, _wrench_for(guard, q0, -1.9))
    e = _trips(guard, 3, q0, wrench=_wrench_for(guard, q0, 101.0))
    assert e.code == "force_reflex" and "checks.max_force = 100 N" in str(e)
    e = _trips(guard, 3, q0, wrench=_wrench_for(guard, q0, -2.1))
    assert e.code == "pulling" and "lambda = -2.1 N" in str(e) and "sign flipped" in str(e)
    line = guard.closest_line()
    assert "force 101.0 of 100 N" in line and "pull 2.1 of 2 N" in line, line
    assert _guard("sensor.force_noise_std=1")[0].max_pull == 6.0


def test_a_torque_held_at_a_drives_limit_too_long_ends_the_run():
    guard, _ = _guard()
    at_limit = np.array([0.0, guard.effort[1], 0.0, 0.0, 0.0])
    for k in range(250):  # 0.25 s: allowed
        guard.command(k, at_limit)
    guard.command(250, np.zeros(5))  # off the limit: the count starts again
    for k in range(251, 501):
        guard.command(k, -at_limit)
    with pytest.raises(GuardTripped, match=r"^the shoulder's torque held at its drive's limit 54.166 N m for 0.251 s"):
        guard.command(501, -at_limit)


def test_a_wrench_that_is_not_finite_ends_the_run_or_with_hold_is_counted_and_passed_on():
    guard, q0 = _guard()
    bad = np.array([0, 0, 0, 0, 0, np.nan])
    e = _trips(guard, 7, q0, wrench=bad)
    assert e.code == "sensor_fault" and str(e) == ("the force-torque message of t = 0.007 s is not finite (force z = "
                                                   "nan; controller.sensor_fault = stop: 'hold' keeps the last finite one)")
    guard, q0 = _guard("controller.sensor_fault=hold")
    guard.sample(7, np.concatenate([q0, np.zeros(5)]), bad)
    assert guard.held == 1 and "1 non-finite wrenches held" in guard.closest_line()


def _relayed(tmp_path, port, mode, control_sets="", duration=1.0):
    arm, controller = f"udpm://239.255.76.67:{port}?ttl=0", f"udpm://239.255.76.68:{port}?ttl=0"
    relay = f"{sys.executable} {TESTS / 'lcm_peers.py'} relay '{arm}' '{controller}' {mode} 7"
    control = " ".join(SCORBOT) + f" control --controller neural --duration {duration} --lcm '{controller}' {control_sets}"
    station = " ".join(SCORBOT) + f" station --out {tmp_path}/station --duration {duration} --lcm '{arm}' --no-report"
    r = in_private_network(f"{relay} > /dev/null & R=$!; {control} > {tmp_path}/control.out 2> {tmp_path}/control.err & "
                           f"C=$!; S=0; {station} || S=$?; wait $C || true; kill $R; exit $S", timeout=300)
    metrics = tmp_path / "station" / "metrics.json"
    m = json.loads(metrics.read_text()) if metrics.exists() else None  # None: the run never started
    return m, (tmp_path / "control.err").read_text(), r


def test_a_flipped_wrench_sign_ends_the_run_in_one_line_before_the_table_feels_10_n(tmp_path):
    m, err, r = _relayed(tmp_path, 7771, "flip")
    assert r.returncode == 1 and m["status"] == "failed", m
    assert err.count("\n") == 1 and err.startswith("scorbot-drake: control stopped: the measured normal force pulls"), err
    assert "(failed: pulling)" in m["reason"] and "the brakes on" in m["reason"], m["reason"]
    lam = np.load(tmp_path / "station" / "log.npz")["lambda"]
    assert lam.max() < 10.0, lam.max()  # the table's truth


def test_a_start_off_the_tasks_first_pose_is_refused_before_sample_1(tmp_path):
    m, err, r = _relayed(tmp_path, 7772, "offset")
    assert m is None and r.returncode == 1, m  # refused before any command: nothing recorded
    assert "station stopped: the controller stopped at t = 0.000 s (failed: start_pose): the arm starts 0.080" in \
        r.stderr and r.stderr.strip().endswith("the run never started: nothing recorded"), r.stderr
    assert err.startswith("scorbot-drake: control stopped: the arm starts 0.080"
                          ) and "rad from the task's first pose on the shoulder" in err, err


def test_a_nan_wrench_ends_the_run_in_one_line_or_with_hold_rides_through_counted(tmp_path):
    (tmp_path / "stop").mkdir()
    m, err, r = _relayed(tmp_path / "stop", 7773, "nan", duration=0.3)
    assert m["status"] == "failed" and 0.1 <= m["stopped_at"] <= 0.103, m
    assert err.strip() == ("scorbot-drake: control stopped: the force-torque message of t = 0.100 s is not finite "
                           "(force z = nan; controller.sensor_fault = stop: 'hold' keeps the last finite one)"), err
    (tmp_path / "hold").mkdir()
    m, err, r = _relayed(tmp_path / "hold", 7774, "nan", "--set controller.sensor_fault=hold", duration=0.3)
    assert r.returncode == 0 and m["status"] == "completed" and err == "", (m, err)
    assert "1 non-finite wrenches held" in (tmp_path / "hold" / "control.out").read_text()


def test_the_first_sensor_fault_under_hold_loads_no_new_kernel_so_its_answer_takes_a_period_as_any():
    """A held reading of the type the kernels already run on: the first fault compiles or loads no
    new specialisation of any of them (a read-only array did: 10 ms, half the arm's watchdog)."""
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    import scorbot_drake
    from scorbot_drake.wire.sides import ControllerSide

    scenario = with_overrides(load_scenario("hardware"), ["controller.sensor_fault=hold"])
    side = ControllerSide(scenario, "neural")
    state = np.concatenate([initial_state(scenario)[0], np.zeros(5)])
    for k in range(5):
        side.answer(k, state, np.array([0, 0, 0, 0, 0, 2.0]))
    kernels = [f for info in pkgutil.walk_packages(scorbot_drake.__path__, "scorbot_drake.")
               if not info.name.startswith(("scorbot_drake.cli", "scorbot_drake.views", "scorbot_drake.wire.lcmtypes"))
               and not info.name.endswith("__main__")
               for f in vars(importlib.import_module(info.name)).values() if isinstance(f, CPUDispatcher)]
    before = {id(f): len(f.signatures) for f in kernels}
    side.answer(5, state, np.array([0, 0, 0, 0, 0, np.nan]))
    assert side.guard.held == 1
    assert [f.__name__ for f in kernels if len(f.signatures) != before[id(f)]] == []


def test_a_status_without_its_force_torque_message_ends_control_within_its_station_timeout():
    import time

    from scorbot_drake.wire.controller_loop import controller_loop
    from scorbot_drake.wire.link import Link
    from scorbot_drake.wire.messages import StationSilent, status_message

    class _Side:
        period = T

        def answer(self, k, state, wrench):
            raise AssertionError("nothing to answer without a wrench")

    with Link("memq://", "", reads=("status", "force_torque", "command")) as link:
        link.publish("status", status_message(0.0, np.zeros(5), np.zeros(5), np.zeros(5), np.zeros(5)))
        start = time.perf_counter()
        with pytest.raises(StationSilent, match=r"^the status of 0 us came without its force-torque message "
                                                r"\(timestamp 0\) on SCORBOT_FORCE_TORQUE within 0.6 s"):
            controller_loop(_Side(), link, 10, station_timeout=0.6, say=lambda line: None)
        assert time.perf_counter() - start < 1.6  # not the 60 s start-up wait
