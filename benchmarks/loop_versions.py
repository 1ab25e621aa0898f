"""The closed loop of several checkouts of the package, interleaved: the before and after of a change.

    git worktree add /tmp/before <commit>
    python benchmarks/loop_versions.py /tmp/before . [--controller neural] [--duration 10] [--repeats 5]

Each repetition runs the paper task once per source tree, each in a fresh process with that tree
first on PYTHONPATH (the same Python, Drake and numba), in turn, so that a noisy machine weighs on
all alike. Prints microseconds per 1 ms plant step (median and min over the repetitions) and the
median ratio to the first tree within a repetition.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

RUN = r"""
import json, sys, time
from scorbot_drake import load_scenario
from scorbot_drake.runs.simulate import prepare
scenario = load_scenario("paper")
station, context, simulator = prepare(scenario, sys.argv[1])
simulator.Initialize()
simulator.AdvanceTo(0.05)  # the compiled kernels loaded
t0 = time.perf_counter()
simulator.AdvanceTo(float(sys.argv[2]))
wall = time.perf_counter() - t0
steps = round((float(sys.argv[2]) - 0.05) / scenario.plant.time_step)
import scorbot_drake
print(json.dumps({"us_per_step": 1e6 * wall / steps, "package": scorbot_drake.__file__}))
"""


def run(tree: Path, controller: str, duration: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    r = subprocess.run([sys.executable, "-c", RUN, controller, str(duration)], env=env, cwd=tree,
                       capture_output=True, text=True, check=True)
    out = json.loads(r.stdout.strip().splitlines()[-1])
    if not out["package"].startswith(str(tree)):
        raise RuntimeError(f"{tree}: the package came from {out['package']}")
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("trees", nargs="+", type=Path)
    p.add_argument("--controller", default="neural")
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args(argv)
    trees = [t.resolve() for t in args.trees]
    us = {t: [] for t in trees}
    for r in range(args.repeats):
        for t in trees:
            us[t].append(run(t, args.controller, args.duration)["us_per_step"])
        print(f"  repeat {r + 1}/{args.repeats}: " + ", ".join(f"{t.name} {us[t][-1]:.0f}" for t in trees), flush=True)
    first = trees[0]
    print(f"\n{args.controller}, paper task, {args.duration:g} s, median of {args.repeats}:")
    for t in trees:
        ratio = statistics.median(a / b for a, b in zip(us[t], us[first]))
        print(f"{str(t):40s} {statistics.median(us[t]):7.1f} us/step (min {min(us[t]):6.1f}), x{ratio:.3f} of the first")
    return 0


if __name__ == "__main__":
    sys.exit(main())
