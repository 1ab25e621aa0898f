"""The loops that carry the samples over LCM (wire.py): the arm's (`arm_loop`) and the
controller's (`controller_loop`), each around its side of split.py.

The wire is read with the `lcm` package's LCM, whose subscriptions queue every message (Drake's
DrakeLcm keeps one pending message per subscription: drake#15234), and waited on with select, so
that a wait ends when a message comes, not at a poll's tick.

Lockstep: the arm publishes sample k and waits for the command stamped t_k before it advances;
a split run is then as deterministic as one process. Real time: the arm keeps the wall clock (at
`rate` times real time), publishes sample k at its time, and applies at t_k+1 the newest command
it has; it counts the commands that came within their period, late, or never, and its own steps
that overran. Both: the watchdog (no valid command for `watchdog` seconds) and a second
controller end the run through LinkFailure, which the caller turns into a safe stop.
"""

from __future__ import annotations

import contextlib
import gc
import select
import sys
import time
from collections import deque
from dataclasses import dataclass, field

import lcm
import numpy as np
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status

from ..common.arm import NUM_JOINTS
from ..station.wire import (
    CommandGate,
    LinkFailure,
    channels,
    command_message,
    force_torque_message,
    status_message,
    utime_of,
)
from .wire_log import WireSamples

STARTUP = 60.0
"""How long [s] each side waits for the other to appear (a controller's process builds its
diagram first)."""


@contextlib.contextmanager
def without_gc_pauses():
    """The cyclic garbage collector off while a loop runs (its pauses, tens of ms in a process
    holding Drake and numba, would trip the watchdog); what the loop allocates is freed by
    reference counting. The heap built before is frozen, so the collection after is short."""
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
        gc.unfreeze()


class Link:
    """One side's LCM: its channels, a queue per channel it reads, and waits that end when a
    message comes."""

    def __init__(self, url: str, suffix: str, reads: tuple[str, ...]):
        try:
            self.bus = lcm.LCM(url)
        except OSError as e:
            raise LinkFailure(f"hardware.lcm_url = {url!r}: LCM could not open it ({e})") from None
        self.channels = channels(suffix)
        self.inbox = {key: deque() for key in reads}
        for key in reads:
            self.bus.subscribe(self.channels[key], lambda channel, data, key=key: self.inbox[key].append(
                (time.perf_counter(), data)))

    def publish(self, key: str, message) -> bytes:
        data = message.encode()
        self.bus.publish(self.channels[key], data)
        return data

    def pending(self) -> bool:
        """Handles what has come without waiting; whether anything did."""
        ready, _, _ = select.select([self.bus.fileno()], [], [], 0.0)
        if ready:
            self.wait(0.0)
        return bool(ready)

    def wait(self, seconds: float) -> None:
        """Handles what has come, waiting up to seconds for the first message."""
        ready, _, _ = select.select([self.bus.fileno()], [], [], max(0.0, seconds))
        while ready:
            self.bus.handle()
            ready, _, _ = select.select([self.bus.fileno()], [], [], 0.0)


@dataclass
class ArmStats:
    """What the arm's loop measured."""

    round_trip: list = field(default_factory=list)
    """Each applied command's time from its status's publication to its arrival [s] (wall)."""
    on_time: int = 0
    late: int = 0
    deadline_misses: int = 0
    lines: list = field(default_factory=list)
    """One line per refused command."""
    refused: dict = field(default_factory=dict)
    """The refused commands by reason (the gate's count)."""
    step_cost: float = 0.0
    """A running upper estimate of the wall time of the arm's step [s]: how early real time stops
    waiting for a command."""


def arm_loop(arm, link: Link, n: int, samples: WireSamples, stats: ArmStats, effort_limits, watchdog: float,
             realtime: bool = False, rate: float = 1.0, say=None, stop=None) -> None:
    """Runs n periods of arm (split.ArmSide) over link, then publishes sample n; samples gathers
    what went over the wire, stats what the loop measured (both kept when it stops early).
    Raises LinkFailure on the watchdog or a second controller (the arm stays where it stopped),
    KeyboardInterrupt when stop (runs/stops.StopRequest) is requested."""
    say = say or (lambda line: print(line, file=sys.stderr))
    gate = CommandGate(np.asarray(effort_limits, float))
    stats.refused = gate.rejected
    applied = {}  # utime -> the torques applied for it (a second controller sends others)
    sent = {}  # utime -> the wall time its status went out
    tau_last, t_good, wall0 = np.zeros(NUM_JOINTS), None, None
    for k in range(n):
        if stop is not None and stop.requested:
            raise KeyboardInterrupt
        t = arm.t
        state, wrench, torque = arm.status()
        if realtime and wall0 is not None:
            _sleep_until(wall0 + k * arm.period / rate)
        link.publish("force_torque", force_torque_message(t, wrench))
        link.publish("status", status_message(t, state[:NUM_JOINTS], state[NUM_JOINTS:], torque, torque))
        utime = utime_of(t)
        sent[utime] = time.perf_counter()
        if k == 0 or not realtime:  # lockstep, and the first sample of real time: wait for its command
            tau, t_good = _await_command(link, gate, utime, t_good, watchdog, applied, sent, stats, say,
                                         resend=(lambda: _publish_again(link, t, state, wrench, torque)) if k == 0 else None)
            stats.on_time += 1
            if wall0 is None and realtime:
                wall0 = time.perf_counter() - arm.period / rate
        else:
            until = wall0 + (k + 1) * arm.period / rate - 1.2 * stats.step_cost
            tau, t_good = _newest_command(link, gate, utime, until, t_good, watchdog, tau_last, applied, sent,
                                          stats, say)
        tau_last = tau
        samples.add(t, state, wrench, tau)
        started = time.perf_counter()
        arm.apply(tau)
        stats.step_cost = max(0.9 * stats.step_cost, time.perf_counter() - started)
        if realtime and time.perf_counter() > wall0 + (k + 1) * arm.period / rate:
            stats.deadline_misses += 1
    state, wrench, torque = arm.status()  # the last sample: what the drive applied over the last period
    _publish_again(link, arm.t, state, wrench, torque)


def _publish_again(link, t, state, wrench, torque) -> None:
    link.publish("force_torque", force_torque_message(t, wrench))
    link.publish("status", status_message(t, state[:NUM_JOINTS], state[NUM_JOINTS:], torque, torque))


def _sleep_until(wall: float) -> None:
    while (left := wall - time.perf_counter()) > 0:
        time.sleep(left if left > 0.002 else 0.0)


def _take(link, gate, expected, applied, sent, stats, say):
    """The next valid command in the inbox, (tau, utime, arrival), or None; refused ones are said
    and counted, a second controller raises."""
    while link.inbox["command"]:
        arrival, data = link.inbox["command"].popleft()
        tau, why = gate.check(data, expected_utime=expected)
        if why is None:
            utime = gate.last_utime
            applied[utime] = tau
            if len(applied) > 1:  # the first one waited for the controller to start
                stats.round_trip.append(arrival - sent.get(utime, arrival))
            return tau, utime, arrival
        if why.startswith("repeated utime"):
            other = np.asarray(lcmt_panda_command.decode(data).joint_torque, float)
            if not np.array_equal(other, applied.get(gate.last_utime, other)):
                raise LinkFailure(f"a second controller: two commands stamped {gate.last_utime} us with other torques "
                                  f"came on {link.channels['command']}; the arm takes neither any more and stops")
        stats.lines.append(why)
        say(f"command refused: {why}")
    return None


def _await_command(link, gate, utime, t_good, watchdog, applied, sent, stats, say, resend=None):
    """Lockstep: waits for the command stamped utime, up to watchdog past the last valid one
    (t_good; None: STARTUP from now, the controller's start)."""
    start = time.perf_counter()
    limit = start + STARTUP if t_good is None else t_good + watchdog
    next_resend = start + 0.1
    while True:
        got = _take(link, gate, utime, applied, sent, stats, say)
        if got is not None:
            return got[0], got[2]
        now = time.perf_counter()
        if now >= limit and link.pending():  # what came while this side itself was busy counts
            continue
        if now >= limit:
            if t_good is None:
                raise LinkFailure(f"no controller answered on {link.channels['command']} within {STARTUP:.0f} s")
            raise LinkFailure(f"watchdog: no valid command for {now - t_good:.3f} s (hardware.watchdog = {watchdog:g} s), "
                              f"waiting for the command of {utime} us")
        if resend is not None and now >= next_resend:  # the controller may not have listened yet
            resend()
            next_resend = now + 0.1
        link.wait(min(limit - now, 0.1))


def _newest_command(link, gate, utime, until, t_good, watchdog, tau_last, applied, sent, stats, say):
    """Real time: the newest valid command that comes before `until` (wall), else the last one;
    counts it on time (stamped utime) or late (an older sample's)."""
    tau = tau_last
    while True:
        got = _take(link, gate, None, applied, sent, stats, say)
        if got is not None:
            tau, stamped, t_good = got
            if stamped == utime:
                stats.on_time += 1
                return tau, t_good
            stats.late += 1
            continue
        now = time.perf_counter()
        if now - t_good > watchdog and link.pending():  # what came while this side itself was busy counts
            continue
        if now - t_good > watchdog:
            raise LinkFailure(f"watchdog: no valid command for {now - t_good:.3f} s (hardware.watchdog = {watchdog:g} s)")
        if now >= until:  # the step's own time left
            return tau, t_good
        link.wait(min(until - now, t_good + watchdog - now))


def controller_loop(side, link: Link, n: int, station_timeout: float = 1.0, say=None) -> int:
    """Answers the arm's samples over link with side (split.ControllerSide) up to sample n - 1, the
    newest that has come each time (in lockstep, each in turn; in real time, one that fell
    behind skips to the present, holding its last sample over the periods it missed); returns
    n. Raises LinkFailure when the arm goes quiet (station_timeout, or STARTUP before its
    first status) or another controller publishes on the command channel."""
    mine = deque(maxlen=64)  # what this side sent, to tell another controller's commands from its own
    wrenches, pending = {}, deque()  # a status waits here for its force-torque message
    answered = -1
    limit = time.perf_counter() + STARTUP
    while answered < n - 1:
        while link.inbox["command"]:
            _, data = link.inbox["command"].popleft()
            if data not in mine:
                stamp = lcmt_panda_command.decode(data).utime
                raise LinkFailure(f"another controller publishes on {link.channels['command']} (a command stamped "
                                  f"{stamp} us that this one did not send): refusing to run beside it")
        for _, data in list(link.inbox["force_torque"]):
            msg = lcmt_force_torque.decode(data)
            wrenches[msg.timestamp] = np.array([msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz])
        link.inbox["force_torque"].clear()
        pending.extend(lcmt_panda_status.decode(data) for _, data in link.inbox["status"])
        link.inbox["status"].clear()
        ready = []  # the statuses whose force-torque message has come, in order
        while pending and (pending[0].utime in wrenches or round(pending[0].utime / (side.period * 1e6)) <= answered):
            ready.append(pending.popleft())
        ready = [msg for msg in ready if round(msg.utime / (side.period * 1e6)) > answered]  # not a status sent again
        if ready:  # the newest only: a controller that fell behind skips to the present (real time)
            msg = ready[-1]
            k = round(msg.utime / (side.period * 1e6))
            state = np.concatenate([msg.joint_position, msg.joint_velocity])
            tau = side.answer(k, state, wrenches.pop(msg.utime))
            mine.append(link.publish("command", command_message(msg.utime, tau)))
            answered = k
            limit = time.perf_counter() + station_timeout
            for old in ready[:-1]:
                wrenches.pop(old.utime, None)
        now = time.perf_counter()
        if now >= limit:
            if answered < 0:
                raise LinkFailure(f"no station published on {link.channels['status']} within {STARTUP:.0f} s")
            raise LinkFailure(f"the station stopped: no status on {link.channels['status']} for {station_timeout:g} s "
                              f"after sample {answered}")
        link.wait(limit - now)
    return answered + 1


__all__ = ["ArmStats", "Link", "arm_loop", "controller_loop", "without_gc_pauses"]
