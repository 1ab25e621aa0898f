"""Learning across trials: rbf_force, the rbf networks learning the force error too, on the
paper's task and gains, twice; trial 2 starts from what trial 1 learned, the arm and the task
reset. Prints each trial's figures beside the paper's, and where the learning curve is.

    python examples/trials.py [--controller rbf_force] [--trials 2] [--duration SECONDS] [--out DIR]
"""

import argparse

import scorbot_drake
from scorbot_drake.common.paper import PAPER
from scorbot_drake.runs.trials import run_trials
from scorbot_drake.views.studies import draw_study


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="paper")
    p.add_argument("--controller", default="rbf_force")
    p.add_argument("--trials", type=int, default=2)
    p.add_argument("--duration", type=float, default=None, help="shorten each trial (default: the whole task)")
    p.add_argument("--out", default="out/example_trials")
    args = p.parse_args()

    scenario = scorbot_drake.load_scenario(args.scenario)

    def report(k, m):
        laps = "; ".join(f"lap {lap['lap']} {lap['rms_L_s']:.4f} / {lap['rms_lambda_err']:.4f}" for lap in m["laps"])
        landed = m.get("eps_lambda_after_landing")  # absent from a run that ends within the landing
        paper = f" (paper {PAPER['neural']['eps_s']} / {PAPER['neural']['eps_lambda']})" if m.get("paper_figures_apply") else ""
        print(f"trial {k} ({m['start']}): eps_s = {m['eps_s']:.4f} rad/s, eps_lambda = {m['eps_lambda']:.4f} N{paper}; "
              f"after the landing {'-' if landed is None else f'{landed:.4f} N'}; {laps}")

    run_trials(scenario, args.controller, args.trials, out_dir=args.out, duration=args.duration, on_trial=report)
    draw_study(args.out)  # trials.png, the learning curve
    print(f"the learning curve: {args.out}/trials.png; each trial: {args.out}/trial-1 ...")


if __name__ == "__main__":
    main()
