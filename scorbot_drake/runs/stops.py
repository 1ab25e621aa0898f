"""How a run ends early: a stop signal caught between the loop's chunks (Ctrl-C, SIGTERM, SIGHUP:
the log and the metrics are written, status interrupted), or an exception turned into a status and
a one-line reason that names where a controller or compensator of one's own raised it."""

from __future__ import annotations

import signal
import threading
import traceback
from pathlib import Path

from .checkpoint import WriteError

STOP_SIGNALS = {signal.SIGINT: "the user (Ctrl-C)", signal.SIGTERM: "SIGTERM", signal.SIGHUP: "SIGHUP"}
"""The signals that stop a run as Ctrl-C does: the log and metrics are written, status interrupted."""


class StopRequest:
    """The stop signal (STOP_SIGNALS) that came during a run, read by the loop between chunks."""

    def __init__(self):
        self.requested = None  # what stopped the run, as STOP_SIGNALS names it
        self._previous = {}

    def install(self) -> None:
        """Catches STOP_SIGNALS instead of their handlers (only the main thread can)."""
        if threading.current_thread() is threading.main_thread():
            self._previous = {sig: signal.signal(sig, self._on_signal) for sig in STOP_SIGNALS}

    def _on_signal(self, signum, frame) -> None:
        """Sets the flag, so that the signal never travels through Drake's C++; a second raises."""
        if self.requested:
            raise KeyboardInterrupt
        self.requested = STOP_SIGNALS.get(signum, f"signal {signum}")

    def restore(self) -> None:
        """Gives the signals back to the handlers they had before `install`."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def stopped_by(error: BaseException, requested: str | None) -> tuple[str, str]:
    """(status, reason) of a run that an exception ended: interrupted by a signal, or failed."""
    if isinstance(error, KeyboardInterrupt):
        return "interrupted", f"interrupted by {requested or STOP_SIGNALS[signal.SIGINT]}"
    if requested:
        return "interrupted", f"interrupted by {requested}"
    if isinstance(error, WriteError):
        return "failed", str(error)
    text = str(error).strip().splitlines()[0] if str(error).strip() else ""
    return "failed", f"{type(error).__name__}: {text}{raised_where(error)}"


PACKAGE_DIR = Path(__file__).resolve().parent.parent
"""scorbot_drake/: frames in it are the package's own."""


def raised_where(error: BaseException) -> str:
    """' (raised in FILE, line N, in FUNCTION)': the innermost frame of the traceback that is
    neither the package's nor an installed library's (a controller or compensator of one's own),
    or '' when there is none."""
    own = [f for f in traceback.extract_tb(error.__traceback__)
           if not Path(f.filename).resolve().is_relative_to(PACKAGE_DIR) and "site-packages" not in f.filename
           and not f.filename.startswith("<")]
    return f" (raised in {own[-1].filename}, line {own[-1].lineno}, in {own[-1].name})" if own else ""
