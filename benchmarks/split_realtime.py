"""What pace a split run holds on this machine: the arm (`station`) and the controller
(`control`) as two processes over LCM, in lockstep and in real time at several paces.

    python benchmarks/split_realtime.py [--duration 21] [--controllers neural rbf_force] [--rates 1 0.5 0.25]

Each run is the hardware scenario's task, one process pair at a time (the two cores are theirs),
inside a private network namespace (`unshare -rn`, lo up, the multicast route on lo: no packet
leaves the machine). Prints, per controller and pace, the share of commands within one period,
the late and missing ones, the round trip (p50 / p99 / max), the arm's deadline misses, and eps_s
and eps_lambda beside lockstep's; writes benchmarks/split_realtime.json.
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCORBOT = f"{sys.executable} -m scorbot_drake"


def split_run(controller: str, duration: float, rate: float | None, port: int) -> dict:
    """One station and control pair; rate None is lockstep. The station's metrics.json."""
    url = f"udpm://239.255.76.67:{port}?ttl=0"
    with tempfile.TemporaryDirectory() as tmp:
        mode = "--lockstep" if rate is None else f"--realtime --rate {rate}"
        script = ("set -e; ip link set lo up; ip route add 224.0.0.0/4 dev lo; "
                  f"{SCORBOT} control --controller {controller} --duration {duration} --lcm '{url}' >/dev/null 2>&1 & "
                  f"C=$!; {SCORBOT} station {mode} --out {tmp}/run --duration {duration} --lcm '{url}' --no-report "
                  f"> /dev/null || true; wait $C || true")
        subprocess.run(["unshare", "-rn", "bash", "-c", script], check=True, cwd=REPO)
        return json.loads((Path(tmp) / "run" / "metrics.json").read_text())


def row(controller: str, rate, m: dict) -> dict:
    link = m["link"]
    keep = ("samples_published", "commands_on_time", "commands_late", "commands_missing", "deadline_misses", "within_one_period",
            "round_trip_p50_ms", "round_trip_p99_ms", "round_trip_max_ms")
    return {"controller": controller, "rate": rate, "status": m["status"], "stopped_at": m["stopped_at"],
            "reason": m["reason"], "eps_s": m.get("eps_s"), "eps_lambda": m.get("eps_lambda"),
            **{k: link.get(k) for k in keep}}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0)
    p.add_argument("--controllers", nargs="+", default=["neural", "rbf_force"])
    p.add_argument("--rates", type=float, nargs="+", default=[1.0, 0.5, 0.25])
    p.add_argument("--out", default=str(Path(__file__).with_name("split_realtime.json")))
    args = p.parse_args()
    rows, port = [], 7790
    for controller in args.controllers:
        for rate in [None, *args.rates]:
            port += 1
            rows.append(row(controller, rate, split_run(controller, args.duration, rate, port)))
            r = rows[-1]
            print(f"{controller:>10s} {'lockstep' if rate is None else f'x{rate:g}':>9s}: {r['status']} at "
                  f"{r['stopped_at']:.3f} s, within one period {100 * (r['within_one_period'] or 0):5.1f}%, late "
                  f"{r['commands_late']}, missing {r['commands_missing']}, deadline misses {r['deadline_misses']}, "
                  f"round trip {r['round_trip_p50_ms'] or 0:.2f} / {r['round_trip_p99_ms'] or 0:.2f} / "
                  f"{r['round_trip_max_ms'] or 0:.2f} ms, eps_s {r['eps_s'] or float('nan'):.5f}, eps_lambda "
                  f"{r['eps_lambda'] or float('nan'):.4f}", flush=True)
    for r in rows:  # against lockstep's figures
        base = next(b for b in rows if b["controller"] == r["controller"] and b["rate"] is None)
        for key in ("eps_s", "eps_lambda"):
            ok = r[key] is not None and base[key] and r["status"] == "completed"
            r[f"{key}_vs_lockstep"] = r[key] / base[key] - 1.0 if ok else None
    Path(args.out).write_text(json.dumps({"duration": args.duration, "rows": rows}, indent=2) + "\n")
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
