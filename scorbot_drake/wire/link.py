"""One side's end of the wire over LCM (messages.py): `Link`, the loops' common parts.

The wire is read with the `lcm` package's LCM, whose subscriptions queue every message (Drake's
DrakeLcm keeps one pending message per subscription: drake#15234), and waited on with select, so
that a wait ends when a message comes, not at a poll's tick (or, with `poll`, spun on). The
arm's loop is in arm_loop.py, the controller's in controller_loop.py.
"""

from __future__ import annotations

import contextlib
import gc
import select
import sys
import time
from collections import deque

import lcm

from ..common.checks import ScenarioError
from .messages import channels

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
    message comes: asleep on the socket, or with `poll` spinning on it (a process on a core of its
    own: no wake-up latency, a core's whole time). `close` (or a `with` block) gives the socket
    back."""

    def __init__(self, url: str, suffix: str, reads: tuple[str, ...], poll: bool = False):
        self.poll = bool(poll)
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
        fd = self.bus.fileno()
        if self.poll:
            end = time.perf_counter() + seconds
            while not (ready := select.select([fd], [], [], 0.0)[0]) and time.perf_counter() < end:
                pass
        else:
            ready, _, _ = select.select([fd], [], [], max(0.0, seconds))
        while ready:
            self.bus.handle()
            ready, _, _ = select.select([fd], [], [], 0.0)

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


class Recent(dict):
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


def to_stderr(line: str) -> None:
    """The loops' default `say`: a line on stderr."""
    print(line, file=sys.stderr)


__all__ = ["STARTUP", "Link", "Recent", "to_stderr", "without_gc_pauses"]
