"""How the paper's controller degrades when it runs as on the arm, by control rate.

    python benchmarks/hardware_rates.py [--duration 21] [--periods 0 0.001 0.002 0.005 0.01]

Runs scenarios/hardware.yaml (encoders, F/T noise and low-pass, one sample of delay) with its
control period set to each value (0: the ideal controller of the paper runs, at every plant
step with exact states), in parallel processes, and prints eps_s, eps_lambda (the arm's), the
controller's own measured ones (its encoders and held sensor) and the largest |lambda_err| after
the ramp per rate; writes benchmarks/hardware_rates.json.
"""

import argparse
import json
import multiprocessing
from pathlib import Path


def run(period: float, duration: float) -> dict:
    from scorbot_drake import load_scenario, simulate

    s = load_scenario("hardware")
    s.hardware.control_period = period
    if period == 0:  # the ideal: no encoders, no sensor noise
        s.sensor.force_noise_std = s.sensor.torque_noise_std = s.sensor.cutoff_frequency = 0.0
    m = simulate(s, controller="neural", duration=duration)
    keep = ("status", "stopped_at", "reason", "eps_s", "eps_lambda", "measured", "max_abs_lambda_err_after_ramp",
            "max_W_fro", "saturated_fraction", "real_time_factor")
    return {"control_period": period, **{k: m.get(k) for k in keep}}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0)
    p.add_argument("--periods", type=float, nargs="+", default=[0.0, 0.001, 0.002, 0.005, 0.01])
    p.add_argument("--out", default=str(Path(__file__).with_name("hardware_rates.json")))
    args = p.parse_args()
    with multiprocessing.get_context("spawn").Pool() as pool:
        rows = pool.starmap(run, [(T, args.duration) for T in args.periods])
    Path(args.out).write_text(json.dumps({"duration": args.duration, "rows": rows}, indent=2) + "\n")
    print(f"paper preset, scenarios/hardware.yaml, {args.duration:g} s:")
    print(f"{'rate':>10s} {'eps_s rad/s':>12s} {'eps_lambda N':>13s} {'measured':>17s} {'max |lambda_err| N':>19s} "
          f"{'max ||W||':>10s}  status")
    for r in rows:
        rate = "ideal" if r["control_period"] == 0 else f"{1 / r['control_period']:.0f} Hz"
        seen = r.get("measured") or {}
        measured = f"{seen['eps_s']:.4f} / {seen['eps_lambda']:.3f}" if seen else "-"
        print(f"{rate:>10s} {r['eps_s']:12.4f} {r['eps_lambda']:13.4f} {measured:>17s} "
              f"{r['max_abs_lambda_err_after_ramp'] or float('nan'):19.3f} {r['max_W_fro'] or float('nan'):10.2f}  "
              f"{r['status']}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
