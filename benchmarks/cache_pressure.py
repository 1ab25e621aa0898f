"""Why the closed loop costs more than the plant plus the controller: cache pressure.

    python benchmarks/cache_pressure.py [--duration 5] [--megabytes 0 1 4 16] [--out FILE]

The floor of `make bench` (the plant replaying logged torques, no Python in the loop) is run
again with one more system: a Python publish event at every plant step that reads M megabytes
of memory, a stand-in for the working set the Python callbacks of a closed loop touch between
two contact solves. The figure printed is the plant's share of a step (the step's wall time
less the reading's own time, measured inside the callback): if the plant's cost did not depend
on what runs between its steps, it would stay at the floor for every M. It does not: the solve's
working set is evicted and fetched again at every step. Writes the figures to --out (JSON).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import _harness  # the floor's diagram and the run it replays
import numpy as np


def run(replay: dict, megabytes: float, duration: float) -> dict:
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem

    from scorbot_drake import load_scenario
    from scorbot_drake.task.reference import initial_state

    scenario = load_scenario("paper")
    h = scenario.plant.time_step

    class ReadMemory(LeafSystem):
        """Reads `megabytes` of memory at every plant step and times it."""

        def __init__(self):
            super().__init__()
            self.data = np.ones(max(1, int(megabytes * 1e6 / 8)))
            self.seconds = 0.0
            if megabytes > 0:
                self.DeclarePeriodicPublishEvent(h, 0.0, self._Read)

        def _Read(self, context):
            t0 = time.perf_counter()
            self.data.sum()
            self.seconds += time.perf_counter() - t0

    floor, world = _harness.replay_diagram(scenario, replay, with_station=False)
    builder = DiagramBuilder()
    builder.AddSystem(floor)
    reader = builder.AddSystem(ReadMemory())
    simulator = Simulator(builder.Build())
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    q0, _ = initial_state(scenario)
    world.plant.SetPositions(world.plant.GetMyMutableContextFromRoot(context), q0)
    simulator.Initialize()
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    steps = round(duration / h)
    return {"megabytes": megabytes, "us_per_step": 1e6 * wall / steps, "reading_us_per_step": 1e6 * reader.seconds / steps,
            "plant_us_per_step": 1e6 * (wall - reader.seconds) / steps}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=5.0)
    p.add_argument("--megabytes", type=float, nargs="+", default=[0, 1, 4, 16])
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--out", default=str(Path(__file__).with_name("cache_pressure.json")))
    args = p.parse_args(argv)
    if args.duration <= 0 or args.repeats < 1 or min(args.megabytes) < 0:
        p.error("--duration must be > 0, --repeats >= 1 and --megabytes >= 0")
    from scorbot_drake import load_scenario

    replay = _harness.replay_of(_harness.record(load_scenario("paper"), "neural", args.duration))
    runs = {m: [run(replay, m, args.duration) for _ in range(args.repeats)] for m in args.megabytes}
    rows = []
    print(f"the floor, {args.duration:g} s, plus M MB read at every plant step (median of {args.repeats}):")
    print(f"{'M [MB]':>7s} {'us/step':>8s} {'reading':>8s} {'plant':>8s}")
    for m, rs in runs.items():
        row = {k: statistics.median(r[k] for r in rs) for k in ("us_per_step", "reading_us_per_step", "plant_us_per_step")}
        rows.append({"megabytes": m, **row})
        print(f"{m:7g} {row['us_per_step']:8.1f} {row['reading_us_per_step']:8.1f} {row['plant_us_per_step']:8.1f}")
    Path(args.out).write_text(json.dumps({"duration": args.duration, "repeats": args.repeats, "rows": rows}, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
