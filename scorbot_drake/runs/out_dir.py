"""A run's output folder, checked before any work: made (or only checked that it can be), written
to, and taken away again when a run refused before it started made it and left nothing in it.

Every refusal is one ScenarioError naming the folder and what is wrong, in the project's words
("cannot create the folder", "cannot write in the folder"), not the operating system's alone.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from ..common.checks import ScenarioError


def check_out_dir(out_dir, create: bool = True) -> None:
    """Refuses an output folder that cannot be made or written; makes it with create (else only
    checks, touching nothing: what the command line does before its set-up)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise ScenarioError(f"output folder '{out_dir}': cannot create the folder, a file of that name is there")
    if not create:
        if out_dir.is_dir():
            if not os.access(out_dir, os.W_OK | os.X_OK):
                raise ScenarioError(f"output folder '{out_dir}': cannot write in the folder (no permission)")
            return
        parent = next(p for p in out_dir.absolute().parents if p.exists())
        if not parent.is_dir():
            raise ScenarioError(f"output folder '{out_dir}': cannot create the folder, '{parent}' is a file")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise ScenarioError(f"output folder '{out_dir}': cannot create the folder (no permission to write in "
                                f"'{parent}')")
        return
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ScenarioError(f"output folder '{out_dir}': cannot create the folder ({e.strerror or e})") from None
    try:
        probe = out_dir / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise ScenarioError(f"output folder '{out_dir}': cannot write in the folder ({e.strerror or e})") from None


def remove_if_empty(made: list[Path]) -> None:
    """Takes away the folders in made (deepest first) that hold nothing: what a refused run made."""
    for folder in sorted(made, key=lambda p: len(p.parts), reverse=True):
        try:
            folder.rmdir()  # only an empty folder goes
        except OSError:
            return


def folders_to_make(out_dir: Path) -> list[Path]:
    """The folders that making out_dir would create (none when it exists)."""
    out_dir = Path(out_dir).absolute()
    return [p for p in (out_dir, *out_dir.parents) if not p.exists()]


@contextlib.contextmanager
def claimed(out_dir):
    """A run's output folder (or None): checked and made, locked for the run (locks.FolderLock),
    and taken away again, with the folders made for it, if a ScenarioError refuses the run before
    it wrote anything, or an error that says the run never started (its `before_start`). Yields
    its Path, or None without one."""
    from .locks import FolderLock

    if out_dir is None:
        yield None
        return
    out_path = Path(out_dir)
    made = folders_to_make(out_path)
    check_out_dir(out_path)
    try:
        with FolderLock(out_path, "run"):
            yield out_path
    except Exception as e:  # refused before it ran (a task out of reach, say): no empty folder left behind
        if isinstance(e, ScenarioError) or getattr(e, "before_start", False):
            remove_if_empty(made)
        raise
