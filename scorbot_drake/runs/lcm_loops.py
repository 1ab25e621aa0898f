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
from ..common.checks import ScenarioError
from ..station.wire import (
    CommandGate,
    LinkFailure,
    channels,
    command_message,
    force_torque_message,
    status_message,
    status_problem,
    utime_of,
    wrench_of,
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
    message comes. `close` (or a `with` block) gives the socket back."""

    def __init__(self, url: str, suffix: str, reads: tuple[str, ...]):
        try:
            self.bus = lcm.LCM(url)
        except (OSError, RuntimeError) as e:  # the lcm package raises RuntimeError("Couldn't create LCM")
            raise ScenarioError(f"hardware.lcm_url = {url!r}: LCM could not open it ({e}); allowed "
                                "udpm://GROUP:PORT?ttl=N with a multicast group and a route to it, memq://, "
                                "tcpq://HOST:PORT") from None
        self.channels = channels(suffix)
        self.inbox = {key: deque() for key in reads}
        self._subscriptions = [self.bus.subscribe(self.channels[key], _queue_into(self.inbox[key])) for key in reads]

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

    def close(self) -> None:
        for subscription in self._subscriptions:
            self.bus.unsubscribe(subscription)
        self._subscriptions = []
        self.bus = None

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _queue_into(inbox: deque):
    """A subscription's handler: (arrival, data) onto inbox (not onto the Link, so that the bus
    holds no reference back to it and a Link goes with its last user)."""
    return lambda channel, data: inbox.append((time.perf_counter(), data))


@dataclass
class ArmStats:
    """What the arm's loop measured."""

    round_trip: list = field(default_factory=list)
    """Each applied command's time from its status's publication to its arrival [s] (wall)."""
    published: int = 0
    """The samples published that a command was due for."""
    on_time: int = 0
    late: int = 0
    deadline_misses: int = 0
    refused: dict = field(default_factory=dict)
    """The refused commands by reason (the gate's count)."""
    step_cost: float = 0.0
    """A running upper estimate of the wall time of the arm's step [s]: how early real time stops
    waiting for a command."""


class _Recent(dict):
    """A dict that keeps its `size` newest keys or more (the loops' utime -> wall time, torques):
    past twice that, it is cut back to the newest `size` at once (no cost in the other periods)."""

    def __init__(self, size: int = 4096):
        super().__init__()
        self.size = size

    def __setitem__(self, key, value) -> None:
        super().__setitem__(key, value)
        if len(self) > 2 * self.size:
            newest = list(self.items())[-self.size:]
            self.clear()
            self.update(newest)


def arm_loop(arm, link: Link, n: int, samples: WireSamples, stats: ArmStats, effort_limits, watchdog: float,
             realtime: bool = False, rate: float = 1.0, say=None, stop=None) -> None:
    """Runs n periods of arm (split.ArmSide) over link, then publishes sample n; samples gathers
    what went over the wire, stats what the loop measured (both kept when it stops early).
    Raises LinkFailure on the watchdog or a second controller (the arm stays where it stopped),
    KeyboardInterrupt when stop (runs/stops.StopRequest) is requested."""
    say = say or _to_stderr
    gate = CommandGate(np.asarray(effort_limits, float))
    stats.refused = gate.rejected
    sent = _Recent()  # utime -> the wall time its status went out
    tau_last, t_good, wall0 = np.zeros(NUM_JOINTS), None, None
    wait = _Waiting(link, gate, sent, stats, say, watchdog, stop)
    for k in range(n):
        if stop is not None and stop.requested:
            raise KeyboardInterrupt
        t = arm.t
        sample = arm.status()
        if realtime and wall0 is not None:
            _sleep_until(wall0 + k * arm.period / rate)
        _publish(link, t, sample)
        utime = utime_of(t)
        sent[utime] = time.perf_counter()
        stats.published += 1
        if k == 0 or not realtime:  # lockstep, and the first sample of real time: wait for its command
            tau, t_good = wait.command(utime, t_good, resend=(lambda: _publish(link, t, sample)) if k == 0 else None)
            stats.on_time += 1
            if wall0 is None and realtime:
                wall0 = time.perf_counter() - arm.period / rate
        else:
            until = wall0 + (k + 1) * arm.period / rate - 1.2 * stats.step_cost
            tau, t_good = wait.newest(utime, until, t_good, tau_last)
        tau_last = tau
        started = time.perf_counter()
        arm.apply(tau)
        stats.step_cost = max(0.9 * stats.step_cost, time.perf_counter() - started)
        samples.add(t, sample[0], sample[1], tau, arm.measured_torque)
        if realtime and time.perf_counter() > wall0 + (k + 1) * arm.period / rate:
            stats.deadline_misses += 1
    _publish(link, arm.t, arm.status())  # the last sample: what the drive applied over the last period


def _publish(link, t, sample) -> None:
    """Sample (state, wrench at D in D, torque applied, torque measured) of time t: the
    force-torque message, then the status."""
    state, wrench, applied, measured = sample
    link.publish("force_torque", force_torque_message(t, wrench))
    link.publish("status", status_message(t, state[:NUM_JOINTS], state[NUM_JOINTS:], measured, applied))


def _to_stderr(line: str) -> None:
    print(line, file=sys.stderr)


def _sleep_until(wall: float) -> None:
    while (left := wall - time.perf_counter()) > 0:
        time.sleep(left if left > 0.002 else 0.0)


@dataclass
class _Waiting:
    """The arm's waits for a command: the gate, the watchdog, the second controller's check."""

    link: Link
    gate: CommandGate
    sent: dict
    stats: ArmStats
    say: object
    watchdog: float
    stop: object = None
    last_applied: np.ndarray | None = None
    """The torques of the last command applied (the one of gate.last_utime)."""

    def _take(self, expected, newest):
        """The next valid command in the inbox, (tau, utime, arrival), or None; refused ones are
        said and counted, a second controller raises."""
        inbox = self.link.inbox["command"]
        while inbox:
            arrival, data = inbox.popleft()
            tau, why = self.gate.check(data, expected_utime=expected, newest_utime=newest)
            if why is None:
                utime = self.gate.last_utime
                if self.last_applied is not None:  # the first one waited for the controller to start
                    self.stats.round_trip.append(arrival - self.sent.get(utime, arrival))
                self.last_applied = tau
                return tau, utime, arrival
            if why.startswith("repeated utime"):
                other = np.asarray(lcmt_panda_command.decode(data).joint_torque, float)
                if not np.array_equal(other, self.last_applied):
                    raise LinkFailure(f"a second controller: two commands stamped {self.gate.last_utime} us with other "
                                      f"torques came on {self.link.channels['command']}; the arm takes neither any "
                                      "more and stops")
            self.say(f"command refused: {why}")
        return None

    def _stopped(self) -> None:
        if self.stop is not None and self.stop.requested:
            raise KeyboardInterrupt

    def command(self, utime, t_good, resend=None):
        """Lockstep: waits for the command stamped utime, up to the watchdog time after its
        status went out (t_good None: STARTUP, the controller's start); (tau, its arrival)."""
        start = time.perf_counter()
        limit = start + STARTUP if t_good is None else max(t_good, self.sent.get(utime, start)) + self.watchdog
        next_resend, drained = start + 0.1, False
        while True:
            got = self._take(utime, utime)
            if got is not None:
                return got[0], got[2]
            now = time.perf_counter()
            if now >= limit and not drained:  # what came while this side itself was busy counts, once
                drained = True
                self.link.pending()
                continue
            if now >= limit:
                if t_good is None:
                    raise LinkFailure(f"no controller answered on {self.link.channels['command']} within "
                                      f"{STARTUP:.0f} s")
                raise LinkFailure(f"watchdog: no valid command for {now - limit + self.watchdog:.3f} s after the "
                                  f"status of {utime} us went out (hardware.watchdog = {self.watchdog:g} s)")
            self._stopped()
            if resend is not None and now >= next_resend:  # the controller may not have listened yet
                resend()
                next_resend = now + 0.1
            self.link.wait(min(limit - now, 0.1))

    def newest(self, utime, until, t_good, tau_last):
        """Real time: the newest valid command that comes before `until` (wall), else the last
        one; counts it on time (stamped utime) or late (an older sample's); (tau, t_good)."""
        tau, drained = tau_last, False
        while True:
            got = self._take(None, utime)
            if got is not None:
                tau, stamped, t_good = got
                if stamped == utime:
                    self.stats.on_time += 1
                    return tau, t_good
                self.stats.late += 1
                continue
            now = time.perf_counter()
            if now - t_good > self.watchdog and not drained:  # what came while the arm was busy counts, once
                drained = True
                self.link.pending()
                continue
            if now - t_good > self.watchdog:
                raise LinkFailure(f"watchdog: no valid command for {now - t_good:.3f} s "
                                  f"(hardware.watchdog = {self.watchdog:g} s)")
            if now >= until:  # the step's own time left
                return tau, t_good
            self._stopped()
            self.link.wait(min(until - now, t_good + self.watchdog - now))


def controller_loop(side, link: Link, n: int, station_timeout: float = 1.0, say=None, stop=None) -> int:
    """Answers the arm's samples over link with side (split.ControllerSide) up to sample n - 1, the
    newest that has come each time (in lockstep, each in turn; in real time, one that fell
    behind skips to the present, holding its last sample over the periods it missed); returns
    n. A status that is not one of this run's samples (status_problem) is refused in one line;
    one whose force-torque message does not come is passed over once a later one is complete.
    Raises LinkFailure when the arm goes quiet (station_timeout, or STARTUP before its first
    status) or another controller publishes on the command channel, KeyboardInterrupt when stop
    is requested."""
    say = say or _to_stderr
    period_us = round(side.period * 1e6)
    mine = _Recent(1024)  # what this side sent and has not heard back, to tell another controller's from its own
    wrenches, pending = _Recent(), deque()  # a status waits in pending for its force-torque message
    answered = -1
    limit = time.perf_counter() + STARTUP
    while answered < n - 1:
        if stop is not None and stop.requested:
            raise KeyboardInterrupt
        _hear_back(link, mine)
        _gather(link, wrenches, pending, period_us, answered, n, say)
        complete = [i for i, msg in enumerate(pending) if msg.utime in wrenches]
        if complete:  # the newest only: a controller that fell behind skips to the present (real time)
            for _ in range(complete[-1]):
                wrenches.pop(pending.popleft().utime, None)
            msg = pending.popleft()
            k = msg.utime // period_us
            state = np.concatenate([msg.joint_position, msg.joint_velocity])
            tau = side.answer(k, state, wrenches.pop(msg.utime))
            data = link.publish("command", command_message(msg.utime, tau))
            mine[data] = mine.get(data, 0) + 1
            answered = k
            limit = time.perf_counter() + station_timeout
            pending = deque(m for m in pending if m.utime // period_us > answered)
        now = time.perf_counter()
        if now >= limit:
            if pending:
                raise LinkFailure(f"the status of {pending[0].utime} us came without its force-torque message "
                                  f"(timestamp {pending[0].utime}) on {link.channels['force_torque']} within "
                                  f"{station_timeout if answered >= 0 else STARTUP:g} s")
            if answered < 0:
                raise LinkFailure(f"no station published on {link.channels['status']} within {STARTUP:.0f} s")
            raise LinkFailure(f"the station stopped: no status on {link.channels['status']} for {station_timeout:g} s "
                              f"after sample {answered}")
        link.wait(min(limit - now, 0.1))
    return answered + 1


def _hear_back(link: Link, mine: dict) -> None:
    """The commands heard on the command channel, each one of this side's (counted down in
    mine) or another controller's (LinkFailure)."""
    while link.inbox["command"]:
        _, data = link.inbox["command"].popleft()
        if not mine.get(data):  # two copies of one controller send the same bytes: each is counted
            stamp = lcmt_panda_command.decode(data).utime
            raise LinkFailure(f"another controller publishes on {link.channels['command']} (a command stamped "
                              f"{stamp} us that this one did not send): refusing to run beside it")
        mine[data] -= 1
        if not mine[data]:
            del mine[data]


def _gather(link: Link, wrenches: dict, pending: deque, period_us: int, answered: int, n: int, say) -> None:
    """The force-torque messages into wrenches (by timestamp); the statuses of samples after the
    one answered into pending, once each, a malformed one refused in one line."""
    for msg in _decoded(link, "force_torque", lcmt_force_torque, "force-torque message", say):
        wrenches[msg.timestamp] = wrench_of(msg)
    for msg in _decoded(link, "status", lcmt_panda_status, "status", say):
        why = status_problem(msg, period_us, last=n - 1)
        if why is not None:
            say(f"status refused: {why}")
        elif msg.utime // period_us > answered and all(m.utime != msg.utime for m in pending):  # not sent again
            pending.append(msg)


def _decoded(link: Link, key: str, kind, what: str, say) -> list:
    """The messages queued on key, decoded as kind, the queue emptied; bytes that are not one
    refused in one line."""
    out = []
    for _, data in link.inbox[key]:
        try:
            out.append(kind.decode(data))
        except ValueError as e:
            say(f"{what} refused: undecodable: not an {kind.__name__} ({e})")
    link.inbox[key].clear()
    return out


__all__ = ["ArmStats", "Link", "arm_loop", "controller_loop", "without_gc_pauses"]
