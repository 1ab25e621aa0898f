"""An uncertainty study from Python: scenarios drawn around the paper preset (table friction and
link masses), each run by the neural and the adaptive controllers, on the local cores.

    python examples/uncertainty.py [--samples 4] [--duration S] [--out DIR]

Writes DIR/rows.csv (one row per run), summary.json and summary.png; run it again after an
interruption and it finishes what is missing.
"""

import argparse

from scorbot_drake.runs.sweep import sweep


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--samples", type=int, default=4)
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--out", default="out/uncertainty_example")
    args = p.parse_args()
    summary = sweep("paper", ["table.mu=0.1:0.4", "robot.mass_scale=0.8:1.2"], args.samples, args.out,
                    duration=args.duration)
    for name, c in summary["controllers"].items():
        eps = c.get("eps_s")
        print(f"{name:9s} {c['completed']}/{c['runs']} completed"
              + (f", eps_s median {eps['median']:.4f} rad/s" if eps else ""))
    w = summary.get("neural_wins_eps_s")
    if w:
        print(f"neural has the lower eps_s on {w['neural_lower']} of {w['samples_with_both']} samples")
    print(f"rows: {args.out}/rows.csv")


if __name__ == "__main__":
    main()
