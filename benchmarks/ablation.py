"""Where the closed loop's time goes: the neural loop with one piece at a time taken out.

    python benchmarks/ablation.py [--duration 21] [--repeats 3] [--chunk 0.25] [--controller neural]
                                  [--cases ...] [--out FILE]

Records one closed-loop run of the paper task, then builds every case below in one process and
advances them through the task together, `chunk` simulated seconds each in turn
(benchmarks/interleaved.py's scheme), so that a slow second of this noisy machine falls on all
cases alike; each figure is a median over the repetitions of the whole task:

  floor          the plant, table and contact driven by C++ sources replaying the run's actuation
                 and joint friction (no Python in the loop);
  full           the closed loop as `simulate` builds it, with the full 1 kHz log;
  no_logger      the same without any logger;
  no_diagnostics  the logger without the controller's packed diagnostics output;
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
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np


def record(scenario, controller: str, duration: float) -> dict:
    """A closed-loop run's log (the replays' source)."""
    from scorbot_drake.simulate import collect_log, prepare

    station, context, simulator = prepare(scenario, controller)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    return collect_log(station, context)


def build(scenario, controller_name: str, log: dict, out: set[str]):
    """The closed loop with the pieces named in `out` replaced (see the module's docstring):
    (diagram, world, controller, holds), holds the [(ZeroOrderHold, its first value)] that
    `simulator_of` starts."""
    from pydrake.systems.framework import DiagramBuilder, PortDataType
    from pydrake.systems.primitives import LogVectorOutput, Multiplexer, TrajectorySource, ZeroOrderHold
    from pydrake.trajectories import PiecewisePolynomial

    from scorbot_drake.controllers import make_controller
    from scorbot_drake.diagram import actuation_port
    from scorbot_drake.friction import JointFriction
    from scorbot_drake.reference import REFERENCE, ReferenceSource
    from scorbot_drake.sensors import READING, add_force_torque_sensor
    from scorbot_drake.surfaces import surface_from_config
    from scorbot_drake.world import add_world, tip_frame_name

    t = log["t"]
    h = scenario.plant.time_step
    holds = []

    def replay(builder, values):
        """A C++ source of the logged values, for the plant's inputs (read at its update only)."""
        values = np.asarray(values, float).reshape(len(t), -1)
        return builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t, values.T))).get_output_port()

    def held_replay(builder, values):
        """The same, held as the pieces it replaces are, for a controller input: over the step
        after the update at t_k the plant's state is already x_k+1, and the sensor, the
        reference and the plant state then give what the log holds at t_k+1; a ZeroOrderHold
        takes that at t_k (its source's value k + 1 from t_k - h / 2 on) and holds it, so that
        the controller's signals depend on a state, not on time (a time-dependent source would
        have them computed twice a step, once more than in the loop it stands for)."""
        values = np.asarray(values, float).reshape(len(t), -1)
        source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t - 1.5 * h, values.T)))
        hold = builder.AddSystem(ZeroOrderHold(h, values.shape[1]))
        builder.Connect(source.get_output_port(), hold.get_input_port())
        holds.append((hold, values[0]))
        return hold.get_output_port()

    builder = DiagramBuilder()
    world = add_world(builder, scenario)
    plant, model = world.plant, world.model
    ports = {}  # the signals a closed loop logs: name -> port
    if "friction" in out:
        builder.Connect(replay(builder, -log["joint_friction"]), plant.get_applied_generalized_force_input_port())
    else:
        friction = builder.AddNamedSystem("joint_friction", JointFriction(scenario.joint_friction, scenario.disturbance))
        builder.Connect(plant.get_state_output_port(model), friction.get_input_port())
        builder.Connect(friction.GetOutputPort("generalized_force"), plant.get_applied_generalized_force_input_port())
        ports["joint_friction"] = friction.GetOutputPort("friction")
        ports["friction_energy"] = friction.GetOutputPort("friction_energy")
    ports["plant_state"] = plant.get_state_output_port(model)
    if "floor" in out:
        builder.Connect(replay(builder, log["controller.actuation"]), plant.get_actuation_input_port(model))
        LogVectorOutput(plant.get_state_output_port(model), builder, scenario.plant.time_step)
        return builder.Build(), world, None, holds

    reading_log = np.hstack([log[name] for name in READING.names])  # the sensor's packed reading
    reference_log = np.hstack([log[f"reference.{name}"] for name in REFERENCE.names])
    if "sensor" in out:
        sensed = held_replay(builder, reading_log)
    else:
        surface = surface_from_config(scenario)
        sensor = add_force_torque_sensor(builder, plant, scenario.sensor, time_step=scenario.plant.time_step,
                                         frame_name=tip_frame_name(scenario), surface=surface)
        sensed = ports["ft_sensor.reading"] = sensor.GetOutputPort("reading")
    if "reference" in out:
        wanted = held_replay(builder, reference_log)
    else:
        reference = builder.AddNamedSystem("reference", ReferenceSource(scenario, period=scenario.plant.time_step))
        wanted = ports["reference.samples"] = reference.GetOutputPort("samples")
    controller = builder.AddNamedSystem("controller", make_controller(scenario, controller_name))
    sources = {"plant_state": plant.get_state_output_port(model), "sensor_reading": sensed, "reference": wanted}
    logged = {"plant_state": log["plant_state"], "sensor_reading": reading_log, "reference": reference_log}
    for name, port in sources.items():
        if f"port:{name}" in out:
            port = held_replay(builder, logged[name])
        builder.Connect(port, controller.GetInputPort(name))
    # As build_diagram wires it (the packed diagnostics' first slice), or without the diagnostics
    # the controller's own actuation port.
    actuation = controller.GetOutputPort("actuation") if "diagnostics" in out else actuation_port(builder, controller)
    builder.Connect(actuation, plant.get_actuation_input_port(model))
    ports["controller.compensator_state"] = controller.GetOutputPort("compensator_state")
    if "diagnostics" not in out:
        ports["controller.diagnostics"] = controller.GetOutputPort("diagnostics")
    else:
        ports["controller.actuation"] = controller.GetOutputPort("actuation")
    if "logger" not in out:
        entries = [p for p in ports.values() if p.get_data_type() == PortDataType.kVectorValued and p.size() > 0]
        mux = builder.AddSystem(Multiplexer([p.size() for p in entries]))
        for i, p in enumerate(entries):
            builder.Connect(p, mux.get_input_port(i))
        LogVectorOutput(mux.get_output_port(), builder, scenario.plant.time_step)
    return builder.Build(), world, controller, holds


def simulator_of(scenario, diagram, world, controller, holds=()):
    """(a Simulator of diagram, its start context): the arm at q(0), the controller, if any, at
    its initial state, each of `holds` (ZeroOrderHold, value) at its value."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    from scorbot_drake.reference import initial_state

    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    world.plant.SetPositions(world.plant.GetMyMutableContextFromRoot(context), initial_state(scenario)[0])
    if controller is not None:
        controller.SetInitialState(controller.GetMyMutableContextFromRoot(context))
    for hold, value in holds:
        hold.SetVectorState(hold.GetMyMutableContextFromRoot(context), value)
    return simulator, context.Clone()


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
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import interleaved

    from scorbot_drake import load_scenario

    scenario = load_scenario("paper")
    log = record(scenario, args.controller, args.duration)
    cases = ["floor", "full"] + [c for c in args.cases if c not in ("floor", "full")]
    sims = {c: simulator_of(scenario, *build(scenario, args.controller, log, CASES[c])) for c in cases}
    us, _ = interleaved.passes(sims, args.duration, args.chunk, args.repeats, scenario.plant.time_step)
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


def merge_into(path, section: str, controller: str, figures: dict) -> None:
    """Writes figures into the JSON file at path under [section][controller], keeping the rest of
    it (benchmarks/results.json holds speed.py's figures too)."""
    out = Path(path)
    result = json.loads(out.read_text()) if out.exists() else {}
    result.setdefault(section, {})[controller] = figures
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {path} ({section}.{controller})")


if __name__ == "__main__":
    sys.exit(main())
