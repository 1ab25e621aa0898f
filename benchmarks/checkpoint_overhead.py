"""What the checkpoints cost: the paper task with its log written to DIR every 1 s of simulated
time (the default) against the same run checkpointed once, at its end; repetitions interleaved
in one process, wall time of the simulation loop and of the whole simulate() call (with the final
log.npz and metrics). These machines are noisy (two runs of the same code differ by 10% and
more), so the run also times its own checkpoint work (collecting the new samples, the checks,
the writes: metrics["checkpoint_wall_time"]), and its share of the loop is the figure to read.

    python benchmarks/checkpoint_overhead.py [--repeats 3] [--duration 21]

writes benchmarks/checkpoint_overhead.json.
"""

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "checkpoint_overhead.json"))
    args = ap.parse_args(argv)
    s = load_scenario("paper")
    rows = {"every_1s": [], "at_end_only": []}
    simulate(s, duration=0.5)  # the compiled kernels loaded before the clock starts
    for _ in range(args.repeats):
        for label, period in (("every_1s", 1.0), ("at_end_only", 1e9)):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                m = simulate(s, out_dir=tmp, duration=args.duration, checkpoint_period=period)
                total = time.perf_counter() - t0
            rows[label].append({"loop_wall_s": m["wall_time"], "simulate_wall_s": total,
                                "checkpoint_wall_s": m["checkpoint_wall_time"]})
            print(f"{label:12s} loop {m['wall_time']:.2f} s (checkpoints {m['checkpoint_wall_time']:.3f} s), "
                  f"simulate() {total:.2f} s", flush=True)
    med = {k: statistics.median(r["loop_wall_s"] for r in v) for k, v in rows.items()}
    ratios = [a["loop_wall_s"] / b["loop_wall_s"] for a, b in zip(rows["every_1s"], rows["at_end_only"])]
    share = [r["checkpoint_wall_s"] / (r["loop_wall_s"] - r["checkpoint_wall_s"]) for r in rows["every_1s"]]
    out = {"runs": rows, "median_loop_wall_s": med, "overhead_per_repeat": [r - 1 for r in ratios],
           "overhead_median": statistics.median(ratios) - 1, "checkpoint_share_of_loop": share,
           "checkpoint_share_median": statistics.median(share)}
    print(f"checkpoint work, timed in the run: median {100 * out['checkpoint_share_median']:.2f}% of the rest of the "
          f"loop (per repetition {', '.join(f'{100 * x:.2f}%' for x in share)})")
    print(f"loop wall, every 1 s against none: median {100 * out['overhead_median']:+.1f}% "
          f"(per repetition {', '.join(f'{100 * (r - 1):+.1f}%' for r in ratios)}; machine noise included)")
    Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
