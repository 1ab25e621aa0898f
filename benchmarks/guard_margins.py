"""How close the package's own runs come to the checks `control` makes of the arm it meets
(wire/guard.py): the reasons behind the defaults of `checks.*` in docs/hardware-interface.md.

    python benchmarks/guard_margins.py [--duration 21] [--controllers neural rbf_force adaptive]

Each run is the hardware scenario's whole task in lockstep, `station` and `control` as two
processes in a private network namespace (`unshare -rn`, lo up, the multicast route on lo).
Prints, per controller, the run's status and `control`'s line of the closest approach to each
bound (start pose, joint speed, depth, normal force, pull, torque at a drive's limit); writes
benchmarks/guard_margins.json.
"""

import argparse
import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCORBOT = f"{sys.executable} -m scorbot_drake"
NUMBER = r"([-+0-9.eE]+)"
FIELDS = {"start": rf"start {NUMBER} of", "speed": rf"speed {NUMBER} of", "depth_mm": rf"depth {NUMBER} of",
          "force": rf"force {NUMBER} of", "pull": rf"pull {NUMBER} of", "saturation": rf"torque at a limit {NUMBER} of"}


def run(controller: str, duration: float, port: int) -> dict:
    url = f"udpm://239.255.76.67:{port}?ttl=0"
    with tempfile.TemporaryDirectory() as tmp:
        both = f"--duration {duration} --lcm '{url}'"
        script = ("set -e; ip link set lo up; ip route add 224.0.0.0/4 dev lo; "
                  f"{SCORBOT} control --controller {controller} {both} > {tmp}/control.out 2>&1 & C=$!; "
                  f"{SCORBOT} station --out {tmp}/run {both} --no-report > /dev/null 2>&1 || true; wait $C || true")
        subprocess.run(["unshare", "-rn", "bash", "-c", script], check=True, cwd=REPO)
        out = (Path(tmp) / "control.out").read_text()
        m = json.loads((Path(tmp) / "run" / "metrics.json").read_text())
    line = next((x.strip() for x in out.splitlines() if x.strip().startswith("checks,")), "")
    found = {key: float(g.group(1)) for key, pattern in FIELDS.items() if (g := re.search(pattern, line))}
    return {"controller": controller, "status": m["status"], "reason": m["reason"], "eps_s": m.get("eps_s"),
            "eps_lambda": m.get("eps_lambda"), "line": line, **found}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=21.0)
    p.add_argument("--controllers", nargs="+", default=["neural", "rbf_force", "adaptive"])
    p.add_argument("--out", default=str(Path(__file__).with_name("guard_margins.json")))
    args = p.parse_args()
    rows = []
    for i, controller in enumerate(args.controllers):
        row = run(controller, args.duration, 7790 + i)
        rows.append(row)
        print(f"{controller:10s} {row['status']:9s} {row['line'] or row['reason']}", flush=True)
    Path(args.out).write_text(json.dumps({"duration": args.duration, "runs": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
