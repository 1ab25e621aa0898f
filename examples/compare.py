"""The paper's comparison from Python: the neural controller (over several seeds of its random
input weights D) against the adaptive model-based one, dry friction left out of its model, and
the hybrid PD baseline, on the same task, in parallel processes.

    python examples/compare.py [--scenario tuned] [--seeds 3] [--duration S] [--out DIR]

Writes DIR/compare.json, compare.md (the table beside the paper's), compare.png (||L s|| and
lambda_err overlaid) and every run's log under DIR/runs/.
"""

import argparse

import scorbot_drake
from scorbot_drake.compare import compare, print_progress


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="paper")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--out", default="out/compare_example")
    args = p.parse_args()

    scenario = scorbot_drake.load_scenario(args.scenario)
    result = compare(scenario, args.out, seeds=args.seeds, duration=args.duration, progress=print_progress)
    for name, c in result["controllers"].items():
        eps = c["summary"].get("eps_s")
        if eps:
            print(f"{name:9s} eps_s = {eps['mean']:.4f} rad/s over {c['summary']['completed']} run(s)"
                  f" (spread {eps['std']:.4f})")
        else:
            print(f"{name:9s} did not complete: {c['runs'][0]['reason']}")
    print(f"table: {args.out}/compare.md")


if __name__ == "__main__":
    main()
