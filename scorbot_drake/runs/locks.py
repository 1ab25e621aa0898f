"""One writer per output folder: a lock file holding the owner's process id.

A run, comparison or sweep that writes into a folder holds DIR/.lock while it does. A second one
started into the same folder is refused with one line naming the owner. A lock whose process is
gone (a run killed with SIGKILL, a machine that rebooted) is stale: it is taken over, with a
warning. The lock is made with O_CREAT | O_EXCL, so two writers starting at the same instant
cannot both get it.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from ..common.checks import ScenarioError

LOCK_NAME = ".lock"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process: it exists
        return True
    return True


class FolderLock:
    """`with FolderLock(folder, what):` holds folder/.lock for this process (what: "run",
    "comparison", "sweep", for the messages)."""

    def __init__(self, folder, what: str = "run"):
        self.path = Path(folder) / LOCK_NAME
        self.what = what
        self.held = False

    def acquire(self) -> None:
        for _ in range(2):  # a stale lock is removed once, then taken as new
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is not None and owner != os.getpid() and _alive(owner):
                    raise ScenarioError(f"'{self.path.parent}' is being written by process {owner} (its {LOCK_NAME}): "
                                        "wait for it to end, or give another output folder") from None
                if owner != os.getpid():  # this process's own, left by a writer that did not end: no news
                    warnings.warn(f"{self.path}: taking over the lock of process {owner}, which is gone", UserWarning,
                                  stacklevel=3)
                try:
                    self.path.unlink()
                except FileNotFoundError:
                    pass
                continue
            with os.fdopen(fd, "w") as f:
                f.write(f"{os.getpid()}\n")
            self.held = True
            return
        raise ScenarioError(f"'{self.path.parent}': could not take its {LOCK_NAME}")

    def _owner(self) -> int | None:
        try:
            return int(self.path.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            return None

    def release(self) -> None:
        if self.held:
            try:
                self.path.unlink()
            except OSError:
                pass
            self.held = False

    def __enter__(self) -> "FolderLock":
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()
