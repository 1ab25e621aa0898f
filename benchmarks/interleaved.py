"""The loop's cost against the floor, with the cases interleaved in short chunks in one process.

    python benchmarks/interleaved.py [--duration 21] [--repeats 3] [--chunk 0.25]
                                     [--cases floor python python_loop neural adaptive] [--out FILE]

This machine's speed drifts by tens of percent over seconds (a shared virtual machine), so cases
run one after the other see different machines. Here every case's simulator is built once, in
one process, and all of them advance through the paper task together, `chunk` simulated seconds
each in turn: a slow second of the machine falls on all cases alike. Each repetition runs the
whole task; its ratio of a case to the floor is the case's total wall time over the floor's in
that repetition, and the figure is the median over the repetitions (with the median of the
per-chunk ratios beside it).

  floor     the plant, table and contact driven by C++ sources replaying a neural run's
            actuation and joint friction (benchmarks/_harness.py's floor, as speed.py's);
  python    the floor with the actuation from the least a Python controller does: a LeafSystem
            with 69 continuous states (derivatives zero) that reads the plant state and the
            weld's reaction forces and outputs the replayed actuation: what having Python in
            the loop costs before any work is done in it;
  python_loop  the project's whole loop as `simulate` runs it (joint friction, F/T sensor,
            reference source, full 1 kHz log) with that least Python controller in place of the
            law: it reads the plant state, the sensor's reading and the reference, and outputs
            the replayed actuation. What any Python controller costs in this loop before its law
            does any work: the bound a faster law in Python can approach, not pass.
  neural, adaptive, ...  the closed loop of that controller as `simulate` runs it, full 1 kHz log.

--out FILE merges the figures into FILE (JSON) under "interleaved".
"""

from __future__ import annotations

import argparse
import statistics
import sys

import _harness
import numpy as np
from _harness import passes, run  # noqa: F401  (read from here too)


def minimal_controller(replay: dict, in_the_loop: bool = False):
    """The least a Python controller does: 69 continuous states (derivatives zero), the replayed
    actuation out. Its inputs: the plant state and the weld's reaction forces (the `python`
    case; `weld_index` is set once wired), or with in_the_loop the three ports of a
    HybridForceController (the `python_loop` case; see the module's docstring)."""
    from pydrake.common.value import AbstractValue
    from pydrake.multibody.math import SpatialForce
    from pydrake.systems.framework import LeafSystem

    from scorbot_drake.control.law_kernel import INPUTS

    class MinimalController(LeafSystem):
        def __init__(self):
            super().__init__()
            if in_the_loop:
                self._inputs = [self.DeclareVectorInputPort(name, size) for name, size in INPUTS]
            else:
                self._inputs = [self.DeclareVectorInputPort("plant_state", 10)]
                self._reaction = self.DeclareAbstractInputPort("reaction_forces", AbstractValue.Make([SpatialForce()]))
            self.DeclareContinuousState(69)
            self.DeclareVectorOutputPort("actuation", 5, self._calc, prerequisites_of_calc={self.all_input_ports_ticket()})
            self._zeros = np.zeros(69)
            self.weld_index = None  # the sensor weld's joint index in the plant (the `python` case)

        def SetInitialState(self, context):  # what `prepare` calls on a controller
            pass

        def DoCalcTimeDerivatives(self, context, derivatives):
            derivatives.get_mutable_vector().SetFromVector(self._zeros)

        def _calc(self, context, output):
            for port in self._inputs:
                port.Eval(context)
            if not in_the_loop:
                self._reaction.Eval(context)[self.weld_index]
            k = min(int(round(context.get_time() * 1000.0)), len(replay["u"]) - 1)
            output.SetFromVector(replay["u"][k])

    return MinimalController()


def _replay(scenario, replay: dict, python: bool):
    """The floor's diagram (benchmarks/_harness.py's), or with `python` the minimal Python
    controller in place of the actuation's replay; (simulator, its start context)."""
    from scorbot_drake.common.arm import SENSOR_JOINT

    controller = minimal_controller(replay) if python else None
    diagram, world = _harness.replay_diagram(scenario, replay, with_station=False, controller=controller)
    if controller is not None:
        controller.weld_index = int(world.plant.GetJointByName(SENSOR_JOINT).index())
    return _harness.simulator_of(scenario, diagram, world)


def build_cases(cases, duration: float) -> dict:
    """case name -> (simulator, its start context); the floor replays a neural run."""
    from scorbot_drake import load_scenario
    from scorbot_drake.runs.simulate import prepare

    scenario = load_scenario("paper")
    replay = _harness.replay_of(_harness.record(scenario, "neural", duration))
    sims = {}
    for case in cases:
        if case in ("floor", "python"):
            sims[case] = _replay(scenario, replay, python=case == "python")
        elif case == "python_loop":
            station, context, simulator = prepare(scenario, minimal_controller(replay, in_the_loop=True))
            sims[case] = (simulator, context.Clone())
        else:
            station, context, simulator = prepare(scenario, case)
            sims[case] = (simulator, context.Clone())
    return sims


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--chunk", type=float, default=0.25)
    p.add_argument("--cases", nargs="+", default=["floor", "python", "python_loop", "neural", "adaptive"])
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    if args.duration <= 0 or args.repeats < 1 or args.chunk <= 0 or args.cases[0] != "floor":
        p.error("--duration and --chunk must be > 0, --repeats >= 1, and the first case the floor")
    sims = build_cases(args.cases, args.duration)
    us, all_walls = passes(sims, args.duration, args.chunk, args.repeats)
    ratios = {c: [sum(w[c]) / sum(w["floor"]) for w in all_walls] for c in args.cases}
    chunk_ratios = {c: [statistics.median(a / f for a, f in zip(w[c], w["floor"])) for w in all_walls]
                    for c in args.cases}
    figures = {c: {"us_per_step": statistics.median(us[c]), "ratio_to_floor": statistics.median(ratios[c]),
                   "chunk_ratio_median": statistics.median(chunk_ratios[c]),
                   "real_time_factor": 1e3 / statistics.median(us[c])} for c in args.cases}
    print(f"\npaper task, {args.duration:g} s, chunks of {args.chunk:g} s interleaved, median of {args.repeats}:")
    print(f"{'case':12s} {'us/step':>8s} {'/ floor':>8s} {'chunks':>7s} {'x real time':>11s}")
    for c, f in figures.items():
        print(f"{c:12s} {f['us_per_step']:8.1f} {f['ratio_to_floor']:8.2f} {f['chunk_ratio_median']:7.2f} "
              f"{f['real_time_factor']:11.2f}")
    for case, limit in (("neural", 2.0), ("adaptive", 2.5)):
        if case in figures:
            v = figures[case]["ratio_to_floor"]
            print(f"  target: {case} ratio_to_floor {v:.2f} <= {limit} ({'met' if v <= limit else 'not met'})")
    if args.out:
        _harness.merge_into(args.out, "interleaved", "paper", {"chunk": args.chunk, "duration": args.duration,
                                                               "repeats": args.repeats, "cases": figures})
    return 0


if __name__ == "__main__":
    sys.exit(main())
