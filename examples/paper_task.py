"""The paper task: the neural hybrid controller on the SCORBOT-ER 4pc, two laps of a circle at
10 N, with the paper's gains; then the paper's Figs. 4 to 6.

    python examples/paper_task.py [--scenario paper|tuned|FILE] [--duration SECONDS] [--out DIR]
"""

import argparse

import scorbot_drake
from scorbot_drake.views.plots import plot_run


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="paper")
    p.add_argument("--duration", type=float, default=None, help="shorten the run (default: the whole task)")
    p.add_argument("--out", default="out/example_paper_task")
    args = p.parse_args()

    scenario = scorbot_drake.load_scenario(args.scenario)
    metrics = scorbot_drake.simulate(scenario, controller="neural", out_dir=args.out, duration=args.duration, progress=True)
    print(f"{scenario.name}: eps_s = {metrics['eps_s']:.4f} rad/s (paper 0.0363), "
          f"eps_lambda = {metrics['eps_lambda']:.4f} N (paper 0.0667), status {metrics['status']}")
    for path in plot_run(args.out, joint=2):
        print("wrote", path)


if __name__ == "__main__":
    main()
