"""A run's figures drawn by processes of their own, started before the run.

matplotlib's import and first figure cost about half a second, and the four figures of a 21 s
run (`plots.plot_run`) most of a second more, all after the loop. `FigureDrawers` starts its
processes (`python -m scorbot_drake.drawing`: fresh interpreters that share nothing with the
simulator and do not import the caller's main module) when the run starts, so that their imports
and a warm-up figure overlap the loop on the machine's other core. Once the log is written,
`start(run_dir)` hands each process its share of the figures, and `PendingFigures.result()`
waits for them while the caller builds the report's 3D replay. The figures are the same files,
byte for byte, as `plot_run` draws in the caller's own process; a share whose process failed or
is gone is drawn there.

The protocol is one JSON line each way: {"run_dir", "joint", "which"} in, {"paths"} or
{"error"} out.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from pathlib import Path

from .plots import FIGURES, plot_run

SHARES = (("fig4", "fig6"), ("fig5", "fig7"))
"""The figures each process draws: about equal halves of the time (Figs. 4 and 6 have the most
lines, Fig. 7 the 3D axes)."""


class PendingFigures:
    """The figures of one run being drawn; `result()` waits for them (the PNG paths, in the
    order of FIGURES)."""

    def __init__(self, run_dir: Path, joint: int, asked: list):
        self.run_dir, self.joint, self._asked = run_dir, joint, asked  # [(share, process or None)]

    def result(self) -> list[Path]:
        paths, missing = [], []
        for share, process in self._asked:
            drawn = _answer(process)
            if drawn is None:
                missing += share
            else:
                paths += drawn
        if missing:
            paths += plot_run(self.run_dir, joint=self.joint, which=tuple(missing))
        order = {name: k for k, name in enumerate(FIGURES)}
        return sorted(paths, key=lambda p: order.get(p.name.split("_")[0], len(order)))


def _answer(process) -> list[Path] | None:
    """The paths a drawing process answered (past its "ready" line), or None if it failed or is
    gone."""
    if process is None:
        return None
    try:
        reply = {"ready": True}
        while "ready" in reply:
            reply = json.loads(process.stdout.readline() or "{}")
    except (OSError, ValueError):
        return None
    return [Path(p) for p in reply["paths"]] if "paths" in reply else None


def _spawn():
    return subprocess.Popen([sys.executable, "-m", "scorbot_drake.drawing"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)


class FigureDrawers:
    """Two processes that draw a run's figures: made before the run, `start(run_dir)` after it,
    `close()` at the end (or use it as a context manager). The second starts once the first is
    warm (a thread waits for its "ready" line), so that no more than one warms beside the run's
    own process on a 2-core machine."""

    def __init__(self):
        self._processes = [_spawn()]
        self._second = threading.Thread(target=self._start_second, daemon=True)
        self._second.start()

    def _start_second(self) -> None:
        first = self._processes[0]
        try:
            warm = "ready" in json.loads(first.stdout.readline() or "{}")
        except (OSError, ValueError):
            warm = False
        if warm:
            self._processes.append(_spawn())

    def start(self, run_dir, joint: int = 2) -> PendingFigures:
        self._second.join()  # the first is warm (or gone), and the second started beside it
        run_dir, asked = Path(run_dir).resolve(), []
        for k, share in enumerate(SHARES):
            process = self._processes[k % len(self._processes)] if self._processes else None
            try:
                process.stdin.write(json.dumps({"run_dir": str(run_dir), "joint": joint, "which": share}) + "\n")
                process.stdin.flush()
            except (OSError, AttributeError):  # gone (or none): drawn by result() itself
                process = None
            asked.append((share, process))
        return PendingFigures(run_dir, joint, asked)

    def close(self) -> None:
        self._second.join()
        """Ends the processes. Every answer read means its figures are on disk, and an
        interpreter that has imported Drake and matplotlib takes a second to wind down, so they
        are stopped rather than waited for."""
        for process in self._processes:
            process.kill()
            process.wait()
            for stream in (process.stdin, process.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
        self._processes = []

    def __enter__(self) -> "FigureDrawers":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _warm() -> None:
    """A drawing process's start: the plots' imports, the compiled kinematics loaded, and a small
    figure with mathtext in 2D and 3D drawn, so that fonts and caches are loaded."""
    import io

    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..model.screw import positions

    positions(np.zeros((1, 5)), np.zeros((5, 3)), np.zeros((5, 3)), np.eye(3), np.zeros(3))
    fig = Figure(figsize=(2, 2), layout="constrained")
    FigureCanvasAgg(fig)
    fig.add_subplot(1, 2, 1).plot([0, 1], [0, 1], label=r"$\lambda_d$")
    fig.add_subplot(1, 2, 2, projection="3d").plot([0, 1], [0, 1], [0, 1])
    fig.savefig(io.BytesIO(), format="png", dpi=50)


def _serve(requests, replies) -> None:
    """A drawing process: warm, then one figure share per request line until its input ends.
    It yields the processor to the run it waits for (the lowest priority while it warms)."""
    import os

    os.nice(19)
    _warm()
    replies.write(json.dumps({"ready": True}) + "\n")
    replies.flush()
    for line in requests:
        try:
            asked = json.loads(line)
            paths = plot_run(Path(asked["run_dir"]), joint=int(asked["joint"]), which=tuple(asked["which"]))
            reply = {"paths": [str(p) for p in paths]}
        except Exception as e:  # the caller draws this share itself
            reply = {"error": f"{type(e).__name__}: {e}"}
        replies.write(json.dumps(reply) + "\n")
        replies.flush()


if __name__ == "__main__":
    _serve(sys.stdin, sys.stdout)
