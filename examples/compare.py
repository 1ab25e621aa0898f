"""The comparison from Python: every compensator of the one hybrid law on the same task, in
parallel processes. The paper's neural networks, Gaussian RBF networks, the two-layer network
of Lewis et al. (both layers tuned), the paper's networks learning the force error too
(neural_force), the adaptive model-based controller (dry friction left out of its model) and the
hybrid PD baseline; those with random parts over several seeds.

    python examples/compare.py [--scenario tuned] [--seeds 3] [--duration S] [--out DIR]
        [--controllers neural adaptive pd]

Writes DIR/compare.json, compare.md (the table beside the paper's), compare.png (||L s|| and
lambda_err overlaid) and every run's log under DIR/runs/.
"""

import argparse

import scorbot_drake
from scorbot_drake.runs.compare import print_progress
from scorbot_drake.views.studies import draw_study


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="paper")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--out", default="out/compare_example")
    p.add_argument("--controllers", nargs="+", default=["neural", "rbf", "two_layer", "neural_force", "adaptive", "pd"])
    args = p.parse_args()

    scenario = scorbot_drake.load_scenario(args.scenario)
    result = scorbot_drake.compare(scenario, args.out, controllers=args.controllers, seeds=args.seeds, duration=args.duration,
                     progress=print_progress)
    for name, c in result["controllers"].items():
        eps, lam = c["summary"].get("eps_s"), c["summary"].get("eps_lambda")
        if eps:
            print(f"{name:12s} eps_s = {eps['mean']:.4f} rad/s, eps_lambda = {lam['mean']:.3f} N over "
                  f"{c['summary']['completed']} run(s) (spread {eps['std']:.4f})")
        else:
            print(f"{name:12s} did not complete: {c['runs'][0]['reason']}")
    draw_study(args.out)  # compare.png
    print(f"table: {args.out}/compare.md")


if __name__ == "__main__":
    main()
