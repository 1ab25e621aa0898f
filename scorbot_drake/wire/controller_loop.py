"""The controller's loop over LCM (`controller_loop`), around the controller's side of sides.py
(ControllerSide): each status answered by its command, the newest that has come each time. A
status of the sample it last answered (the arm sent it again: the command, or the status
itself, was lost) is answered by the same command again; an older one is a step backward, and
utime 0 after a later one a driver restart: each named in one line, never answered.
"""

from __future__ import annotations

import time
from collections import Counter, deque

import numpy as np
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status

from .handshake import HELLO_WAIT, end_line
from .link import STARTUP, Link, Recent, to_stderr
from .messages import (
    DriverRestart,
    PeerStopped,
    Refusal,
    Refused,
    SecondController,
    StationSilent,
    command_message,
    status_problem,
    wrench_of,
)


def controller_loop(side, link: Link, n: int, station_timeout: float = 1.0, say=None, stop=None,
                    counts: Counter | None = None, peer=None, record=None) -> int:
    """Answers the arm's samples over link with side (sides.ControllerSide) up to sample n - 1, the
    newest that has come each time (in lockstep, each in turn; in real time, one that fell
    behind skips to the present, holding its last sample over the periods it missed); returns
    the samples answered. A status that is not one of this run's samples (status_problem) is
    refused in one line; one whose force-torque message does not come is passed over once a
    later one is complete. peer (handshake.Peer): the arm's hello is checked (Mismatch) before
    sample 0 is answered, waited for up to HELLO_WAIT after sample 0 came, and the arm's end
    message ends the loop (completed: returns; else PeerStopped, naming the station's cause).
    Raises LinkFailure when the arm goes quiet (station_timeout, or STARTUP before its first
    status) or another controller publishes on the command channel, KeyboardInterrupt when stop
    is requested. counts: gathers the commands sent again ("sent again") and the statuses refused
    by code; record (import_lcm.LoggedRun): every status of the run and wrench that came, by
    utime (`control --out`)."""
    say = say or to_stderr
    counts = Counter() if counts is None else counts
    last_sent, first_seen = None, None
    period_us = round(side.period * 1e6)
    mine = Recent(1024)  # what this side sent and has not heard back, to tell another controller's from its own
    wrenches, pending = Recent(), deque()  # a status waits in pending for its force-torque message
    answered = -1
    limit = time.perf_counter() + STARTUP
    while answered < n - 1:
        if stop is not None and stop.requested:
            raise KeyboardInterrupt
        _hear_back(link, mine)
        again, over = _gather(link, wrenches, pending, period_us, answered, n, say, counts, record)
        if over or _ended(peer, answered):  # the arm's last sample (n: it reports the last command taken), or its end
            return answered + 1
        if again and last_sent is not None:
            _send_again(link, last_sent, mine, counts)  # the arm asks again: the same bytes
            limit = time.perf_counter() + station_timeout
        if pending and answered < 0 and first_seen is None:  # the arm is there: its wrench within station_timeout
            first_seen = time.perf_counter()
            limit = min(limit, first_seen + max(station_timeout, 2 * HELLO_WAIT))  # past a hello's wait
        complete = [i for i, msg in enumerate(pending) if msg.utime in wrenches]
        if complete and answered < 0 and not _checked(peer, first_seen):
            complete = []  # sample 0 waits for the arm's hello (HELLO_WAIT)
        if complete:  # the newest only: a controller that fell behind skips to the present (real time)
            for _ in range(complete[-1]):
                wrenches.pop(pending.popleft().utime, None)
            msg = pending.popleft()
            k = msg.utime // period_us
            state = np.concatenate([msg.joint_position, msg.joint_velocity])
            tau = side.answer(k, state, wrenches.pop(msg.utime))
            data = last_sent = link.publish("command", command_message(msg.utime, tau))
            mine[data] = mine.get(data, 0) + 1
            answered = k
            limit = time.perf_counter() + station_timeout
            pending = deque(m for m in pending if m.utime // period_us > answered)
        now = time.perf_counter()
        if now >= limit:
            _silent(link, pending, answered, station_timeout)
        link.wait(min(limit - now, 0.1 if first_seen is None or answered >= 0 else 0.01))
    _linger(link, last_sent, mine, n, period_us, counts, peer, record)
    return answered + 1


def _ended(peer, answered: int) -> bool:
    """Whether the arm said that the run is over (completed); PeerStopped if it stopped,
    DriverRestart if it said hello anew once the run was under way."""
    if peer is None:
        return False
    end = peer.hear()
    if peer.restarted and answered >= 0:
        raise DriverRestart(f"the arm's driver restarted (a new hello after sample {answered}); this run ends "
                            "(start control again for a new one)")
    if end is None:
        return False
    if end.status == "completed":
        return True
    raise PeerStopped(end_line(end))


def _checked(peer, first_seen: float) -> bool:
    """Whether sample 0 may be answered: the arm's hello heard (and checked), or none came within
    HELLO_WAIT of sample 0 (said in one line), or no handshake at all."""
    if peer is None or peer.theirs is not None:
        return True
    if time.perf_counter() - first_seen < HELLO_WAIT:
        return False
    peer.give_up()
    return True


def _silent(link: Link, pending: deque, answered: int, station_timeout: float) -> None:
    """StationSilent, naming what did not come."""
    if pending:
        raise StationSilent(f"the status of {pending[0].utime} us came without its force-torque message "
                            f"(timestamp {pending[0].utime}) on {link.channels['force_torque']} within "
                            f"{station_timeout:g} s (control --station-timeout)")
    if answered < 0:
        raise StationSilent(f"no station published on {link.channels['status']} within {STARTUP:.0f} s")
    raise StationSilent(f"the station stopped: no status on {link.channels['status']} for "
                        f"{station_timeout:g} s after sample {answered}")


LINGER = 0.25
"""How long [s] the controller stays after its last answer for the arm to ask for it again (the
command lost) or to publish its last sample (the run over)."""


def _send_again(link: Link, data: bytes, mine: dict, counts: Counter) -> None:
    link.bus.publish(link.channels["command"], data)
    mine[data] = mine.get(data, 0) + 1
    counts[Refusal.RESENT.value] += 1


def _linger(link: Link, last_sent: bytes, mine: dict, n: int, period_us: int, counts: Counter, peer=None,
            record=None) -> None:
    """After the last answer: answers the last sample sent again, until the arm's last sample
    (n: it reports the last command as the drive took it; recorded) or its end message comes, or
    LINGER passes."""
    end = time.perf_counter() + LINGER
    while (left := end - time.perf_counter()) > 0:
        link.wait(min(left, 0.01))
        link.inbox["force_torque"].clear()
        link.inbox["command"].clear()
        for msg in _decoded(link, "status", lcmt_panda_status, "status", say=lambda line: None):
            k = msg.utime // period_us
            if k == n and record is not None and status_problem(msg, period_us, last=n) is None:
                record.statuses.setdefault(msg.utime, msg)
            if k >= n:  # the run is over
                return
            if k == n - 1:
                _send_again(link, last_sent, mine, counts)
        if peer is not None and peer.hear() is not None:
            return


def _hear_back(link: Link, mine: dict) -> None:
    """The commands heard on the command channel, each one of this side's (counted down in
    mine) or another controller's (LinkFailure)."""
    while link.inbox["command"]:
        _, data = link.inbox["command"].popleft()
        if not mine.get(data):  # two copies of one controller send the same bytes: each is counted
            stamp = lcmt_panda_command.decode(data).utime
            raise SecondController(f"another controller publishes on {link.channels['command']} (a command stamped "
                                   f"{stamp} us that this one did not send): refusing to run beside it")
        mine[data] -= 1
        if not mine[data]:
            del mine[data]


def _gather(link: Link, wrenches: dict, pending: deque, period_us: int, answered: int, n: int, say,
            counts: Counter, record=None) -> tuple[bool, bool]:
    """The force-torque messages into wrenches (by timestamp); the statuses of samples after the
    one answered into pending, once each, one that is not a sample of the run refused in one
    line, as is an older one than the one answered (a step back, or a driver restart). (Whether
    the one answered came again, whether the arm's last sample n came: the run is over.)"""
    for msg in _decoded(link, "force_torque", lcmt_force_torque, "force-torque message", say):
        wrenches[msg.timestamp] = wrench_of(msg)
        if record is not None:
            record.wrenches.setdefault(msg.timestamp, wrenches[msg.timestamp])
    again = over = False
    for msg in _decoded(link, "status", lcmt_panda_status, "status", say):
        why = status_problem(msg, period_us, last=n)
        k = msg.utime // period_us
        if why is None and record is not None and k >= answered:
            record.statuses.setdefault(msg.utime, msg)
        if why is None and k == n:
            over = True
            continue
        if why is None and k == 1 < answered and counts[Refusal.RESTART.value]:  # utime 0 came, then 1
            raise DriverRestart(f"the arm's driver restarted: utime 0, then {msg.utime} us, after sample {answered}; "
                                "this run ends (start control again for a new one)")
        if why is None and 0 <= k < answered:
            why = (Refused(Refusal.RESTART, f"utime 0 after sample {answered}: not answered") if k == 0 else
                   Refused(Refusal.STEPPED_BACK, f"{msg.utime} us is older than the last answered sample's "
                           f"{answered * period_us} us: not answered"))
        if why is not None:
            counts[why.reason.value] += 1
            say(f"status refused: {why}")
        elif k == answered:
            again = True
        elif all(m.utime != msg.utime for m in pending):  # once, however often it came
            pending.append(msg)
    return again, over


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


__all__ = ["controller_loop"]
