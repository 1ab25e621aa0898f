"""What the pieces of a control step cost inside the closed loop, not in a micro-benchmark.

    python benchmarks/loop_breakdown.py [--controller neural] [--duration 5] [--out FILE]

Runs the paper task and times, call by call, the pieces the controller's `signals` is made of
(reading its inputs, which in the loop pulls the F/T sensor's reading first; the kinematics; the
compensator's features) and the sensor's own reading, next to the controller's callbacks
(profiling.CallStats). Each piece is then timed again on the same context at rest, many times over,
where the caches stay warm: the two columns differ by what the contact solve between two
control steps costs the Python that follows it (README, Performance). Writes --out (JSON).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--controller", default="neural", choices=("neural", "adaptive"))
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds timed, after 0.5 s of warm-up")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    if args.duration <= 0:
        p.error("--duration must be > 0")

    from scorbot_drake import load_scenario
    from scorbot_drake.controllers import make_controller
    from scorbot_drake.simulate import prepare

    scenario = load_scenario("paper")
    station, context, simulator = prepare(scenario, make_controller(scenario, args.controller, profile=True))
    ctrl = station.controller
    reading = station.ft_sensor
    seconds, calls = defaultdict(float), defaultdict(int)
    pieces = {  # name -> (object, attribute)
        "read_inputs": (ctrl, "_read_inputs"),
        "kinematics.evaluate": (ctrl.kinematics, "evaluate"),
        "compensator.features": (ctrl.compensator, "features"),
        "sensor reading": (reading, "_read_into"),
    }
    originals = {}
    for name, (obj, attr) in pieces.items():
        fn = getattr(obj, attr)
        originals[name] = fn

        def timed(*a, _fn=fn, _name=name):
            t0 = time.perf_counter()
            r = _fn(*a)
            seconds[_name] += time.perf_counter() - t0
            calls[_name] += 1
            return r

        setattr(obj, attr, timed)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    seconds.clear()
    calls.clear()
    ctrl.stats.reset()
    t0 = time.perf_counter()
    simulator.AdvanceTo(0.5 + args.duration)
    wall = time.perf_counter() - t0
    steps = round(args.duration / scenario.plant.time_step)

    # The same pieces at rest, on the last context, with warm caches.
    cctx = ctrl.GetMyContextFromRoot(context)
    sctx = reading.GetMyContextFromRoot(context)
    buffer = np.empty(reading.GetOutputPort("reading").size())
    sig = ctrl.signals(cctx)
    q = sig.q.copy()

    def fresh_kinematics():
        ctrl.kinematics._last_key = None  # a new q each time, as in the loop
        return originals["kinematics.evaluate"](q)

    at_rest = {
        "read_inputs": lambda: originals["read_inputs"](cctx),
        "kinematics.evaluate": fresh_kinematics,
        "compensator.features": lambda: originals["compensator.features"](sig, ctrl.kinematics),
        "sensor reading": lambda: originals["sensor reading"](sctx, buffer),
    }
    rows = []
    print(f"{args.controller}, {args.duration:g} s: {1e6 * wall / steps:.1f} us a plant step")
    print(f"{'piece':42s} {'per step':>8s} {'in the loop':>12s} {'at rest':>8s}")
    for name, fn in at_rest.items():
        n = 2000
        fn()
        t1 = time.perf_counter()
        for _ in range(n):
            fn()
        warm = 1e6 * (time.perf_counter() - t1) / n
        loop = 1e6 * seconds[name] / max(calls[name], 1)
        rows.append({"piece": name, "calls_per_step": calls[name] / steps, "us_in_loop": loop, "us_at_rest": warm})
        print(f"{name:42s} {calls[name] / steps:8.2f} {loop:10.1f} us {warm:6.1f} us")
    print("  (in the loop, read_inputs includes the sensor's reading, the first to ask for it; at rest")
    print("   the reading is cached and read_inputs is the three input ports alone)")
    for name, c in ctrl.stats.summary(steps).items():
        print(f"  controller callback {name:12s} {c['calls_per_step']:4.2f} per step, {c['us_per_call']:6.1f} us a call in the loop")
    if args.out:
        Path(args.out).write_text(json.dumps({"controller": args.controller, "duration": args.duration,
                                              "us_per_step": 1e6 * wall / steps, "pieces": rows,
                                              "callbacks": ctrl.stats.summary(steps)}, indent=2) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
