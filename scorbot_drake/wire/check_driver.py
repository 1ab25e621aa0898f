"""`scorbot-drake check-driver`: a communication test of a driver of one's own, before anything
moves (docs/hardware-interface.md, "Checking a driver").

For `duration` seconds it answers the driver's statuses by holding the arm where it stands (the
model's gravity plus a stiff joint PD about the first sample's pose, within the drives' limits),
guarded by the controller's checks (guard.py), then reports, one row each: the status's fields
and joint count, the stamps on the period's grid and the statuses lost, the rate and its
jitter, whether the force-torque message comes with each status, whether the driver applies the
commands as sent (status k+1's `joint_torque_desired` against command k), the joints within
their URDF range, the distance to the task's first pose, the wrench at rest, and the chosen
controller's own step time against the period. With `press` F it then presses the tool on the
surface with F newtons along the normal (`J_h^T`) and checks that the measured normal force
answers with its sign; without it that row says "not checked".
"""

from __future__ import annotations

import time

import numpy as np
from drake import lcmt_force_torque, lcmt_panda_status

from ..common.arm import NUM_JOINTS
from ..common.checks import ScenarioError
from ..control.registry import effort_limits
from ..model.kinematics import ConstraintKinematics
from ..task.reference import TaskReference
from .guard import ArmGuard, GuardTripped
from .handshake import end_message, say_end
from .link import Link
from .messages import TORQUE_MODE, command_message, wrench_of
from .sides import ControllerSide

KP, KD = 40.0, 4.0
"""The hold's joint stiffness [N m/rad] and damping [N m s/rad]."""
PRESS_LIMIT = 2.0
"""The largest press [N] without `press_limit` raised: a first check of the sign, not a task."""


class _Hold:
    """The hold (and the press): tau = G(q) + KP (q_hold - q) - KD qdot (- F J_h^T), clipped."""

    def __init__(self, scenario):
        self.kin = ConstraintKinematics.from_scenario(scenario)
        self.plant = self.kin.plant
        self.context = self.plant.CreateDefaultContext()
        self.limits = effort_limits(self.plant)
        self.q_hold = None

    def __call__(self, q, qdot, force: float) -> np.ndarray:
        self.q_hold = np.array(q) if self.q_hold is None else self.q_hold
        self.plant.SetPositions(self.context, q)
        tau = -self.plant.CalcGravityGeneralizedForces(self.context) + KP * (self.q_hold - q) - KD * np.asarray(qdot)
        if force:
            tau = tau - force * self.kin.evaluate(np.ascontiguousarray(q, float)).J_h.ravel()
        return np.clip(tau, -self.limits, self.limits)


def run_check_driver(scenario, lcm_url=None, duration: float = 2.0, controller="neural", press: float = 0.0,
                     press_limit: float = PRESS_LIMIT, timeout: float = 10.0) -> tuple[bool, list]:
    """The test (the module's docstring): (whether every row passed, the rows as (check, value,
    verdict: "ok" / "FAIL" / "-", what to fix))."""
    period = scenario.hardware.control_period
    if period <= 0:
        raise ScenarioError("hardware.control_period = 0 is out of range: allowed the driver's period, 0.001 to 0.1 s")
    if not 0 <= press <= press_limit:
        raise ScenarioError(f"--press {press:g} is out of range: allowed 0 to {press_limit:g} N (--press-limit)")
    if not (duration > 0 and timeout > 0):
        raise ScenarioError("--duration and --timeout are out of range: allowed a number of seconds > 0")
    hold, guard = _Hold(scenario), ArmGuard(scenario, TaskReference(scenario), period)
    with Link(lcm_url or scenario.hardware.lcm_url, scenario.hardware.channel_suffix,
              reads=("status", "force_torque", "command", "hello", "end")) as link:
        seen = _exchange(link, hold, guard, period, duration, press, timeout)
        say_end(link, end_message("controller", "completed" if seen["tripped"] is None else "failed",
                                  "completed" if seen["tripped"] is None else seen["tripped"].code,
                                  "check-driver done", max(seen["statuses"], default=0)))
    rows = _rows(seen, scenario, period, guard, press, controller)
    return all(row[2] != "FAIL" for row in rows), rows


def _exchange(link, hold, guard, period, duration, press, timeout) -> dict:
    """Answers the statuses for `duration` s after the first (the press, if any, in its second
    half); what came and what was sent."""
    seen = {"statuses": {}, "arrivals": {}, "wrenches": {}, "sent": {}, "lambda": {}, "tripped": None,
            "undecodable": 0, "pressing": set()}
    waiting = []  # the statuses not answered yet, in the order they came
    start, end = None, time.perf_counter() + timeout
    while time.perf_counter() < (end if start is None else start + duration):
        link.wait(0.01)
        now = time.perf_counter()
        for _, data in _drain(link, "force_torque"):
            msg = _decode(lcmt_force_torque, data, seen)
            if msg is not None:
                seen["wrenches"][msg.timestamp] = wrench_of(msg)
        link.inbox["command"].clear()
        for _, data in _drain(link, "status"):
            msg = _decode(lcmt_panda_status, data, seen)
            if msg is None or msg.utime in seen["statuses"]:
                continue
            seen["statuses"][msg.utime], seen["arrivals"][msg.utime] = msg, now
            start = now if start is None else start
            if len(msg.joint_position) == NUM_JOINTS:
                waiting.append(msg.utime)
        ready = [u for u in waiting if u in seen["wrenches"]]
        waiting = [u for u in waiting if u not in seen["wrenches"]]
        for utime in ready if seen["tripped"] is None else ():
            msg = seen["statuses"][utime]
            q, qdot = np.asarray(msg.joint_position, float), np.asarray(msg.joint_velocity, float)
            force = press if press and now - start > duration / 2 else 0.0
            try:
                guard.sample(len(seen["sent"]) + 1, np.concatenate([q, qdot]), seen["wrenches"][utime])  # no start check
            except GuardTripped as e:
                seen["tripped"] = e  # no answer any more: the driver's watchdog stops the arm
                break
            seen["lambda"][utime] = guard.lam
            tau = hold(q, qdot, force)
            link.publish("command", command_message(utime, tau))
            seen["sent"][utime] = tau
            if force:
                seen["pressing"].add(utime)
    return seen


def _drain(link, key) -> list:
    out = list(link.inbox[key])
    link.inbox[key].clear()
    return out


def _decode(kind, data, seen):
    try:
        return kind.decode(data)
    except ValueError:
        seen["undecodable"] += 1
        return None


def _rows(seen, scenario, period, guard, press, controller) -> list:
    """The report's rows (the module's docstring)."""
    rows, statuses = [], seen["statuses"]
    if not statuses:
        return [("statuses", f"none on the status channel ({scenario.hardware.channel_suffix or 'no suffix'})", "FAIL",
                 "start the driver; same --lcm URL and hardware.channel_suffix")]
    stamps = sorted(statuses)
    first = statuses[stamps[0]]
    n_joints = {len(m.joint_position) for m in statuses.values()} | {m.num_joints for m in statuses.values()}
    rows.append(("joint count", ", ".join(map(str, sorted(n_joints))), "ok" if n_joints == {NUM_JOINTS} else "FAIL",
                 "the status carries the 5 joints, base to wrist roll (num_joints = 5)"))
    mode_ok = all(m.control_mode == TORQUE_MODE for m in statuses.values())
    rows.append(("control mode", "torque" if mode_ok else "not torque (4) in every status", "ok" if mode_ok else "FAIL",
                 "control_mode = 4 (CONTROL_MODE_TORQUE)"))
    if seen["undecodable"]:
        rows.append(("messages", f"{seen['undecodable']} undecodable on the status or force-torque channel", "FAIL",
                     "lcmt_panda_status and lcmt_force_torque, Drake's types, on their channels"))
    period_us = round(period * 1e6)
    off_grid = [u for u in stamps if u % period_us]
    lost = len(range(stamps[0], stamps[-1] + 1, period_us)) - len(stamps) if not off_grid else 0
    rows.append(("stamps", f"{len(stamps)} statuses, {len(off_grid)} off the {1e3 * period:g} ms grid, {lost} lost",
                 "ok" if not off_grid and lost <= 0.01 * len(stamps) else "FAIL",
                 "utime = k T in microseconds (hardware.control_period), one status per period"))
    gaps = np.diff([seen["arrivals"][u] for u in stamps])[2:] * 1e3  # past the start (the first waits)
    if gaps.size:
        rows.append(("status period", f"p50 {np.median(gaps):.3f} / p99 {np.percentile(gaps, 99):.3f} ms, jitter "
                     f"{np.std(gaps):.3f} ms", "-", "in lockstep each status waits for its command: a driver's own pace"))
    no_wrench = [u for u in stamps if u not in seen["wrenches"]]
    rows.append(("force-torque message", f"{len(stamps) - len(no_wrench)} of {len(stamps)} statuses with theirs",
                 "ok" if len(no_wrench) <= 0.01 * len(stamps) else "FAIL",
                 "publish SCORBOT_FORCE_TORQUE, stamped as its status, before the status"))
    echoed = [u for u in seen["sent"] if u + period_us in statuses]
    applied = sum(np.allclose(statuses[u + period_us].joint_torque_desired, seen["sent"][u], atol=1e-6) for u in echoed)
    rows.append(("commands applied as sent", f"{applied} of {len(echoed)}", "ok" if echoed and applied == len(echoed)
                 else "FAIL", "joint_torque_desired of status k+1 = the torque applied for command k"))
    q0 = np.asarray(first.joint_position[:NUM_JOINTS], float)
    inside = all(np.all((guard.lower <= np.asarray(m.joint_position[:NUM_JOINTS])) &
                        (np.asarray(m.joint_position[:NUM_JOINTS]) <= guard.upper))
                 for m in statuses.values() if len(m.joint_position) >= NUM_JOINTS)
    rows.append(("joints in range", "yes" if inside else "no", "ok" if inside else "FAIL",
                 "angles in radians, in the URDF's convention (q = 0 is the DH zero pose)"))
    if len(q0) == NUM_JOINTS:
        off = float(np.max(np.abs(q0 - guard.q_start)))
        rows.append(("distance to the task's first pose", f"{off:.4f} rad", "ok" if off <= scenario.checks.start_tolerance
                     else "FAIL", "move the arm there before `control` (`scorbot-drake reference --start`)"))
    rows += _wrench_rows(seen, press)
    rows.append(_step_row(seen, scenario, controller, period))
    if seen["tripped"] is not None:
        rows.append(("the controller's checks", str(seen["tripped"]), "FAIL", "see docs/hardware-interface.md"))
    return rows


def _wrench_rows(seen, press) -> list:
    """The wrench at rest and, with press, its sign: the normal force of each answered sample, as
    the controller's checks split it at the encoders' pose (guard.py)."""
    rest = [lam for u, lam in seen["lambda"].items() if u not in seen["pressing"]]
    pressed = [lam for u, lam in seen["lambda"].items() if u in seen["pressing"]]
    rows = []
    if rest:
        rows.append(("wrench at rest", f"lambda {np.mean(rest):.2f} +- {np.std(rest):.2f} N", "-",
                     "the sensor tared for the tool, shifted to D, in D's frame"))
    if not press:
        rows.append(("the wrench's sign", "not checked (--press F to check it)", "-", ""))
    else:
        reached = max(pressed, default=0.0)
        flipped = seen["tripped"] is not None and seen["tripped"].code == "pulling"
        rows.append(("the wrench's sign", f"pressed {press:g} N: lambda reached {reached:.2f} N",
                     "ok" if reached >= 0.5 * press and not flipped else "FAIL",
                     "the table's wrench on the tool (it pushes: lambda > 0 when pressing); flip its sign"))
    return rows


def _step_row(seen, scenario, controller, period):
    """The chosen controller's own step on the driver's samples, against the period."""
    samples = [(u, m) for u, m in sorted(seen["statuses"].items()) if u in seen["wrenches"]
               and len(m.joint_position) == NUM_JOINTS][:200]
    if len(samples) < 10:
        return ("the controller's step", "too few samples to time it", "-", "")
    side = ControllerSide(scenario, controller, guard=False)
    times = []
    for k, (u, m) in enumerate(samples):
        t0 = time.perf_counter()
        side.answer(k, np.concatenate([m.joint_position, m.joint_velocity]), seen["wrenches"][u])
        times.append(time.perf_counter() - t0)
    ms = np.asarray(times[5:]) * 1e3
    p99 = float(np.percentile(ms, 99))
    return ("the controller's step", f"{controller}: p50 {np.median(ms):.3f} / p99 {p99:.3f} ms of a "
            f"{1e3 * period:g} ms period", "ok" if p99 < 1e3 * period else "FAIL",
            "a faster machine, `control --poll`, or a longer hardware.control_period")


__all__ = ["run_check_driver"]
