"""What pace a split run holds on this machine: the arm (`station`) and the controller
(`control`) as two processes over LCM, in lockstep and in real time at several paces.

    python benchmarks/split_realtime.py [--duration 21] [--controllers neural rbf_force] [--rates 1 0.5 0.25]
                                        [--periods 0.001 0.002 0.005 0.01] [--repeats N]

Each run is the hardware scenario's task, one process pair at a time (the two cores are theirs),
inside a private network namespace (`unshare -rn`, lo up, the multicast route on lo: no packet
leaves the machine). Prints, per controller and pace, the share of commands within one period,
the late and missing ones, the arm's deadline misses and the machine's pauses, the round trip and
the arm's step (p50 / p99 / max), whether the run kept up, and eps_s and eps_lambda of the
simulated arm's truth (metrics.json's headline: the figures `simulate` reports) beside lockstep's;
writes benchmarks/split_realtime.json.
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCORBOT = f"{sys.executable} -m scorbot_drake"


def split_run(controller: str, duration: float, rate: float | None, port: int, period: float = 0.001) -> dict:
    """One station and control pair at a control period [s]; rate None is lockstep. The
    station's metrics.json."""
    url = f"udpm://239.255.76.67:{port}?ttl=0"
    with tempfile.TemporaryDirectory() as tmp:
        mode = "--lockstep" if rate is None else f"--realtime --rate {rate}"
        both = f"--duration {duration} --lcm '{url}' --set hardware.control_period={period}"
        script = ("set -e; ip link set lo up; ip route add 224.0.0.0/4 dev lo; "
                  f"{SCORBOT} control --controller {controller} {both} >/dev/null 2>&1 & "
                  f"C=$!; {SCORBOT} station {mode} --out {tmp}/run {both} --no-report > /dev/null || true; "
                  "wait $C || true")
        subprocess.run(["unshare", "-rn", "bash", "-c", script], check=True, cwd=REPO)
        return json.loads((Path(tmp) / "run" / "metrics.json").read_text())


def row(controller: str, rate, m: dict, period: float) -> dict:
    link, wire = m["link"], m.get("measured", {})
    keep = ("samples_published", "commands_on_time", "commands_late", "commands_missing", "deadline_misses", "within_one_period",
            "round_trip_p50_ms", "round_trip_p99_ms", "round_trip_max_ms", "arm_step_p50_ms", "arm_step_p99_ms",
            "machine_pauses", "machine_paused_ms", "kept_up")
    return {"controller": controller, "period": period, "rate": rate, "status": m["status"], "stopped_at": m["stopped_at"],
            "reason": m["reason"], "eps_s": m.get("eps_s"), "eps_lambda": m.get("eps_lambda"),
            "wire_eps_s": wire.get("eps_s"), "wire_eps_lambda": wire.get("eps_lambda"), **{k: link.get(k) for k in keep}}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0)
    p.add_argument("--controllers", nargs="+", default=["neural", "rbf_force"])
    p.add_argument("--rates", type=float, nargs="+", default=[1.0, 0.5, 0.25])
    p.add_argument("--periods", type=float, nargs="+", default=[0.001],
                   help="control periods [s] (hardware.control_period), each with its lockstep run")
    p.add_argument("--repeats", type=int, default=1, help="runs of each pace (real time's share moves from run to run)")
    p.add_argument("--out", default=str(Path(__file__).with_name("split_realtime.json")))
    args = p.parse_args()
    rows, port = [], 7790
    runs = [(c, T, rate) for c in args.controllers for T in args.periods
            for rate in [None, *[r for r in args.rates for _ in range(args.repeats)]]]
    for controller, period, rate in runs:
        port += 1
        rows.append(row(controller, rate, split_run(controller, args.duration, rate, port, period), period))
        r = rows[-1]
        pace = "lockstep" if rate is None else f"x{rate:g}"
        print(f"{controller:>10s} {1e3 * period:g} ms {pace:>9s}: {r['status']} at "
              f"{r['stopped_at']:.3f} s, within one period {100 * (r['within_one_period'] or 0):5.1f}%, late "
              f"{r['commands_late']}, missing {r['commands_missing']}, deadline misses {r['deadline_misses']}, "
              f"pauses {r['machine_pauses']}, round trip {r['round_trip_p50_ms'] or 0:.2f} / "
              f"{r['round_trip_p99_ms'] or 0:.2f} / {r['round_trip_max_ms'] or 0:.2f} ms, arm step "
              f"{r['arm_step_p50_ms'] or 0:.2f} / {r['arm_step_p99_ms'] or 0:.2f} ms, kept up {r['kept_up']}, "
              f"eps_s {r['eps_s'] or float('nan'):.5f}, eps_lambda {r['eps_lambda'] or float('nan'):.4f}", flush=True)
    for r in rows:  # against lockstep's figures
        base = next(b for b in rows if (b["controller"], b["period"]) == (r["controller"], r["period"])
                    and b["rate"] is None)
        for key in ("eps_s", "eps_lambda"):
            ok = r[key] is not None and base[key] and r["status"] == "completed"
            r[f"{key}_vs_lockstep"] = r[key] / base[key] - 1.0 if ok else None
    Path(args.out).write_text(json.dumps({"duration": args.duration, "repeats": args.repeats, "rows": rows}, indent=2)
                              + "\n")
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
