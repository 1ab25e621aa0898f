"""Where the closed loop's time goes, piece by piece: the loop built up from the floor.

    python benchmarks/build_up.py [--duration 10] [--repeats 5] [--chunk 0.25] [--controller neural]
                                  [--out FILE]

The ablation (benchmarks/ablation.py) takes pieces out of the loop and puts replay sources in
their place, which cost about as much as a piece. Here each stage adds one piece to the one
before, so the increments add up, within every repetition, to the whole loop less the floor:

  floor       the plant, table and contact driven by C++ sources replaying a closed-loop run's
              actuation and joint friction; the plant state logged (benchmarks/_harness.py)
  +friction   the joint friction (Drake's SymbolicVectorSystem) in place of its replay
  +sensor     the F/T sensor, its reading logged with the plant state (so it is read every step)
  +reference  the reference source (its update every step; nothing reads it yet)
  +controller the controller reading the plant, the sensor and the reference, driving the plant
              in place of the replayed actuation (its diagnostics not logged)
  +log        the full 1 kHz log as `simulate` records it: the closed loop itself

All stages are built in one process and advance through the task together, `chunk` simulated
seconds each in turn (benchmarks/_harness.py's passes), `repeats` times; each increment is the
median over the repetitions of the difference between two neighbouring stages in the same
repetition. Each stage is the station builder's (scorbot_drake.station.builder) with the later pieces
switched off (StationParts) and the replays in their place.
--out FILE merges the figures into FILE (JSON) under "build_up".
"""

from __future__ import annotations

import argparse
import statistics
import sys

import _harness

STAGES = ("floor", "+friction", "+sensor", "+reference", "+controller", "+log")


def build(scenario, controller_name: str, log: dict, stage: str):
    """The diagram of a stage (every piece of the stages before it included): the station
    builder's (scorbot_drake.station.builder.add_station) with the later pieces left out, a replay of
    log feeding what they fed. (diagram, world, controller)."""
    from pydrake.systems.framework import DiagramBuilder

    from scorbot_drake.station.builder import add_station
    from scorbot_drake.station.parts import StationParts
    from scorbot_drake.task.reference_source import ReferenceSource

    level = STAGES.index(stage)
    if level == 0:
        diagram, world = _harness.replay_diagram(scenario, _harness.replay_of(log))
        return diagram, world, None
    builder = DiagramBuilder()
    controller = controller_name if level >= 4 else None
    logged = True if level == 5 else ("plant_state",) if level == 1 else ("plant_state", "ft_sensor.reading")
    station = add_station(builder, scenario, controller, log=logged, parts=StationParts(sensor=level >= 2))
    if level == 3:  # a reference source that nothing reads yet: its update every step
        builder.AddNamedSystem("reference", ReferenceSource(scenario, period=scenario.plant.time_step))
    if level < 4:
        builder.Connect(_harness.replay(builder, log["t"], log["controller.actuation"]), station.inputs["actuation"])
    return builder.Build(), station.world, station.controller


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--chunk", type=float, default=0.25)
    p.add_argument("--controller", default="neural")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    if args.duration <= 0 or args.repeats < 1 or args.chunk <= 0:
        p.error("--duration and --chunk must be > 0 and --repeats >= 1")
    from scorbot_drake import load_scenario

    scenario = load_scenario("paper")
    log = _harness.record(scenario, args.controller, args.duration)
    sims = {s: _harness.simulator_of(scenario, *build(scenario, args.controller, log, s)) for s in STAGES}
    us, _ = _harness.passes(sims, args.duration, args.chunk, args.repeats, scenario.plant.time_step)
    rows = {}
    for i, s in enumerate(STAGES):
        prev = us[STAGES[i - 1]] if i else [0.0] * args.repeats
        rows[s] = {"us_per_step": statistics.median(us[s]),
                   "increment_us_per_step": statistics.median(a - b for a, b in zip(us[s], prev)),
                   "ratio_to_floor": statistics.median(a / f for a, f in zip(us[s], us["floor"])),
                   "runs_us_per_step": us[s]}
    print(f"\n{args.controller}, paper task, {args.duration:g} s, 1 ms plant step, chunks of {args.chunk:g} s "
          f"interleaved, median of {args.repeats}:")
    print(f"{'stage':12s} {'us/step':>8s} {'increment':>10s} {'/ floor':>8s}")
    for s, row in rows.items():
        print(f"{s:12s} {row['us_per_step']:8.1f} {row['increment_us_per_step']:10.1f} {row['ratio_to_floor']:8.2f}")
    if args.out:
        _harness.merge_into(args.out, "build_up", args.controller,
                            {"duration": args.duration, "repeats": args.repeats, "chunk": args.chunk, "stages": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
