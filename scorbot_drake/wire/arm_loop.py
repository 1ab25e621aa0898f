"""The arm's loop over LCM (`arm_loop`), around the arm's side of sides.py (ArmSide).

In each period the arm publishes sample k, steps its plant to t_k+1 (the step that sample k's
command does not enter: sides.py), then waits for that command and latches it. Lockstep: it waits
for the command stamped t_k however long it takes (up to the watchdog); a split run is then as
deterministic as one process. Real time: the arm keeps its clock (at `rate` times real time),
publishes sample k at its time and latches the newest command that came before sample k+1's
time; it counts the commands that came within their period, late, or never, its own periods
that overran, and the machine's pauses (StationClock: a pause of the arm's own process is not
blamed on the controller). Both: the watchdog (no valid command for `watchdog` seconds of the
arm's clock) and a second controller end the run through LinkFailure, which the caller turns
into a safe stop.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field

import numpy as np

from ..common.arm import NUM_JOINTS
from .handshake import HELLO_EVERY, HELLO_WAIT, end_line
from .link import STARTUP, Link, Recent, to_stderr
from .log import WireSamples
from .messages import (
    CommandGate,
    NoController,
    PeerStopped,
    Refusal,
    SecondController,
    WatchdogExpired,
    force_torque_message,
    status_message,
    utime_of,
)


@dataclass
class ArmStats:
    """What the arm's loop measured."""

    round_trip: list = field(default_factory=list)
    """Each applied command's round trip [s] (wall): from just before its sample's first message
    (the force-torque message, then the status) went out to the moment the arm's loop read the
    command off the socket. The arm reads while it waits, so a command that came while it was
    stepping counts from when the step ended."""
    published: int = 0
    """The samples published that a command was due for."""
    on_time: int = 0
    late: int = 0
    deadline_misses: int = 0
    """Real time: the periods whose own work (the plant's step, the latch) ended after the next
    sample's time (the machine's pauses not counted: `pauses`)."""
    refused: dict = field(default_factory=dict)
    """The refused commands by reason (the gate's count)."""
    gate: object = None
    """The arm's CommandGate (its count of the commands sent again)."""
    statuses_resent: int = 0
    """Lockstep: the samples published again because their command had not come (RESEND_AFTER)."""
    step: list = field(default_factory=list)
    """The wall time of each period's plant step [s]."""
    pauses: list = field(default_factory=list)
    """The machine's pauses [s]: the gaps in which the arm's own loop did not run (StationClock)."""
    slips: list = field(default_factory=list)
    """Real time: how far [s] the arm's clock moved on after a period whose work overran by more
    than half a period (StationClock.sleep_until)."""


class StationClock:
    """The arm's clock: the wall clock less the machine's pauses. A gap between two of the loop's
    readings longer than the wait it asked for (`allow`) by more than `pause` seconds is a time
    in which the arm's own process did not run (the whole machine paused, or this process was
    not scheduled): it is counted and taken out, so the watchdog counts only the time the arm
    ran, and real time's deadlines move on by the gap instead of being missed in a burst."""

    def __init__(self, pause: float, pauses: list, slips: list | None = None):
        self.pause, self.pauses, self.shifted = float(pause), pauses, 0.0
        self.slips = [] if slips is None else slips
        self._last, self._allowed = time.perf_counter(), 0.0

    def now(self) -> float:
        wall = time.perf_counter()
        gap = wall - self._last - self._allowed
        if gap > self.pause:
            self.pauses.append(gap)
            self.shifted += gap
        self._last, self._allowed = wall, 0.0
        return wall - self.shifted

    def allow(self, seconds: float) -> None:
        """The loop is about to wait up to seconds: not a pause."""
        self._allowed += max(0.0, seconds)

    def sleep_until(self, t: float, late: float) -> None:
        """Until the clock reads t: sleeping, then polling the last 2 ms (a sleep may wake late).
        Past t by more than `late` seconds, the clock moves on by the lateness, so real time does
        not catch up in a burst of short periods that no controller could answer: a wake-up that
        late is a pause of the machine (`pauses`); a period whose own work ran past t (a
        deadline missed) is a slip of the arm's clock (`slips`)."""
        slept = False
        while (left := t - self.now()) > 0:
            self.allow(left)
            time.sleep(left - 0.002 if left > 0.003 else 0.0)
            slept = True
        if (behind := self.now() - t) > late:
            (self.pauses if slept else self.slips).append(behind)
            self.shifted += behind


RESEND_AFTER = 0.005
"""Lockstep: the arm publishes its sample again when its command has not come within this many
seconds (a datagram lost either way), well past a controller's usual answer (0.2-0.5 ms here)
and short enough that a lost datagram per hundred costs a few percent of the run's time."""

LATCH_MARGIN = 1e-4
"""Real time: how long [s] before the next sample's time the arm stops waiting for a command,
for its latch and its record (about 20 us here): a command that does not come is then missing,
not also a deadline missed."""


POLL_TAIL = 3e-4
"""Real time: the arm polls its socket over the last this many seconds before a deadline rather
than sleeping on it (a sleeping process here wakes 0.1-0.2 ms late, and more under load)."""


def pause_threshold(watchdog: float) -> float:
    """A gap in the arm's own loop longer than this [s] is a pause of the machine: a quarter of
    the watchdog (5 ms by default), past every wake-up latency seen on a loaded machine here and
    well short of the watchdog."""
    return watchdog / 4


def arm_loop(arm, link: Link, n: int, samples: WireSamples, stats: ArmStats, effort_limits, watchdog: float,
             realtime: bool = False, rate: float = 1.0, say=None, stop=None, peer=None,
             startup: float = STARTUP) -> None:
    """Runs n periods of arm (sides.ArmSide) over link, then publishes sample n; samples gathers
    what went over the wire, stats what the loop measured (both kept when it stops early).
    Each period publishes sample k, steps the plant (which sample k's command does not enter:
    sides.py), then waits for the command, so the arm's step and the controller's run side by
    side. peer (handshake.Peer): the arm's hello goes out with sample 0, the controller's is
    checked before its first command is applied (Mismatch), and the controller's end message
    ends the run (PeerStopped). Raises LinkFailure on the watchdog or a second controller (the
    arm stays where it stopped), KeyboardInterrupt when stop (runs/stops.StopRequest) is
    requested."""
    say = say or to_stderr
    gate = CommandGate(np.asarray(effort_limits, float))
    stats.refused, stats.gate = gate.rejected, gate
    clock = StationClock(pause_threshold(watchdog), stats.pauses, stats.slips)
    sent = Recent()  # utime -> the wall time its sample went out
    wait = _Waiting(link, gate, sent, stats, say, watchdog, clock, stop,
                    watchdog_key="hardware.watchdog" if realtime else "hardware.lockstep_watchdog", peer=peer,
                    startup=startup)
    period = arm.period / rate if realtime else arm.period  # of wall clock
    tau_last, t_good, start = np.zeros(NUM_JOINTS), None, None
    for k in range(n):
        if stop is not None and stop.requested:
            raise KeyboardInterrupt
        t = arm.t
        sample = arm.status()
        if start is not None:
            clock.sleep_until(start + k * period, late=period / 2)
        utime = utime_of(t)
        sent[utime] = time.perf_counter()
        if k == 0 and peer is not None:
            peer.hello()
        _publish(link, t, sample)
        stats.published += 1
        stepped = clock.now()
        clock.allow(arm.period)  # a step may take up to its own period (more plant steps in a longer one)
        arm.step()
        stats.step.append(clock.now() - stepped)
        if k == 0 or not realtime:  # lockstep, and the first sample of real time: wait for its command
            resend = functools.partial(_publish, link, t, sample, peer if k == 0 else None)
            tau, t_good = wait.command(utime, t_good, resend=resend)
            stats.on_time += 1
            if k == 0:
                wait.hello_heard()
                t_good = clock.now()  # a wait for a hello that did not come is not the controller's silence
            if start is None and realtime:
                start = clock.now() - period  # sample 1 goes out now
        else:
            tau, t_good = wait.newest(utime, start + (k + 1) * period - LATCH_MARGIN, t_good, tau_last)
        tau_last = tau
        arm.latch(tau)
        samples.add(t, sample[0], sample[1], tau, arm.measured_torque)
        if realtime and clock.now() > start + (k + 1) * period:
            stats.deadline_misses += 1
    _publish(link, arm.t, arm.status())  # the last sample: it reports the last command as the drive took it


def _publish(link, t, sample, peer=None) -> None:
    """Sample (state, wrench at D in D, torque applied, torque measured) of time t: the
    force-torque message, then the status (after peer's hello, if given)."""
    if peer is not None:
        peer.hello()
    state, wrench, applied, measured = sample
    link.publish("force_torque", force_torque_message(t, wrench))
    link.publish("status", status_message(t, state[:NUM_JOINTS], state[NUM_JOINTS:], measured, applied))


@dataclass
class _Waiting:
    """The arm's waits for a command: the gate, the watchdog (on the arm's clock), the second
    controller's check."""

    link: Link
    gate: CommandGate
    sent: dict
    stats: ArmStats
    say: object
    watchdog: float
    clock: StationClock
    stop: object = None
    watchdog_key: str = "hardware.watchdog"
    peer: object = None
    """The handshake (handshake.Peer), or None: no hello, no end message heard."""
    startup: float = STARTUP
    """How long [s] the first sample waits for a controller's first command."""
    started: bool = False
    """Whether a command has been applied (the first one waited for the controller to start: no
    round trip)."""

    def _take(self, expected, newest):
        """The next valid command in the inbox, (tau, utime), or None; one sent again is counted
        (the gate), refused ones are said and counted, a second controller raises, as do the
        controller's hello that differs (before the first command) and its end message."""
        if self.peer is not None and (end := self.peer.hear()) is not None:
            raise PeerStopped(end_line(end))
        inbox = self.link.inbox["command"]
        while inbox:
            arrival, data = inbox.popleft()
            tau, why = self.gate.check(data, expected_utime=expected, newest_utime=newest)
            if why is None:
                utime = self.gate.last_utime
                if self.started:
                    self.stats.round_trip.append(arrival - self.sent.get(utime, arrival))
                self.started = True
                return tau, utime
            if why.reason is Refusal.RESENT:
                continue
            if why.reason is Refusal.REPEATED_UTIME:
                raise SecondController(f"a second controller: two commands stamped {self.gate.last_utime} us with "
                                       f"other torques came on {self.link.channels['command']}; the arm takes neither "
                                       "any more and stops")
            self.say(f"command refused: {why}")
        return None

    def _stopped(self) -> None:
        if self.stop is not None and self.stop.requested:
            raise KeyboardInterrupt

    def _wait(self, seconds: float) -> None:
        self.clock.allow(seconds)
        self.link.wait(seconds)

    def command(self, utime, t_good, resend):
        """Lockstep: waits for the command stamped utime, up to the watchdog time on the arm's
        clock after the wait began (its status out, the arm stepped) or the last good command
        came, whichever is later (t_good None: `startup`, the controller's start); sends its sample
        again (`resend`) every RESEND_AFTER s meanwhile (every 0.1 s before the first command:
        the controller may not listen yet), so that a lost datagram costs a wait, not the run;
        (tau, the clock when it was read)."""
        start = self.clock.now()
        limit = start + self.startup if t_good is None else max(t_good, start) + self.watchdog
        every = 0.1 if t_good is None else RESEND_AFTER
        next_resend, drained = start + every, False
        while True:
            got = self._take(utime, utime)
            now = self.clock.now()
            if got is not None:
                return got[0], now
            if now >= limit and not drained:  # what came while this side itself was busy counts, once
                drained = True
                self.link.pending()
                continue
            if now >= limit:
                if t_good is None:
                    raise NoController(f"no controller answered on {self.link.channels['command']} within "
                                       f"{self.startup:g} s (station --controller-timeout)")
                raise WatchdogExpired(f"watchdog: no valid command for {now - limit + self.watchdog:.3f} s after the "
                                      f"status of {utime} us went out ({self.watchdog_key} = {self.watchdog:g} s)")
            self._stopped()
            if now >= next_resend:
                resend()
                self.stats.statuses_resent += t_good is not None
                next_resend = now + every
            self._wait(min(limit - now, next_resend - now))

    def hello_heard(self) -> None:
        """After the first command: the controller's hello, if it has not come, waited for up to
        HELLO_WAIT (the arm's hello said again every HELLO_EVERY), then gone on without."""
        if self.peer is None or self.peer.theirs is not None:
            return
        start = next_hello = self.clock.now()
        while self.peer.theirs is None and (now := self.clock.now()) < start + HELLO_WAIT:
            if (end := self.peer.hear()) is not None:
                raise PeerStopped(end_line(end))
            if now >= next_hello:
                self.peer.hello()
                next_hello = now + HELLO_EVERY
            self._wait(min(next_hello, start + HELLO_WAIT) - now)
        self.peer.give_up()

    def newest(self, utime, until, t_good, tau_last):
        """Real time: the newest valid command that comes before `until` (the arm's clock), else
        the last one; counts it on time (stamped utime) or late (an older sample's); (tau,
        t_good), t_good the clock when the last valid command was read."""
        tau, drained = tau_last, False
        while True:
            got = self._take(None, utime)
            now = self.clock.now()
            if got is not None:
                tau, stamped = got
                t_good = now
                if stamped == utime:
                    self.stats.on_time += 1
                    return tau, t_good
                self.stats.late += 1
                continue
            if (now - t_good > self.watchdog or now >= until) and not drained:  # what came while the arm was
                drained = True  # busy (stepping) counts, once
                self.link.pending()
                continue
            if now - t_good > self.watchdog:
                raise WatchdogExpired(f"watchdog: no valid command for {now - t_good:.3f} s "
                                      f"({self.watchdog_key} = {self.watchdog:g} s)")
            if now >= until:  # the next sample's time
                return tau, t_good
            self._stopped()
            left = min(until - now, t_good + self.watchdog - now)  # asleep on the socket, polling its last
            self._wait(left - POLL_TAIL if left > POLL_TAIL else 0.0)  # POLL_TAIL: a sleep may wake late


__all__ = ["LATCH_MARGIN", "POLL_TAIL", "RESEND_AFTER", "ArmStats", "StationClock", "arm_loop", "pause_threshold"]
