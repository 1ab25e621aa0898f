"""The controller checks the arm it meets (docs/hardware-interface.md, "What the controller
checks"): `ArmGuard`, run on every sample before the controller answers it.

Each check that trips ends the run with one line naming the value, the bound and the key that
sets it (`GuardTripped`, a LinkFailure whose `code` names the check); `control` then says so in
its end-of-run message and stops answering, so the arm brakes (on the message, or by its
watchdog). The bounds are the scenario's `checks.*`, the URDF's joint limits, and the drive's
effort limits:

- start_pose: sample 0 farther than `checks.start_tolerance` from the task's first pose;
- joint_range / joint_speed: a joint outside its URDF range, or faster than `checks.max_speed`
  times its URDF velocity limit;
- depth: point D below the surface by more than `checks.max_depth`;
- force_reflex: the measured normal force above `checks.max_force` (at any time: a reflex
  guards the touchdown too);
- pulling: a normal force that pulls by more than `checks.max_pull` (a contact can only push:
  the wrench's sign is flipped, most likely);
- torque_limit: a command at a drive's limit for longer than `checks.max_saturation`;
- sensor_fault: a wrench that is not finite, with `controller.sensor_fault: stop` (with `hold`
  the controller's own hold takes it, counted in `held`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..common.arm import JOINT_NAMES, NUM_JOINTS
from ..common.ports import READING
from ..control.registry import effort_limits
from ..model.screw import ScrewChain, pose
from ..model.surfaces.base import point_D_surface
from ..model.world import make_arm_plant, tip_frame_name
from ..runs.checkpoint import RunChecks
from ..station.sensors import pack_reading
from ..task.reference import TaskReference, initial_state
from .messages import LinkFailure

_LAMBDA = READING.start("lambda")


class GuardTripped(LinkFailure):
    """A check of ArmGuard ended the run; `code` names the check."""

    brakes = True

    def __init__(self, code: str, line: str):
        super().__init__(line)
        self.code = code


def force_bounds(scenario) -> tuple[float, float]:
    """(max_force, max_pull) [N]: checks.max_force, or 10 x the largest lambda_d (as a simulated
    run's checks take it); checks.max_pull, or the larger of 2 N and 6 sigma of the sensor's
    force noise."""
    c = scenario.checks
    max_pull = c.max_pull if c.max_pull > 0 else max(2.0, 6.0 * scenario.sensor.force_noise_std)
    return RunChecks(scenario).max_force, max_pull


class ArmGuard:
    """The checks of the module's docstring for one run of scenario (task: its reference)."""

    def __init__(self, scenario, task: TaskReference, period: float):
        plant = make_arm_plant(scenario)  # the arm alone, as the controller's kinematics have it
        self.lower, self.upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
        self.speed = scenario.checks.max_speed * plant.GetVelocityUpperLimits()
        self.effort = effort_limits(plant)
        self.q_start = initial_state(scenario, task)[0]
        self.chain = ScrewChain.from_plant(plant, JOINT_NAMES, plant.GetFrameByName(tip_frame_name(scenario)))
        self.surface = point_D_surface(scenario)
        self.max_force, self.max_pull = force_bounds(scenario)
        self.checks, self.period = scenario.checks, period
        self.hold = scenario.controller.sensor_fault == "hold"
        self.held, self.saturated_since = 0, None
        self._reading, self.lam = np.zeros(READING.size), 0.0
        self.worst = dict.fromkeys(("start", "speed", "depth", "force", "pull", "saturation"), 0.0)
        """The closest each check came to its bound over the run (`closest_line`)."""

    def sample(self, k: int, state, wrench_D) -> None:
        """The checks of sample k (state [q; qdot] and wrench at D in D, as the status and the
        force-torque message carry them); raises GuardTripped."""
        q, qdot, t = state[:NUM_JOINTS], state[NUM_JOINTS:], k * self.period
        if k == 0:
            self._start(q)
        outside, fastest, ratio, finite = _joints(q, qdot, self.lower, self.upper, self.speed, wrench_D)
        self.worst["speed"] = max(self.worst["speed"], ratio * self.checks.max_speed)
        if outside >= 0:
            j = outside
            raise GuardTripped("joint_range", f"{JOINT_NAMES[j]} at {q[j]:.4f} rad at t = {t:.3f} s, outside its "
                               f"range [{self.lower[j]:.4f}, {self.upper[j]:.4f}] rad (the URDF's limits)")
        if ratio > 1.0:
            j = fastest
            raise GuardTripped("joint_speed", f"{JOINT_NAMES[j]} at {qdot[j]:.3f} rad/s at t = {t:.3f} s, faster "
                               f"than {self.speed[j]:.3f} rad/s (checks.max_speed = {self.checks.max_speed:g} x "
                               "the URDF's velocity limit)")
        c = self.chain
        R_WD, p_WD = pose(np.ascontiguousarray(q, dtype=float), c.axes, c.points, c.R_M, c.p_M)
        depth = -float(self.surface.phi(p_WD))
        self.worst["depth"] = max(self.worst["depth"], depth)
        if depth > self.checks.max_depth:
            raise GuardTripped("depth", f"point D {1e3 * depth:.1f} mm below the surface at t = {t:.3f} s (checks."
                               f"max_depth = {1e3 * self.checks.max_depth:g} mm): the arm is not where the encoders "
                               "say, or the surface is not where the scenario puts it")
        if not finite:
            if self.hold:
                self.held += 1
                return
            raise GuardTripped("sensor_fault", f"the force-torque message of t = {t:.3f} s is not finite "
                               f"({_first_bad(wrench_D)}; controller.sensor_fault = stop: 'hold' keeps the last "
                               "finite one)")
        pack_reading(np.asarray(wrench_D, float), R_WD, np.asarray(self.surface.gradient(p_WD), float), self._reading)
        self._force(float(self._reading[_LAMBDA]), t)

    def _start(self, q) -> None:
        off = np.abs(np.asarray(q) - self.q_start)
        j = int(np.argmax(off))
        self.worst["start"] = float(off[j])
        if off[j] > self.checks.start_tolerance:
            raise GuardTripped("start_pose", f"the arm starts {off[j]:.4f} rad from the task's first pose on the "
                               f"{JOINT_NAMES[j]} ({q[j]:.4f} rad, the task's {self.q_start[j]:.4f}; checks."
                               f"start_tolerance = {self.checks.start_tolerance:g} rad): move it to "
                               f"q = [{', '.join(f'{v:.4f}' for v in self.q_start)}] rad first "
                               "(`scorbot-drake reference --start`)")

    def _force(self, lam: float, t: float) -> None:
        self.lam = lam  # the last sample's normal force, as checked (check_driver reads it)
        self.worst["force"], self.worst["pull"] = max(self.worst["force"], lam), max(self.worst["pull"], -lam)
        if lam > self.max_force:
            raise GuardTripped("force_reflex", f"the normal force reached {lam:.1f} N at t = {t:.3f} s, above "
                               f"checks.max_force = {self.max_force:g} N")
        if lam < -self.max_pull:
            raise GuardTripped("pulling", f"the measured normal force pulls, lambda = {lam:.1f} N at t = {t:.3f} s "
                               f"(checks.max_pull = {self.max_pull:g} N): a contact only pushes; is the wrench's sign "
                               "flipped (the table's wrench on the tool is the one to send)?")

    def command(self, k: int, tau) -> None:
        """The command answering sample k: a torque at a drive's limit for longer than
        checks.max_saturation raises GuardTripped."""
        at_limit = np.abs(np.asarray(tau, float)) >= self.effort * (1 - 1e-9)
        if not at_limit.any():
            self.saturated_since = None
            return
        self.saturated_since = k if self.saturated_since is None else self.saturated_since
        held = (k - self.saturated_since + 1) * self.period
        self.worst["saturation"] = max(self.worst["saturation"], held)
        if held > self.checks.max_saturation:
            j = int(np.flatnonzero(at_limit)[0])
            raise GuardTripped("torque_limit", f"the {JOINT_NAMES[j]}'s torque held at its drive's limit "
                               f"{self.effort[j]:g} N m for {held:.3f} s up to t = {k * self.period:.3f} s "
                               f"(checks.max_saturation = {self.checks.max_saturation:g} s): the arm is pushed "
                               "against something, or a sign is flipped")


    def closest_line(self) -> str:
        """How close the run came to each bound, in one line."""
        w, c = self.worst, self.checks
        held = f"; {self.held} non-finite wrenches held (controller.sensor_fault = hold)" if self.held else ""
        return (f"checks, the closest to each bound: start {w['start']:.4f} of {c.start_tolerance:g} rad, speed "
                f"{w['speed']:.2f} of {c.max_speed:g} x the URDF's limit, depth {1e3 * w['depth']:.2f} of "
                f"{1e3 * c.max_depth:g} mm, force {w['force']:.1f} of {self.max_force:g} N, pull {w['pull']:.1f} of "
                f"{self.max_pull:g} N, torque at a limit {w['saturation']:.3f} of {c.max_saturation:g} s{held}")


@njit(cache=True)
def _joints(q, qdot, lower, upper, speed, wrench):
    """(the first joint outside its range or -1, the fastest joint, its speed over the speed
    allowed, whether the wrench is finite): the per-sample checks in one compiled call."""
    outside, fastest, ratio = -1, 0, 0.0
    for j in range(q.shape[0]):
        if outside < 0 and not lower[j] <= q[j] <= upper[j]:
            outside = j
        r = abs(qdot[j]) / speed[j]
        if r > ratio:
            fastest, ratio = j, r
    finite = True
    for v in wrench:
        finite = finite and math.isfinite(v)
    return outside, fastest, ratio, finite


def _first_bad(wrench_D) -> str:
    names = ("torque x", "torque y", "torque z", "force x", "force y", "force z")
    j = next(i for i, v in enumerate(wrench_D) if not math.isfinite(v))
    return f"{names[j]} = {wrench_D[j]}"


__all__ = ["ArmGuard", "GuardTripped", "force_bounds"]
