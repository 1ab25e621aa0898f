"""The arm's wire interface: what crosses between the arm (simulated or real) and the controller,
as LCM messages of the types Drake ships (docs/hardware-interface.md).

    SCORBOT_STATUS        lcmt_panda_status, num_joints = 5     arm -> controller, every period
    SCORBOT_FORCE_TORQUE  lcmt_force_torque                      arm -> controller, every period
    SCORBOT_COMMAND       lcmt_panda_command, torque mode        controller -> arm, every period
    SCORBOT_HELLO         scorbot.link_hello_t                   both, before sample 0 (handshake.py)
    SCORBOT_END           scorbot.link_end_t                     both, when a side stops (handshake.py)

A suffix (`channels("_B")`) lets two arm and controller pairs share one network. Every field is
in SI units: joint angles [rad] and velocities [rad/s] in the URDF's joint convention (SPEC
section 1: q = 0 is the DH zero pose), torques [N m] at the joints, the wrist's wrench in the tool
frame D [N, N m], utime the arm's sample time in microseconds (the sample k of period T is
utime = k T 1e6, from 0).

A command is applied only after `CommandGate` has checked it: its decoding, its joint count, its
control mode, every torque finite and within the drive's limit, and its utime the one the arm
waits for (neither older than the last applied, nor the same again, nor newer than the newest
status). A command that fails is never applied; the gate counts it by its code (`Refusal`) and
says in one line what was wrong. The last applied command again (the same utime and torques: a
re-send or a duplicated datagram) is counted as sent again, not refused. The controller checks
each status as well (`status_problem`). A link that fails raises a LinkFailure subclass: the
cause's code.
"""

from __future__ import annotations

import enum
import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status

from ..common.arm import JOINT_NAMES, NUM_JOINTS

STATUS, FORCE_TORQUE, COMMAND = "SCORBOT_STATUS", "SCORBOT_FORCE_TORQUE", "SCORBOT_COMMAND"
HELLO, END = "SCORBOT_HELLO", "SCORBOT_END"
TORQUE_MODE = lcmt_panda_status.CONTROL_MODE_TORQUE
"""lcmt_panda_command.control_mode_expected of a torque command (4)."""


class LinkFailure(RuntimeError):
    """The link between the arm and the controller failed: the message names the cause, in one
    line; the subclass is the cause, `code` its name in the end-of-run message (handshake.py).
    `brakes`: the arm's drive stops safe (zero torque, the brakes on) for it."""

    brakes = False
    code = "link"


class WatchdogExpired(LinkFailure):
    """The arm: no valid command within the watchdog's time."""

    brakes = True
    code = "watchdog"


class NoController(LinkFailure):
    """The arm: no controller answered its first sample."""

    brakes = True
    code = "no_controller"


class SecondController(LinkFailure):
    """Two controllers on one command channel (told by either side)."""

    brakes = True
    code = "second_controller"


class StationSilent(LinkFailure):
    """The controller: no status (or a status without its force-torque message) for its
    station timeout, or no station at all."""

    code = "station_silent"


class Mismatch(LinkFailure):
    """Either side, before sample 0: the other's hello differs in what both must share (the
    protocol, the control period, the run's length, the scenario's shared keys)."""

    brakes = True
    code = "mismatch"


class PeerStopped(LinkFailure):
    """Either side: the other said in its end-of-run message that it stopped (the message names
    its cause)."""

    brakes = True
    code = "peer_stopped"


class DriverRestart(LinkFailure):
    """The controller: the arm's driver started again mid-run (utime 0, then on; or a new hello)."""

    code = "driver_restart"


class NeverStarted(LinkFailure):
    """The arm: the run ended before it applied a first command (no controller, a mismatch, a
    stop); `code` is the cause's. No run folder is written (runs/out_dir.claimed: `before_start`)."""

    before_start = True

    def __init__(self, line: str, code: str):
        super().__init__(line)
        self.code = code


class Refusal(enum.Enum):
    """Why a command (CommandGate) or a status (status_problem) is not taken: the code, whose
    value is the refusal's first words and its key in `link.commands_refused`."""

    UNDECODABLE = "undecodable"
    JOINT_COUNT = "joint count"
    CONTROL_MODE = "control mode"
    NOT_FINITE = "not finite"
    OVER_THE_LIMIT = "over the limit"
    RESENT = "sent again"
    REPEATED_UTIME = "repeated utime"
    STALE_UTIME = "stale utime"
    FUTURE_UTIME = "future utime"
    UNEXPECTED_UTIME = "unexpected utime"
    OFF_THE_GRID = "utime off the period's grid"
    STEPPED_BACK = "utime stepped back"
    RESTART = "a driver restart"
    PAST_THE_END = "utime past the run's end"


class Refused(str):
    """A refusal in one line, "<code's words>: <what was wrong>", with its code as `reason`."""

    reason: Refusal

    def __new__(cls, reason: Refusal, detail: str):
        line = super().__new__(cls, f"{reason.value}: {detail}")
        line.reason = reason
        return line


def channels(suffix: str = "") -> dict[str, str]:
    """The channels' names, each with suffix (two pairs on one network: "_A", "_B")."""
    if not all(c.isalnum() or c in "_-" for c in suffix):
        raise ValueError(f"channel suffix {suffix!r} is out of range: allowed letters, digits, '_' and '-'")
    return {"status": STATUS + suffix, "force_torque": FORCE_TORQUE + suffix, "command": COMMAND + suffix,
            "hello": HELLO + suffix, "end": END + suffix}


def utime_of(t: float) -> int:
    """The utime [us] of sample time t [s], rounded to the microsecond."""
    return int(round(t * 1e6))


def status_message(t: float, q, v, tau_measured, tau_commanded) -> lcmt_panda_status:
    """The arm's status at sample time t: q [rad], v [rad/s], the joint torques it measures and the
    ones it applies [N m] (5 each)."""
    msg = lcmt_panda_status()
    msg.utime = msg.robot_utime = utime_of(t)
    msg.num_joints = NUM_JOINTS
    msg.joint_position = [float(x) for x in q]
    msg.joint_velocity = [float(x) for x in v]
    msg.joint_torque = [float(x) for x in tau_measured]
    msg.joint_torque_desired = [float(x) for x in tau_commanded]
    zeros = [0.0] * NUM_JOINTS
    msg.joint_position_desired = msg.joint_velocity_desired = msg.joint_acceleration_desired = zeros
    msg.joint_torque_external = zeros
    msg.control_command_success_rate = 1.0
    msg.control_mode = TORQUE_MODE
    return msg


def force_torque_message(t: float, wrench_D) -> lcmt_force_torque:
    """The wrist sensor's tared wrench in the tool frame D at sample time t, wrench_D = [moment;
    force] (6, N m and N, the order Drake's SpatialForce uses)."""
    msg = lcmt_force_torque()
    msg.timestamp = utime_of(t)
    msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz = (float(x) for x in wrench_D)
    return msg


def wrench_of(msg: lcmt_force_torque) -> np.ndarray:
    """[moment; force] (6) of a force-torque message."""
    return np.array([msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz])


_STATUS_ARRAYS = ("joint_position", "joint_velocity", "joint_torque", "joint_torque_desired")


def status_problem(msg: lcmt_panda_status, period_us: int, last: int | None = None) -> Refused | None:
    """What makes a status not one of the run's samples (Refused: one line and its code), or
    None: its joint count, a value not finite (the torques too: a drive that reports NaN is not
    well), a utime off the control period's grid (period_us), or past the run's last sample
    (`last`: a clock other than the task's)."""
    if msg.num_joints != NUM_JOINTS or any(len(getattr(msg, name)) != NUM_JOINTS for name in _STATUS_ARRAYS):
        return Refused(Refusal.JOINT_COUNT, f"{msg.num_joints} joints, allowed {NUM_JOINTS}")
    for name in _STATUS_ARRAYS:
        for i, x in enumerate(getattr(msg, name)):
            if not math.isfinite(x):
                return Refused(Refusal.NOT_FINITE, f"{name}[{i}] ({JOINT_NAMES[i]}) is {x}")
    if msg.utime < 0 or msg.utime % period_us:
        return Refused(Refusal.OFF_THE_GRID, f"{msg.utime} us, allowed k * {period_us} us from 0 "
                       "(hardware.control_period; utime is the task's clock, not the wall's)")
    if last is not None and msg.utime // period_us > last:
        return Refused(Refusal.PAST_THE_END, f"{msg.utime} us, the last sample is of {last * period_us} us")
    return None


def command_message(utime: int, tau) -> lcmt_panda_command:
    """A torque command stamped with the utime of the status it answers."""
    msg = lcmt_panda_command()
    msg.utime = int(utime)
    msg.num_joint_position = msg.num_joint_velocity = 0
    msg.joint_position = msg.joint_velocity = []
    msg.num_joint_torque = NUM_JOINTS
    msg.joint_torque = [float(x) for x in tau]
    msg.control_mode_expected = TORQUE_MODE
    return msg


@dataclass
class CommandGate:
    """Checks each command before the arm applies it (the module's docstring); keeps the count of
    those it refused, by reason."""

    effort_limits: np.ndarray
    """The drives' torque limits [N m] (5)."""
    last_utime: int | None = None
    last_tau: np.ndarray | None = None
    """The torques of the last command applied (the one of last_utime)."""
    rejected: Counter = field(default_factory=Counter)
    resent: int = 0
    """The commands that were the last applied one again, to the byte's meaning (a controller
    answering a status the arm sent again, a datagram duplicated on the way): not applied, not
    refused either."""

    def check(self, data: bytes, expected_utime: int | None = None,
              newest_utime: int | None = None) -> tuple[np.ndarray | None, Refused | None]:
        """(tau, None) for a command to apply, else (None, why): one line naming what was wrong,
        its code `why.reason`. expected_utime: the sample the arm waits for (lockstep), or None
        (the newest wins); newest_utime: the newest status published (a command stamped later
        answers none)."""
        tau, why = self._check(data, expected_utime, newest_utime)
        if why is not None and why.reason is Refusal.RESENT:
            self.resent += 1
        elif why is not None:
            self.rejected[why.reason.value] += 1
        return tau, why

    def _check(self, data: bytes, expected: int | None, newest: int | None):
        try:
            msg = lcmt_panda_command.decode(data)
        except Exception as e:  # not the message at all
            return None, Refused(Refusal.UNDECODABLE, f"not an lcmt_panda_command ({type(e).__name__}: {e})")
        if msg.num_joint_torque != NUM_JOINTS or len(msg.joint_torque) != NUM_JOINTS:
            return None, Refused(Refusal.JOINT_COUNT, f"{msg.num_joint_torque} torques, allowed {NUM_JOINTS}")
        if msg.control_mode_expected != TORQUE_MODE:
            return None, Refused(Refusal.CONTROL_MODE, f"{msg.control_mode_expected}, allowed {TORQUE_MODE} (torque)")
        tau = np.asarray(msg.joint_torque, float)
        for i, (x, limit) in enumerate(zip(tau, self.effort_limits)):
            if not math.isfinite(x):
                return None, Refused(Refusal.NOT_FINITE, f"joint_torque[{i}] ({JOINT_NAMES[i]}) is {x}")
            if abs(x) > limit:
                return None, Refused(Refusal.OVER_THE_LIMIT, f"joint_torque[{i}] ({JOINT_NAMES[i]}) = {x:.3f} N m, "
                                     f"allowed |tau| <= {limit:.3f} N m (the drive's limit)")
        if self.last_utime is not None and msg.utime == self.last_utime:
            if np.array_equal(tau, self.last_tau):
                return None, Refused(Refusal.RESENT, f"{msg.utime} us, the last applied command again")
            return None, Refused(Refusal.REPEATED_UTIME, f"{msg.utime} us is the last applied command's, with other "
                                 "torques (a second controller)")
        if self.last_utime is not None and msg.utime < self.last_utime:
            return None, Refused(Refusal.STALE_UTIME, f"{msg.utime} us is older than the last applied command's "
                                 f"{self.last_utime} us")
        if newest is not None and msg.utime > newest:
            return None, Refused(Refusal.FUTURE_UTIME, f"{msg.utime} us, the newest status is of {newest} us")
        if expected is not None and msg.utime != expected:
            return None, Refused(Refusal.UNEXPECTED_UTIME, f"{msg.utime} us, the arm waits for the command of "
                                 f"{expected} us")
        self.last_utime, self.last_tau = msg.utime, tau
        return tau, None
