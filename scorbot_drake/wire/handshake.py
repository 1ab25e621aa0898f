"""The link's own messages: the hello before sample 0 and the end of a run
(docs/hardware-interface.md, "The handshake and the end of a run").

Hello (SCORBOT_HELLO, `scorbot.link_hello_t`): each side says what both must share: the wire's
protocol, the control period, the run's length in periods, and the scenario's keys that both
sides read (`SHARED`: the task, the surface, the tip's shape, the table's height, the model's
URDF by its content), as text and as a versioned fingerprint of it. `mismatch` names what
differs, in one line; each side refuses it before sample 0 (`Mismatch`). A side that never says
hello (a driver written from the arm's three messages alone) is not refused: the other says in
one line that it could not check.

End (SCORBOT_END, `scorbot.link_end_t`): when a side stops, it says so (completed, failed or
interrupted, a code and one line), so that the other ends by that message, naming the cause,
not by a watchdog.
"""

from __future__ import annotations

import hashlib
import json
import time

from ..common.resources import resolve
from ..scenario.schema import scenario_data
from .lcmtypes.scorbot import link_end_t, link_hello_t
from .messages import Mismatch

PROTOCOL = 1
"""The wire's version: the three messages' fields and meaning, the hello and the end message."""

SHARED = ("robot.urdf", "table.top_z", "surface", "tip", "task")
"""The scenario's keys (or sections) that both sides read: what the controller tracks and the arm
starts from and touches."""

NOT_SHARED = ("tip.hunt_crossley_dissipation", "tip.relaxation_time")
"""Keys inside SHARED sections that only the simulated arm reads (its contact's physics)."""

HELLO_EVERY = 0.1
"""How often [s] the arm says hello again while it has not heard the controller's."""

HELLO_WAIT = 0.25
"""How long [s] a side waits for the other's hello after the first sign of it (a status, a
command) before it goes on without the check."""

STATUSES = ("completed", "failed", "interrupted")


def shared_keys(scenario) -> dict[str, str]:
    """The scenario's SHARED keys as dotted key -> its value's text (JSON), every leaf of a section
    with its kind's tag as `<section>._tag`, the URDF as the SHA-256 of its content (its path may
    differ between the two machines)."""
    data = scenario_data(scenario)
    out = {}
    for key in SHARED:
        head, _, rest = key.partition(".")
        value = data[head] if not rest else data[head][rest]
        _flatten(key, value, out)
    for key in NOT_SHARED:
        out.pop(key, None)
    out["robot.urdf"] = "sha256:" + hashlib.sha256(resolve(scenario.robot.urdf).read_bytes()).hexdigest()[:16]
    return out


def _flatten(key: str, value, out: dict) -> None:
    if isinstance(value, dict):
        for name, item in value.items():
            _flatten(f"{key}.{name}", item, out)
    else:
        out[key] = json.dumps(value)


def fingerprint(shared: dict[str, str]) -> str:
    """"v1:" and 16 hex digits of the SHA-256 of the shared keys' lines, sorted."""
    text = "".join(f"{key}: {value}\n" for key, value in sorted(shared.items()))
    return f"v{PROTOCOL}:" + hashlib.sha256(text.encode()).hexdigest()[:16]


def hello_message(scenario, side: str, periods: int) -> link_hello_t:
    """This side's hello for a run of `periods` control periods of scenario."""
    shared = shared_keys(scenario)
    msg = link_hello_t()
    msg.utime = int(time.time() * 1e6)
    msg.side = side
    msg.protocol = PROTOCOL
    msg.control_period_us = round(scenario.hardware.control_period * 1e6)
    msg.periods = int(periods)
    msg.fingerprint = fingerprint(shared)
    msg.shared = "".join(f"{key}: {value}\n" for key, value in sorted(shared.items()))
    return msg


def mismatch(mine: link_hello_t, theirs: link_hello_t) -> str | None:
    """What differs between this side's hello and the other's, in one line, or None. The arm may
    run fewer periods than the controller (a shorter --duration), not more."""
    me, other = mine.side, theirs.side or "the other side"
    if theirs.protocol != mine.protocol:
        return f"the wire's protocol: {theirs.protocol} ({other}) against {mine.protocol} ({me})"
    diffs = []
    if theirs.control_period_us != mine.control_period_us:
        diffs.append(f"hardware.control_period {theirs.control_period_us / 1e6:g} s ({other}) against "
                     f"{mine.control_period_us / 1e6:g} s ({me})")
    arm, controller = (mine, theirs) if me == "arm" else (theirs, mine)
    if arm.periods > controller.periods:
        diffs.append(f"the run's length: the arm runs {arm.periods} periods, the controller answers "
                     f"{controller.periods} (--duration)")
    if theirs.fingerprint != mine.fingerprint:
        a, b = _lines(theirs.shared), _lines(mine.shared)
        keys = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
        named = [f"{k} {a.get(k, '(none)')} ({other}) against {b.get(k, '(none)')} ({me})" for k in keys[:3]]
        more = f" and {len(keys) - 3} more" if len(keys) > 3 else ""
        diffs.append("the scenario: " + "; ".join(named) + more if named else
                     f"the scenario's fingerprint {theirs.fingerprint} ({other}) against {mine.fingerprint} ({me})")
    return "; ".join(diffs) or None


def _drained(queue) -> list:
    out = list(queue)
    queue.clear()
    return out


def _lines(text: str) -> dict[str, str]:
    return dict(line.split(": ", 1) for line in text.splitlines() if ": " in line)


def end_message(side: str, status: str, cause: str, reason: str, utime: int) -> link_end_t:
    """This side's end of the run: status (one of STATUSES), the cause's code, one line, and the
    utime of the last sample it handled."""
    if status not in STATUSES:
        raise ValueError(f"status {status!r} is out of range: allowed {', '.join(STATUSES)}")
    msg = link_end_t()
    msg.utime, msg.side, msg.status, msg.cause, msg.reason = int(utime), side, status, cause, " ".join(reason.split())
    return msg


END_COPIES = 3
"""How many times a side says its end message (a lost datagram should not hide it)."""


def say_end(link, msg: link_end_t) -> None:
    """Publishes msg END_COPIES times (the other side takes the first)."""
    for _ in range(END_COPIES):
        link.publish("end", msg)


def end_line(msg: link_end_t) -> str:
    """The other side's end message, as the line this side says."""
    who = "the station" if msg.side == "arm" else "the controller"
    if msg.status == "completed":
        return f"{who} completed the run (its last sample {msg.utime} us)"
    how = msg.status if msg.cause in (msg.status, "") else f"{msg.status}: {msg.cause}"
    return f"{who} stopped at t = {msg.utime / 1e6:.3f} s ({how}): {msg.reason}"


class Peer:
    """One side's handshake with the other over link: its own hello (`mine`; None: a side that
    does not speak it, as a driver of one's own may not), the other's once heard (`theirs`), and
    the other's end message. `answers`: this side says hello again each time it hears the
    other's (the controller, which may start after the arm's first hellos)."""

    def __init__(self, link, mine: link_hello_t | None, say, answers: bool = False):
        """`restarted`: a hello of the other's heard anew (another wall-clock stamp) after its first."""
        self.link, self.mine, self.say, self.answers = link, mine, say, answers
        self.theirs, self.unchecked, self.restarted = None, False, False

    @property
    def other(self) -> str:
        return "controller" if self.mine is not None and self.mine.side == "arm" else "arm"

    def hello(self) -> None:
        """Says this side's hello (if it has one)."""
        if self.mine is not None:
            self.link.publish("hello", self.mine)

    def hear(self) -> link_end_t | None:
        """The other side's hellos and end messages that came: a hello checked against this
        side's (Mismatch, naming what differs) and, if `answers`, answered; the other's end
        message if one came, else None. This side's own messages (which the network brings
        back) and undecodable ones (one line) are passed over."""
        inbox = self.link.inbox
        if not inbox["hello"] and not inbox["end"]:  # almost always: at no cost in the loops' periods
            return None
        for _, data in _drained(inbox["hello"]):
            msg = self._decoded(link_hello_t, data, "hello")
            if msg is None or self.mine is None or msg.side == self.mine.side:
                continue
            if self.theirs is not None and msg.utime != self.theirs.utime:  # a hello made anew: the other restarted
                self.restarted = True
            self.theirs = msg
            if self.answers:
                self.hello()
            if (why := mismatch(self.mine, msg)) is not None:
                raise Mismatch(f"the {self.other} and this {self.mine.side} do not share their run: {why}; start both "
                               "sides from the same scenario and --duration (docs/hardware-interface.md)")
        ends = [m for _, data in _drained(inbox["end"]) if (m := self._decoded(link_end_t, data, "end message"))
                and (self.mine is None or m.side != self.mine.side)]
        return ends[0] if ends else None

    def _decoded(self, kind, data: bytes, what: str):
        try:
            return kind.decode(data)
        except ValueError as e:
            self.say(f"{what} refused: undecodable: not a scorbot.{kind.__name__} ({e})")
            return None

    def give_up(self) -> None:
        """No hello came: says so once, and the run goes on unchecked."""
        if self.theirs is None and self.mine is not None and not self.unchecked:
            self.unchecked = True
            self.say(f"the {self.other} did not say hello on {self.link.channels['hello']} (one written from the "
                     "arm's messages alone?): the control period, the run's length and the scenario were not "
                     "checked")


__all__ = ["HELLO_EVERY", "HELLO_WAIT", "PROTOCOL", "SHARED", "end_line", "end_message", "fingerprint",
           "hello_message", "mismatch", "Peer", "say_end", "shared_keys"]
