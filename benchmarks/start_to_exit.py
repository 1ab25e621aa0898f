"""From start to exit: `scorbot-drake simulate --scenario paper --out DIR` (the run, its log,
metrics, figures and report) against its own loop.

Each repetition is one process, timed from its start to its exit; the loop's own time is the
run's `wall_time` in DIR/metrics.json (from the simulator's start to the end of the last step),
so the two come from the same run and the machine's noise weighs on both alike. The difference
is what a user waits besides the loop: the start-up (imports, the reference, the diagram), the
metrics, the log and the report with its figures. Printed: each repetition and the median of
the differences, beside the target (at most 2 s).

    python benchmarks/start_to_exit.py [--repeats 3] [--duration SECONDS] [--out results.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _harness  # noqa: E402

TARGET = 2.0
"""The most the whole job may take besides its loop [s]."""


def one_run(duration: float | None, report: bool) -> dict:
    exe = Path(sys.executable).with_name("scorbot-drake")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        cmd = [str(exe), "simulate", "--scenario", "paper", "--out", str(out), "--quiet"]
        cmd += ["--duration", str(duration)] if duration else []
        cmd += [] if report else ["--no-report"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        total = time.perf_counter() - t0
        loop = json.loads((out / "metrics.json").read_text())["wall_time"]
        assert (out / "report.html").is_file() == report
    return {"start_to_exit": total, "loop": loop, "besides_loop": total - loop}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the whole task)")
    p.add_argument("--out", default=None, help="merge the figures into this JSON file (section start_to_exit)")
    args = p.parse_args(argv)
    figures = {}
    for case, report in (("with_report", True), ("no_report", False)):
        runs = [one_run(args.duration, report) for _ in range(args.repeats)]
        for r in runs:
            print(f"  {case:12s} start to exit {r['start_to_exit']:6.2f} s, loop {r['loop']:6.2f} s, "
                  f"besides the loop {r['besides_loop']:5.2f} s")
        median = statistics.median(r["besides_loop"] for r in runs)
        figures[case] = {"runs": runs, "median_besides_loop": median}
        print(f"{case}: median besides the loop {median:.2f} s" + (f" (target <= {TARGET:g} s: "
              f"{'met' if median <= TARGET else 'NOT met'})" if report else ""))
    if args.out:
        _harness.merge_into(Path(args.out), "start_to_exit", "paper", figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
