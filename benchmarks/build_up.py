"""Where the closed loop's time goes, piece by piece: the loop built up from the floor.

    python benchmarks/build_up.py [--duration 10] [--repeats 5] [--chunk 0.25] [--controller neural]
                                  [--out FILE]

The ablation (benchmarks/ablation.py) takes pieces out of the loop and puts replay sources in
their place, which cost about as much as a piece. Here each stage adds one piece to the one
before, so the increments add up, within every repetition, to the whole loop less the floor:

  floor       the plant, table and contact driven by C++ sources replaying a closed-loop run's
              actuation and joint friction; the plant state logged (benchmarks/ablation.py)
  +friction   the joint friction (Drake's SymbolicVectorSystem) in place of its replay
  +sensor     the F/T sensor, its reading logged with the plant state (so it is read every step)
  +reference  the reference source (its update every step; nothing reads it yet)
  +controller the controller reading the plant, the sensor and the reference, driving the plant
              in place of the replayed actuation (its diagnostics not logged)
  +log        the full 1 kHz log as `simulate` records it: the closed loop itself

All stages are built in one process and advance through the task together, `chunk` simulated
seconds each in turn (benchmarks/interleaved.py's scheme), `repeats` times; each increment is the
median over the repetitions of the difference between two neighbouring stages in the same
repetition.
--out FILE merges the figures into FILE (JSON) under "build_up".
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

STAGES = ("floor", "+friction", "+sensor", "+reference", "+controller", "+log")


def build(scenario, controller_name: str, log: dict, stage: str):
    """The diagram of a stage (every piece of the stages before it included)."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput, Multiplexer, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    import ablation
    from scorbot_drake.controllers import make_controller
    from scorbot_drake.diagram import actuation_port
    from scorbot_drake.friction import JointFriction
    from scorbot_drake.reference import ReferenceSource
    from scorbot_drake.sensors import add_force_torque_sensor
    from scorbot_drake.surfaces import surface_from_config
    from scorbot_drake.world import add_world, tip_frame_name

    level = STAGES.index(stage)
    if level == len(STAGES) - 1:  # the closed loop as simulate builds it
        return ablation.build(scenario, controller_name, log, set())

    def replay(builder, values):
        values = np.asarray(values, float).reshape(len(log["t"]), -1)
        source = TrajectorySource(PiecewisePolynomial.ZeroOrderHold(log["t"], values.T))
        return builder.AddSystem(source).get_output_port()

    builder = DiagramBuilder()
    world = add_world(builder, scenario)
    plant, model = world.plant, world.model
    if level >= 1:
        friction = builder.AddNamedSystem("joint_friction", JointFriction(scenario.joint_friction, scenario.disturbance))
        builder.Connect(plant.get_state_output_port(model), friction.get_input_port())
        builder.Connect(friction.GetOutputPort("generalized_force"), plant.get_applied_generalized_force_input_port())
    else:
        builder.Connect(replay(builder, -log["joint_friction"]), plant.get_applied_generalized_force_input_port())
    logged = [plant.get_state_output_port(model)]
    if level >= 2:
        sensor = add_force_torque_sensor(builder, plant, scenario.sensor, time_step=scenario.plant.time_step,
                                         frame_name=tip_frame_name(scenario), surface=surface_from_config(scenario))
        logged.append(sensor.GetOutputPort("reading"))
    if level >= 3:
        reference = builder.AddNamedSystem("reference", ReferenceSource(scenario, period=scenario.plant.time_step))
    controller = None
    if level >= 4:
        controller = builder.AddNamedSystem("controller", make_controller(scenario, controller_name))
        builder.Connect(plant.get_state_output_port(model), controller.GetInputPort("plant_state"))
        builder.Connect(sensor.GetOutputPort("reading"), controller.GetInputPort("sensor_reading"))
        builder.Connect(reference.GetOutputPort("samples"), controller.GetInputPort("reference"))
        builder.Connect(actuation_port(builder, controller), plant.get_actuation_input_port(model))
    else:
        builder.Connect(replay(builder, log["controller.actuation"]), plant.get_actuation_input_port(model))
    if len(logged) == 1:
        LogVectorOutput(logged[0], builder, scenario.plant.time_step)
    else:
        mux = builder.AddSystem(Multiplexer([p.size() for p in logged]))
        for i, port in enumerate(logged):
            builder.Connect(port, mux.get_input_port(i))
        LogVectorOutput(mux.get_output_port(), builder, scenario.plant.time_step)
    return builder.Build(), world, controller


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
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import ablation
    import interleaved
    from scorbot_drake import load_scenario

    scenario = load_scenario("paper")
    log = ablation.record(scenario, args.controller, args.duration)
    sims = {s: ablation.simulator_of(scenario, *build(scenario, args.controller, log, s)) for s in STAGES}
    us, _ = interleaved.passes(sims, args.duration, args.chunk, args.repeats, scenario.plant.time_step)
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
        ablation.merge_into(args.out, "build_up", args.controller,
                            {"duration": args.duration, "repeats": args.repeats, "chunk": args.chunk, "stages": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
