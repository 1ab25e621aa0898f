"""Where the closed loop's time goes: the neural loop with one piece at a time taken out.

    python benchmarks/ablation.py [--duration 21] [--repeats 3] [--chunk 0.25] [--controller neural]
                                  [--cases ...] [--out FILE]

Records one closed-loop run of the paper task, then builds every case below in one process and
advances them through the task together, `chunk` simulated seconds each in turn
(benchmarks/_harness.py's passes, as benchmarks/interleaved.py does), so that a slow second of
this noisy machine falls on all cases alike; each figure is a median over the repetitions of the
whole task. Each case is the station builder's (scorbot_drake.station.builder, StationParts) with the
piece switched off and a replay feeding the port it fed:

  floor          the plant, table and contact driven by C++ sources replaying the run's actuation
                 and joint friction (no Python in the loop);
  full           the closed loop as `simulate` builds it, with the full 1 kHz log;
  no_logger      the same without any logger;
  no_diagnostics  the logger without the controller's packed diagnostics output (the plant
                 reads the controller's own actuation port);
  no_sensor      the F/T sensor replaced by C++ sources replaying its outputs, held as the
                 sensor's are (the plant then computes no reaction forces either: that cost goes
                 with the sensor);
  no_friction     the joint friction replaced by a C++ source replaying its torque;
  no_reference    the reference replaced by C++ sources replaying its outputs, held;
  no_port:NAME    one controller input port fed by a C++ source replaying what it read, held;
  core           all of the above out at once: the plant, the controller, C++ sources.

Each case's saving is full minus the case, in microseconds per 1 ms plant step (medians). The
pieces overlap (what a system costs includes the plant's cache work it triggers), so the savings
need not add up to the whole; `core` bounds what all of them cost together. --out FILE merges the
figures into FILE (JSON) under "ablation".
"""

from __future__ import annotations

import argparse
import statistics
import sys

import _harness
import numpy as np
from _harness import merge_into, record, simulator_of  # noqa: F401  (read from here too)


def build(scenario, controller_name: str, log: dict, out: set[str]):
    """The closed loop with the pieces named in `out` replaced (see the module's docstring):
    (diagram, world, controller, holds), holds the [(ZeroOrderHold, its first value)] that
    `simulator_of` starts. The station is the builder's (scorbot_drake.station.builder.add_station) with
    those pieces switched off; the ports they fed are fed by replays of log."""
    from pydrake.systems.framework import DiagramBuilder

    from scorbot_drake.common.ports import READING, REFERENCE
    from scorbot_drake.station.builder import add_station
    from scorbot_drake.station.parts import CONTROLLER_INPUTS, StationParts

    if "floor" in out:
        diagram, world = _harness.replay_diagram(scenario, _harness.replay_of(log))
        return diagram, world, None, []
    parts = StationParts(friction="friction" not in out, sensor="sensor" not in out, reference="reference" not in out,
                         diagnostics="diagnostics" not in out,
                         unwired=tuple(name for name in CONTROLLER_INPUTS if f"port:{name}" in out))
    builder = DiagramBuilder()
    station = add_station(builder, scenario, controller_name, log="logger" not in out, parts=parts)
    t, h, holds = log["t"], scenario.plant.time_step, []
    logged = {"plant_state": log["plant_state"],  # what each open port got in the run
              "sensor_reading": np.hstack([log[name] for name in READING.names]),
              "reference": np.hstack([log[f"reference.{name}"] for name in REFERENCE.names])}
    for name, port in station.inputs.items():
        if name == "applied_generalized_force":  # the plant gets -tau_f
            builder.Connect(_harness.replay(builder, t, -log["joint_friction"]), port)
        else:  # a controller input
            builder.Connect(_harness.held_replay(builder, t, h, logged[name], holds), port)
    return builder.Build(), station.world, station.controller, holds


CASES = {
    "floor": {"floor"},
    "full": set(),
    "no_logger": {"logger"},
    "no_diagnostics": {"diagnostics"},
    "no_sensor": {"sensor"},
    "no_friction": {"friction"},
    "no_reference": {"reference"},
    **{f"no_port:{p}": {f"port:{p}"} for p in ("plant_state", "sensor_reading", "reference")},
    "core": {"logger", "sensor", "friction", "reference"},
}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--chunk", type=float, default=0.25)
    p.add_argument("--controller", default="neural")
    p.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    if args.duration <= 0 or args.repeats < 1 or args.chunk <= 0:
        p.error("--duration and --chunk must be > 0 and --repeats >= 1")
    from scorbot_drake import load_scenario

    scenario = load_scenario("paper")
    log = record(scenario, args.controller, args.duration)
    cases = ["floor", "full"] + [c for c in args.cases if c not in ("floor", "full")]
    sims = {c: simulator_of(scenario, *build(scenario, args.controller, log, CASES[c])) for c in cases}
    us, _ = _harness.passes(sims, args.duration, args.chunk, args.repeats, scenario.plant.time_step)
    full = statistics.median(us["full"])
    rows = {}
    for c in cases:
        rows[c] = {
            "us_per_step": statistics.median(us[c]),
            "ratio_to_floor": statistics.median(a / f for a, f in zip(us[c], us["floor"])),
            "saving_us_per_step": statistics.median(f - a for a, f in zip(us[c], us["full"])),
            "runs_us_per_step": us[c],
        }
    print(f"\n{args.controller}, paper task, {args.duration:g} s, 1 ms plant step, chunks of {args.chunk:g} s "
          f"interleaved, median of {args.repeats}:")
    print(f"{'case':22s} {'us/step':>8s} {'/ floor':>8s} {'saving':>8s}")
    for c, row in rows.items():
        print(f"{c:22s} {row['us_per_step']:8.1f} {row['ratio_to_floor']:8.2f} {row['saving_us_per_step']:8.1f}")
    print(f"(full: {full:.0f} us a step; the floor: {rows['floor']['us_per_step']:.0f})")
    if args.out:
        merge_into(args.out, "ablation", args.controller,
                   {"duration": args.duration, "repeats": args.repeats, "chunk": args.chunk, "cases": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
