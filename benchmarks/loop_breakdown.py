"""What the pieces of a control step cost inside the closed loop, not in a micro-benchmark.

    python benchmarks/loop_breakdown.py [--controller neural] [--duration 5] [--out FILE]

Runs the paper task and times, call by call, the controller's `signals` (reading its inputs,
which in the loop pulls the F/T sensor's reading first, the kinematics and the law's signals),
the kinematics and the compensator's features within it, and the sensor's own reading, next to the controller's callbacks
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


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--controller", default="neural", choices=("neural", "adaptive"))
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds timed, after 0.5 s of warm-up")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    if args.duration <= 0:
        p.error("--duration must be > 0")

    from pydrake.systems.framework import BasicVector

    from scorbot_drake import load_scenario
    from scorbot_drake.control.registry import make_controller
    from scorbot_drake.runs.simulate import prepare
    from scorbot_drake.station.sensors import ForceTorqueSensor

    scenario = load_scenario("paper")
    seconds, calls = defaultdict(float), defaultdict(int)

    def timer(fn, name):
        def timed(*a):
            t0 = time.perf_counter()
            r = fn(*a)
            seconds[name] += time.perf_counter() - t0
            calls[name] += 1
            return r

        return timed

    # The sensor's reading is its output port's calc, bound when the sensor is built: timed on the class.
    sensor_reading = ForceTorqueSensor.CalcReading
    ForceTorqueSensor.CalcReading = timer(sensor_reading, "sensor reading")
    try:
        station, context, simulator = prepare(scenario, make_controller(scenario, args.controller, profile=True))
    finally:
        ForceTorqueSensor.CalcReading = sensor_reading
    ctrl = station.controller
    reading = station.ft_sensor
    pieces = {  # name -> (object, attribute)
        "signals (inputs, kinematics, law)": (ctrl, "signals"),
        "kinematics.evaluate": (ctrl.kinematics, "evaluate"),
        "compensator.features": (ctrl.compensator, "features"),
    }
    originals = {"sensor reading": lambda context, out: sensor_reading(reading, context, out)}
    for name, (obj, attr) in pieces.items():
        originals[name] = getattr(obj, attr)
        setattr(obj, attr, timer(originals[name], name))
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    seconds.clear()
    calls.clear()
    ctrl.stats.reset()
    t0 = time.perf_counter()
    simulator.AdvanceTo(0.5 + args.duration)
    wall = time.perf_counter() - t0
    steps = round(args.duration / scenario.plant.time_step)
    in_loop = {name: (seconds[name], calls[name]) for name in seconds}  # what runs at rest below is not counted

    # The same pieces at rest, on the last context, with warm caches.
    cctx = ctrl.GetMyContextFromRoot(context)
    sctx = reading.GetMyContextFromRoot(context)
    buffer = BasicVector(reading.GetOutputPort("reading").size())
    sig = originals["signals (inputs, kinematics, law)"](cctx)
    q = sig.q.copy()

    def fresh_kinematics():
        ctrl.kinematics._last_key = None  # a new q each time, as in the loop
        return originals["kinematics.evaluate"](q)

    at_rest = {
        "signals (inputs, kinematics, law)": lambda: originals["signals (inputs, kinematics, law)"](cctx),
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
        s_loop, n_loop = in_loop.get(name, (0.0, 0))
        loop = 1e6 * s_loop / max(n_loop, 1)
        rows.append({"piece": name, "calls_per_step": n_loop / steps, "us_in_loop": loop, "us_at_rest": warm})
        print(f"{name:42s} {n_loop / steps:8.2f} {loop:10.1f} us {warm:6.1f} us")
    print("  (in the loop, signals includes the sensor's reading, the first to ask for it, and the kinematics;")
    print("   at rest the reading is cached)")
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
