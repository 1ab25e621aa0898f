"""How fast the closed loop runs, against the plant alone (`make bench`).

    python benchmarks/speed.py [--duration 21] [--repeats 5] [--out benchmarks/results.json]

Measures, one case at a time, each in a fresh process (so that its peak memory is its own), on
the paper task at the plant step of 1 ms:

  floor     the same plant, table and contact, with the controller and the joint friction
            replaced by C++ sources that replay the actuation and the friction torques logged
            from a neural run: no Python in the loop, the cost of the physics alone;
  station   the same replay with the joint friction (Drake's SymbolicVectorSystem) and the F/T
            sensor (one Python callback a step) in the loop;
  neural    the paper's closed loop, logging every signal at 1 kHz (as `simulate` runs);
  neural_log10ms  the same, logging every 10 ms (scenario `log_period: 0.01`, for sweeps);
  adaptive  the model-based comparison controller, the same way;
  cli       `scorbot-drake simulate --scenario paper` as a process, timed from its start to its
            exit (start-up included; its us/step is the whole wall time over the plant steps).

For each: wall time and real-time factor (median of the repetitions, each repetition running
the cases back to back so that a noisy machine weighs on all alike), the ratio to the floor
measured in the same repetition, microseconds per plant step, the controller's callbacks (calls
per plant step and microseconds per call, from a 1 s run of their own with the controller's
profiling on, the timed run having none: its inputs-only `signals`, the state-dependent `step`
(the packed diagnostics output, whose first slice the plant reads) and the `derivatives`;
`derivatives` includes the `signals` it triggers, and `signals` the upstream work its input
ports pull, i.e. the F/T sensor's reading), the controller's share of a step (the case's us/step
less the station's, in the same repetition), the integrator's derivative evaluations, and peak
memory (resident set). The neural run also writes its log.npz once, to report its size on disk.
Prints a table and writes the figures to --out.

The cases run one after the other, each in a fresh process, so their ratios to the floor carry
the machine's drift between processes; the targets on the ratios are checked by
benchmarks/interleaved.py, which runs the cases side by side in short chunks (`make bench` runs
both). The CLI's real-time factor is this script's.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import _harness

CASES = ("floor", "station", "neural", "neural_log10ms", "adaptive", "cli")


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # kB on Linux


def record_replay(duration: float, path: str) -> None:
    """A neural run's actuation and joint friction (and q), saved for the replay cases."""
    import numpy as np

    from scorbot_drake import load_scenario

    np.savez(path, **_harness.replay_of(_harness.record(load_scenario("paper"), "neural", duration)))


def run_cli(duration: float) -> dict:
    """`scorbot-drake simulate --scenario paper` as a user runs it, timed from process start to
    exit (start-up, the reference, the run and the metrics)."""
    import subprocess

    exe = Path(sys.executable).with_name("scorbot-drake")
    cmd = [str(exe), "simulate", "--scenario", "paper", "--controller", "neural", "--quiet", "--duration", str(duration)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    return {"case": "cli", "wall_time": wall, "real_time_factor": duration / wall,
            "us_per_step": 1e6 * wall / round(duration / 0.001), "derivative_evaluations": 0,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}


def run_case(case: str, duration: float, replay_path: str, log_dir: str | None) -> dict:
    """One case, in this process; returns its figures."""
    if case == "cli":
        return run_cli(duration)
    import numpy as np
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    from scorbot_drake import load_scenario
    from scorbot_drake.runs.simulate import prepare
    from scorbot_drake.task.reference import initial_state

    scenario = load_scenario("paper")
    controller = None
    if case in ("floor", "station"):
        with np.load(replay_path) as f:
            replay = {k: f[k] for k in f.files}
        diagram, world = _harness.replay_diagram(scenario, replay, with_station=case == "station")
        simulator = Simulator(diagram)
        ApplySimulatorConfig(scenario.simulator, simulator)
        context = simulator.get_mutable_context()
        q0, v0 = initial_state(scenario)
        world.plant.SetPositions(world.plant.GetMyMutableContextFromRoot(context), q0)
    else:
        if case == "neural_log10ms":
            scenario.log_period = 0.01
        from scorbot_drake.control.registry import make_controller

        station, context, simulator = prepare(scenario, make_controller(scenario, case.split("_")[0]))
        controller = station.controller
    simulator.Initialize()
    if controller is not None:
        # Load the compiled kernels (numba's cache) before the clock starts: one evaluation
        # of the law's output and derivatives at the initial state, on a copy of the context
        # (so that the run's own cache starts empty and every step is counted).
        warm = controller.GetMyContextFromRoot(context.Clone())
        controller.GetOutputPort("actuation").Eval(warm)
        controller.EvalTimeDerivatives(warm)
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    steps = round(duration / scenario.plant.time_step)
    out = {
        "case": case,
        "wall_time": wall,
        "real_time_factor": duration / wall,
        "us_per_step": 1e6 * wall / steps,
        "derivative_evaluations": simulator.get_integrator().get_num_derivative_evaluations(),
        "peak_rss_mb": _peak_rss_mb(),
    }
    if case in ("floor", "station"):
        plant = world.plant
        q_end = plant.GetPositions(plant.GetMyContextFromRoot(context))
        out["replay_q_deviation_at_end"] = float(np.max(np.abs(q_end - replay["q"][-1])))
    if controller is not None:  # the callbacks, timed in a run of their own (timing costs time)
        profiled, _, sim = prepare(scenario, make_controller(scenario, case.split("_")[0], profile=True))
        sim.Initialize()
        sim.AdvanceTo(min(duration, 0.05))
        profiled.controller.stats.reset()
        sim.AdvanceTo(min(duration, 0.05) + min(duration, 1.0))
        out["callbacks"] = profiled.controller.stats.summary(round(min(duration, 1.0) / scenario.plant.time_step))
    if log_dir and case == "neural":
        from scorbot_drake.runs.simulate import simulate

        m = simulate(scenario, controller="neural", out_dir=log_dir, duration=duration)
        out["log_mb"] = (Path(log_dir) / "log.npz").stat().st_size / 1e6
        out["log_peak_rss_mb"] = _peak_rss_mb()
        out["eps_s"] = m["eps_s"]
    return out


def _in_process(args):
    return run_case(*args)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0, help="simulated seconds per case (default: the whole task)")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    p.add_argument("--out", default=str(Path(__file__).with_name("results.json")))
    args = p.parse_args(argv)
    if args.duration <= 0 or args.repeats < 1:
        p.error("--duration must be > 0 and --repeats >= 1")

    ctx = multiprocessing.get_context("spawn")
    runs: dict[str, list[dict]] = {c: [] for c in args.cases}
    with tempfile.TemporaryDirectory() as tmp:
        replay = os.path.join(tmp, "replay.npz")
        with ctx.Pool(1) as pool:
            pool.apply(record_replay, (args.duration, replay))
        for r in range(args.repeats):
            for case in args.cases:
                log_dir = os.path.join(tmp, "log") if r == 0 else None
                with ctx.Pool(1) as pool:  # a fresh process per case: its own peak memory
                    res = pool.apply(_in_process, ((case, args.duration, replay, log_dir),))
                runs[case].append(res)
                print(f"  repeat {r + 1}/{args.repeats} {case:9s} {res['real_time_factor']:6.2f}x real time, "
                      f"{res['us_per_step']:7.1f} us/step", flush=True)

    summary = {}
    for case, rs in runs.items():
        s = {
            "wall_time": statistics.median(x["wall_time"] for x in rs),
            "real_time_factor": statistics.median(x["real_time_factor"] for x in rs),
            "us_per_step": statistics.median(x["us_per_step"] for x in rs),
            "derivative_evaluations": rs[0]["derivative_evaluations"],
            "peak_rss_mb": max(x["peak_rss_mb"] for x in rs),
        }
        if "floor" in runs:
            s["ratio_to_floor"] = statistics.median(x["wall_time"] / f["wall_time"] for x, f in zip(rs, runs["floor"]))
        if "station" in runs and case in ("neural", "neural_log10ms", "adaptive"):
            # What the controller adds to the station: its callbacks, its reference source, the
            # loggers of its signals; measured in the same repetition as the station.
            s["controller_share_us_per_step"] = statistics.median(
                x["us_per_step"] - st["us_per_step"] for x, st in zip(rs, runs["station"])
            )
        if "callbacks" in rs[0]:
            s["callbacks"] = {
                name: {
                    "calls_per_step": rs[0]["callbacks"][name]["calls_per_step"],
                    "us_per_call": statistics.median(x["callbacks"][name]["us_per_call"] for x in rs),
                }
                for name in rs[0]["callbacks"]
            }
        for key in ("log_mb", "log_peak_rss_mb", "replay_q_deviation_at_end", "eps_s"):
            if key in rs[0]:
                s[key] = rs[0][key]
        summary[case] = s
    result = {
        "duration": args.duration,
        "repeats": args.repeats,
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": sys.version.split()[0],
                    "processor": platform.processor()},
        "cases": summary,
        "runs": runs,
    }
    try:
        from importlib.metadata import version

        result["machine"]["drake"] = version("drake")
    except Exception:  # not installed from a wheel: leave it out
        pass
    previous = json.loads(Path(args.out).read_text()) if Path(args.out).exists() else {}
    for key in ("ablation", "build_up", "interleaved"):  # the other benchmarks' figures, kept beside these
        if key in previous:
            result[key] = previous[key]
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n")

    print(f"\npaper task, {args.duration:g} s simulated, 1 ms plant step, median of {args.repeats}:")
    print(f"{'case':9s} {'wall s':>7s} {'x real time':>11s} {'/ floor':>8s} {'us/step':>8s} {'deriv evals':>11s} {'peak MB':>8s}")
    for case, s in summary.items():
        print(f"{case:9s} {s['wall_time']:7.2f} {s['real_time_factor']:11.2f} {s.get('ratio_to_floor', float('nan')):8.2f} "
              f"{s['us_per_step']:8.1f} {s['derivative_evaluations']:11d} {s['peak_rss_mb']:8.0f}")
    for case, s in summary.items():
        if "controller_share_us_per_step" in s:
            print(f"  {case:9s} controller's share of a step (its us/step less the station's): "
                  f"{s['controller_share_us_per_step']:.1f} us")
        for name, c in s.get("callbacks", {}).items():
            print(f"  {case:9s} {name:12s} {c['calls_per_step']:4.1f} per step, {c['us_per_call']:7.1f} us per call")
    if "log_mb" in summary.get("neural", {}):
        print(f"  neural log.npz of the run: {summary['neural']['log_mb']:.1f} MB on disk")
    targets = (("cli", "real_time_factor", ">=", 3.0),)  # the ratios' targets: benchmarks/interleaved.py
    for case, key, op, limit in targets:
        if case in summary and key in summary[case]:
            v = summary[case][key]
            met = v <= limit if op == "<=" else v >= limit
            print(f"  target: {case} {key} {v:.2f} {op} {limit} ({'met' if met else 'not met'})")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
