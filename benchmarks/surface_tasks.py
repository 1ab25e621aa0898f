"""The surface scenarios, run whole: their figures for README, and (P-29) on each surface.

For each scenario in SCENARIOS it runs the neural controller twice, in parallel processes:
- with the scenario's own gains (the tuned preset's, stiffer on the pipe and the ball), for the
  README's table: eps_s, eps_lambda, after the ramps RMS and max |lambda_err|, the tip's error
  from the path (RMS, max) and T / lambda while sliding; and the figure of its path
  (docs/figures/surface_NAME.png);
- with the paper's gains (Lambda = 1, K_D = 1, K_F = 3, K_I = 0, F_W = 4), to set the force
  error that (P-29) predicts beside the measured one. The law learns only what L^T sees; the
  part of f along J_h^T stays, and the steady force error is it over (K_F + 1):
      lambda_err ~ -lambda_0 / (K_F + 1),   lambda_0 = J_h (G - f_hat) / (J_h J_h^T),
  G the gravity torques (Drake, the controller's plant). lambda_G = J_h G / (J_h J_h^T) alone is
  gravity's share along the normal, which the surface's tilt changes: on the incline and round
  the pipe the normal leans away from the vertical.

    python benchmarks/surface_tasks.py [--duration S] [--only NAME ...] [--no-figures]

writes benchmarks/surface_tasks.json (and the figures). About 5 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import copy
import json
import shutil
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ["table_square", "table_figure8", "incline", "pipe", "ball"]
KEYS = ["status", "stopped_at", "eps_s", "eps_lambda", "rms_lambda_err_after_ramps", "max_abs_lambda_err_after_ramps",
        "tip_error_rms_after_ramps", "tip_error_max_after_ramps", "mean_T_over_lambda_sliding",
        "tip_error_tangential_rms_after_ramps", "tip_sink_mean_after_ramps", "max_W_fro",
        "saturated_fraction", "real_time_factor"]


def paper_gains(scenario):
    """The scenario with the paper's gains of the hybrid law and the networks (SPEC section 4)."""
    from scorbot_drake.control.registry import ControllerConfig

    s = copy.deepcopy(scenario)
    s.controller = ControllerConfig()
    s.name = scenario.name + "_paper_gains"
    return s


def p29(scenario, log) -> dict:
    """(P-29)'s prediction along the run (after the ramps, every 50th sample)."""
    from scorbot_drake.model.kinematics import ConstraintKinematics
    from scorbot_drake.task.reference import TaskReference

    kin = ConstraintKinematics.from_scenario(scenario)
    plant = kin.plant
    ctx = plant.CreateDefaultContext()
    task = TaskReference.timed(scenario)
    t = log["t"]
    rows = []
    for k in np.flatnonzero(t > max(task.ramp_time, task.force_ramp_time))[::50]:
        q = log["plant_state"][k, :5]
        plant.SetPositions(ctx, q)
        G = -plant.CalcGravityGeneralizedForces(ctx)
        J_h = kin.evaluate(q).J_h[0]
        lambda_G = J_h @ G / (J_h @ J_h)
        lambda_0 = J_h @ (G - log["controller.f_hat"][k]) / (J_h @ J_h)
        rows.append((lambda_G, -lambda_0 / (scenario.controller.K_F + 1), log["controller.lambda_err"][k, 0]))
    a = np.array(rows)
    return {
        "gravity_along_normal_N": [float(a[:, 0].min()), float(a[:, 0].max())],
        "predicted_lambda_err_mean_N": float(a[:, 1].mean()),
        "measured_lambda_err_mean_N": float(a[:, 2].mean()),
        "prediction_error_max_N": float(np.abs(a[:, 1] - a[:, 2]).max()),
    }


def p29_on_path(scenario) -> dict:
    """(P-29)'s bound on the desired path, before any run: gravity's share along the normal,
    lambda_G = J_h G / (J_h J_h^T) at q_d, over (K_F + 1) of the paper's gains (f_hat = 0 along
    J_h: nothing of it is learned)."""
    from scorbot_drake.task.reference import TaskReference

    ref = TaskReference(scenario)
    kin = ref.kinematics
    plant = kin.plant
    ctx = plant.CreateDefaultContext()
    task = ref.task
    lam = []
    for t in np.arange(max(task.ramp_time, task.force_ramp_time), ref.duration, 0.05):
        q = ref.at(t).q_d
        plant.SetPositions(ctx, q)
        G = -plant.CalcGravityGeneralizedForces(ctx)
        J_h = kin.evaluate(q).J_h[0]
        lam.append(J_h @ G / (J_h @ J_h))
    lam = np.array(lam)
    K_F = paper_gains(scenario).controller.K_F
    return {"gravity_along_normal_on_path_N": [float(lam.min()), float(lam.max())],
            "bound_on_path_N": [float(-lam.max() / (K_F + 1)), float(-lam.min() / (K_F + 1))]}


def run_one(job):
    name, which, duration, out_root = job
    from scorbot_drake.runs.run_folder import load_run
    from scorbot_drake.runs.simulate import simulate
    from scorbot_drake.scenario.schema import load_scenario
    from scorbot_drake.views.plots import plot_path

    s = load_scenario(name)
    if which == "paper_gains":
        s = paper_gains(s)
    out = Path(out_root) / f"{name}_{which}"
    if out.exists():
        shutil.rmtree(out)
    m = simulate(s, controller="neural", out_dir=out, duration=duration)
    row = {k: m.get(k) for k in KEYS}
    if m["status"] == "completed":
        log = load_run(out)
        if which == "paper_gains":
            row["p29"] = p29(s, log) | p29_on_path(s)
        else:
            row["figure"] = str(plot_path(s, log, out / "fig7_path.png"))
    return name, which, row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=None, help="shorten each run [s]")
    ap.add_argument("--only", nargs="+", default=SCENARIOS, choices=SCENARIOS)
    ap.add_argument("--no-figures", action="store_true", help="do not copy the figures to docs/figures")
    ap.add_argument("--out", default=str(ROOT / "out" / "surfaces"))
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "surface_tasks.json"))
    ap.add_argument("--bound-only", action="store_true", help="only add (P-29)'s bound on each desired path to the JSON")
    args = ap.parse_args(argv)
    if args.bound_only:
        from scorbot_drake.scenario.schema import load_scenario

        data = json.loads(Path(args.json).read_text())
        for name in args.only:
            bound = p29_on_path(load_scenario(name))
            data["results"][name]["paper_gains"].setdefault("p29", {}).update(bound)
            print(f"{name:14s} {bound}")
        Path(args.json).write_text(json.dumps(data, indent=2) + "\n")
        return 0
    jobs = [(n, w, args.duration, args.out) for n in args.only for w in ("own_gains", "paper_gains")]
    results: dict = {}
    with ProcessPoolExecutor(max_workers=2) as pool:
        for name, which, row in pool.map(run_one, jobs):
            results.setdefault(name, {})[which] = row
            print(f"{name:14s} {which:12s} " + ", ".join(
                f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items() if k in KEYS[:9]))
            if "p29" in row:
                print(f"{'':27s}(P-29): {row['p29']}")
            if "figure" in row and not args.no_figures:
                shutil.copy(row["figure"], ROOT / "docs" / "figures" / f"surface_{name}.png")
    Path(args.json).write_text(json.dumps({"duration": args.duration, "results": results}, indent=2) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
