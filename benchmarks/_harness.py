"""What the benchmarks share: a run's log, its replays, the floor, simulators, timed passes, JSON.

    record(scenario, "neural", 21.0)         -> a closed-loop run's log (collect_log's arrays)
    replay_of(log)                           -> {t, u, friction, q}: what the floor replays
    replay_diagram(scenario, replay)         -> (the floor's diagram, its World)
    replay(builder, t, values)               -> a C++ source of logged values (a plant input)
    held_replay(builder, t, h, values, holds) -> the same held as a sampled controller input
    simulator_of(scenario, diagram, world)   -> (Simulator, its start context)
    passes(sims, duration, chunk, repeats)   -> microseconds per step of each case, side by side
    merge_into(path, section, key, figures)  -> figures written into a JSON file, the rest kept

It imports no other benchmark (they import it), and Drake only inside its functions (so that a
benchmark's --help stays quick).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np


def record(scenario, controller: str, duration: float) -> dict:
    """A closed-loop run's log (the replays' source), as `simulate` runs it."""
    from scorbot_drake.runs.simulate import collect_log, prepare

    station, context, simulator = prepare(scenario, controller)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    return collect_log(station, context)


def replay_of(log: dict) -> dict:
    """What the floor replays of a run's log: t, the actuation u, the joint friction, q."""
    return {"t": log["t"], "u": log["controller.actuation"], "friction": log["joint_friction"],
            "q": log["plant_state"][:, :5]}


def replay(builder, t, values):
    """A C++ source of the logged values (zero-order hold at the log's times), for a plant
    input (read at the plant's update only); its output port."""
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    values = np.asarray(values, float).reshape(len(t), -1)
    return builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t, values.T))).get_output_port()


def held_replay(builder, t, h: float, values, holds: list):
    """The same, held as the pieces it replaces are, for a controller input: over the step
    after the update at t_k the plant's state is already x_k+1, and the sensor, the reference
    and the plant state then give what the log holds at t_k+1; a ZeroOrderHold takes that at t_k
    (its source's value k + 1 from t_k - h / 2 on) and holds it, so that the controller's
    signals depend on a state, not on time (a time-dependent source would have them computed
    twice a step, once more than in the loop it stands for). Appends (hold, its first value) to
    holds (for `simulator_of`); returns the hold's output port."""
    from pydrake.systems.primitives import TrajectorySource, ZeroOrderHold
    from pydrake.trajectories import PiecewisePolynomial

    values = np.asarray(values, float).reshape(len(t), -1)
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(t - 1.5 * h, values.T)))
    hold = builder.AddSystem(ZeroOrderHold(h, values.shape[1]))
    builder.Connect(source.get_output_port(), hold.get_input_port())
    holds.append((hold, values[0]))
    return hold.get_output_port()


def replay_diagram(scenario, replay_values: dict, with_station: bool = False, controller=None):
    """The floor: the plant, table and contact driven by C++ sources replaying a run's actuation
    and joint friction, the plant state logged. with_station: the station's joint friction and
    F/T sensor (its lambda logged) in place of the friction's replay. controller: a LeafSystem
    with inputs `plant_state` and `reaction_forces` whose actuation replaces the replayed one.
    (diagram, World)."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from scorbot_drake.station.builder import add_station
    from scorbot_drake.station.parts import StationParts

    h = scenario.plant.time_step
    t = replay_values["t"]
    builder = DiagramBuilder()
    station = add_station(builder, scenario, parts=StationParts(friction=with_station, sensor=with_station))
    plant = station.plant
    if with_station:
        LogVectorOutput(station.outputs["lambda"], builder, h)
    else:
        builder.Connect(replay(builder, t, -replay_values["friction"]), station.inputs["applied_generalized_force"])
    if controller is None:
        u = replay(builder, t, replay_values["u"])
    else:
        builder.AddSystem(controller)
        builder.Connect(plant.get_state_output_port(station.world.model), controller.GetInputPort("plant_state"))
        builder.Connect(plant.get_reaction_forces_output_port(), controller.GetInputPort("reaction_forces"))
        u = controller.get_output_port()
    builder.Connect(u, station.inputs["actuation"])
    LogVectorOutput(plant.get_state_output_port(station.world.model), builder, h)
    return builder.Build(), station.world


def simulator_of(scenario, diagram, world, controller=None, holds=()):
    """(a Simulator of diagram, its start context): the arm at q(0), the controller, if any, at
    its initial state, each of `holds` (ZeroOrderHold, value) at its value."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    from scorbot_drake.task.reference import initial_state

    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    world.plant.SetPositions(world.plant.GetMyMutableContextFromRoot(context), initial_state(scenario)[0])
    if controller is not None:
        controller.SetInitialState(controller.GetMyMutableContextFromRoot(context))
    for hold, value in holds:
        hold.SetVectorState(hold.GetMyMutableContextFromRoot(context), value)
    return simulator, context.Clone()


def run(sims: dict, duration: float, chunk: float) -> dict:
    """One pass through the task, the cases advanced `chunk` simulated seconds each in turn:
    case -> list of wall times of its chunks."""
    for simulator, start in sims.values():
        simulator.get_mutable_context().SetTimeStateAndParametersFrom(start)
        simulator.Initialize()
    walls = {case: [] for case in sims}
    t = 0.0
    while t < duration - 1e-9:
        t = min(t + chunk, duration)
        for case, (simulator, _) in sims.items():
            t0 = time.perf_counter()
            simulator.AdvanceTo(t)
            walls[case].append(time.perf_counter() - t0)
    return walls


def passes(sims: dict, duration: float, chunk: float, repeats: int, time_step: float = 0.001):
    """A short pass to load the compiled kernels, then `repeats` passes through the task, each
    printed: (case -> microseconds per plant step of each pass, the passes' walls (`run`))."""
    run(sims, min(0.1, duration), 0.1)
    steps = round(duration / time_step)
    us, all_walls = {case: [] for case in sims}, []
    first = next(iter(sims))
    for r in range(repeats):
        walls = run(sims, duration, chunk)
        all_walls.append(walls)
        for case in sims:
            us[case].append(1e6 * sum(walls[case]) / steps)
        print(f"  repeat {r + 1}/{repeats}: " + ", ".join(
            f"{c} {us[c][-1]:.0f} us/step ({sum(walls[c]) / sum(walls[first]):.2f}x)" for c in sims), flush=True)
    return us, all_walls


def merge_into(path, section: str, key: str, figures: dict) -> None:
    """Writes figures into the JSON file at path under [section][key], keeping the rest of it
    (benchmarks/results.json holds speed.py's figures too)."""
    out = Path(path)
    result = json.loads(out.read_text()) if out.exists() else {}
    result.setdefault(section, {})[key] = figures
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {path} ({section}.{key})")
