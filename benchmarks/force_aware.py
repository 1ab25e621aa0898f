"""The force-aware learning signal, r = L s - k_lambda J_h^T lambda_err, for every learning
compensator: its figures over a grid of k_lambda on the paper and tuned presets.

Each run is the whole 21 s task from a cold start (the compensator's own initial state); printed
and written per (preset, controller, k_lambda): the status, eps_s and eps_lambda over the whole
run, lap 2's RMS ||L s|| and RMS lambda_err, and the largest |lambda_err| of lap 1. A run is
counted stable when it completes with lap 2's RMS lambda_err under 1 N and lap 2 no worse than
lap 1 (the learning settles rather than grows). The stable range each compensator's docs state,
and the range its check warns outside, come from this table.

    python benchmarks/force_aware.py [--presets paper tuned] [--controllers rbf_force ...]
                                     [--k 0.1 0.3 1 ...] [--duration S] [--workers N] [--out F]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

CONTROLLERS = ("neural_force", "rbf_force", "two_layer_force", "adaptive_force")
GRID = (0.0, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0)
STABLE_LAP2_RMS = 1.0
"""Lap 2's RMS lambda_err under which a run counts as stable [N]."""


def one_run(job: tuple) -> dict:
    preset, controller, k_lambda, duration = job
    import warnings

    from scorbot_drake.runs.simulate import simulate
    from scorbot_drake.scenario.schema import load_scenario

    scenario = load_scenario(preset)
    setattr(getattr(scenario.controller, controller), "k_lambda", float(k_lambda))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the range check's own warning: this table is where it comes from
        m = simulate(scenario, controller=controller, duration=duration)
    laps = m.get("laps") or []
    row = {"preset": preset, "controller": controller, "k_lambda": k_lambda, "status": m["status"],
           "stopped_at": m.get("stopped_at"), "eps_s": m.get("eps_s"), "eps_lambda": m.get("eps_lambda")}
    for lap in laps:
        row[f"lap{lap['lap']}_rms_L_s"] = lap["rms_L_s"]
        row[f"lap{lap['lap']}_rms_lambda_err"] = lap["rms_lambda_err"]
    row["stable"] = bool(m["status"] == "completed" and len(laps) >= 2
                         and laps[1]["rms_lambda_err"] < STABLE_LAP2_RMS
                         and laps[1]["rms_lambda_err"] <= laps[0]["rms_lambda_err"])
    return row


def _fmt(x, digits=4):
    return "-" if x is None else f"{x:.{digits}f}"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--presets", nargs="+", default=["paper", "tuned"])
    p.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    p.add_argument("--k", nargs="+", type=float, default=list(GRID), help="the k_lambda grid")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the whole task)")
    p.add_argument("--workers", type=int, default=os.cpu_count())
    p.add_argument("--out", default=None, help="write the rows to this JSON file")
    args = p.parse_args(argv)
    jobs = [(pr, c, k, args.duration) for pr in args.presets for c in args.controllers for k in args.k]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(one_run, jobs))
    print("| preset | controller | k_lambda | status | eps_s | eps_lambda | lap 2 RMS ||L s|| | lap 2 RMS lambda_err | stable |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        status = r["status"] if r["status"] == "completed" else f"{r['status']} at {r['stopped_at']:.2f} s"
        print(f"| {r['preset']} | {r['controller']} | {r['k_lambda']:g} | {status} | {_fmt(r['eps_s'])} | "
              f"{_fmt(r['eps_lambda'])} | {_fmt(r.get('lap2_rms_L_s'))} | {_fmt(r.get('lap2_rms_lambda_err'))} | "
              f"{'yes' if r['stable'] else 'no'} |")
    if args.out:
        Path(args.out).write_text(json.dumps({"rows": rows}, indent=2) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
