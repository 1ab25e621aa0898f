"""Opt-in timing of a controller's callbacks (what benchmarks/ and a curious user read).

    controller = make_controller(scenario, "neural", profile=True)
    ... run ...
    controller.stats.summary(steps)   # calls, microseconds per call, calls per plant step

Off by default: the callbacks are then the bare functions, with nothing timed in the loop.
"""

from __future__ import annotations

from time import perf_counter


class CallStats:
    """Calls and wall time of named callbacks."""

    def __init__(self):
        self.calls: dict[str, int] = {}
        self.seconds: dict[str, float] = {}

    def add(self, name: str, seconds: float) -> None:
        self.calls[name] = self.calls.get(name, 0) + 1
        self.seconds[name] = self.seconds.get(name, 0.0) + seconds

    def reset(self) -> None:
        self.calls.clear()
        self.seconds.clear()

    def summary(self, steps: int | None = None) -> dict[str, dict[str, float]]:
        """Per callback: calls, microseconds per call, and calls per plant step if steps is given."""
        out = {}
        for name, n in self.calls.items():
            row = {"calls": n, "us_per_call": 1e6 * self.seconds[name] / n}
            if steps:
                row["calls_per_step"] = n / steps
            out[name] = row
        return out

    def timed(self, name: str, fn):
        """fn, timed under `name` on every call."""

        def timed(*args):
            t0 = perf_counter()
            result = fn(*args)
            self.add(name, perf_counter() - t0)
            return result

        return timed
