"""A sweep: the force integral gain K_I of the tuned preset, from 0 (the paper's law) up.

Each value is one closed-loop run; the table shows how the steady force error that (P-29)
predicts for the paper's law is removed by the integral action.

    python examples/sweep.py [--duration SECONDS] [--values 0 25 100]
"""

import argparse
import copy

import scorbot_drake


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=6.0)
    p.add_argument("--values", type=float, nargs="+", default=[0.0, 10.0, 25.0, 100.0])
    args = p.parse_args()

    base = scorbot_drake.load_scenario("tuned")
    print(f"{'K_I':>8s} {'eps_s':>10s} {'eps_lambda':>11s} {'mean err':>10s} {'status':>10s}")
    for k_i in args.values:
        scenario = copy.deepcopy(base)
        scenario.controller.K_I = k_i
        m = scorbot_drake.simulate(scenario, controller="neural", duration=args.duration)
        after = m.get("mean_lambda_err_after_ramp")  # absent from a run shorter than the ramp (figures_absent)
        print(f"{k_i:8.1f} {m['eps_s']:10.4f} {m['eps_lambda']:11.4f} {'-' if after is None else f'{after:+.4f}':>10s} "
              f"{m['status']:>10s}")


if __name__ == "__main__":
    main()
