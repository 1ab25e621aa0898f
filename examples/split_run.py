"""The arm and the controller as two processes over LCM, as on a real arm: the simulated arm here
(`run_station`, lockstep), the package's controller in a `scorbot-drake control` process beside
it; then the same task in one process, to show that lockstep changes nothing.

    python examples/split_run.py [--controller neural] [--duration 0.5] [--lcm URL] [--out DIR]

LCM's udpm needs a multicast route; where there is none (a container, CI), run it in a private
network namespace of its own:

    unshare -rn sh -c 'ip link set lo up; ip route add 224.0.0.0/4 dev lo; python examples/split_run.py'
"""

import argparse
import subprocess
import sys

import numpy as np

import scorbot_drake
from scorbot_drake.wire.programs import run_station


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--controller", default="neural")
    p.add_argument("--duration", type=float, default=0.5)
    p.add_argument("--lcm", default="udpm://239.255.76.67:7741?ttl=0")
    p.add_argument("--out", default="out/example_split")
    args = p.parse_args()

    control = subprocess.Popen([sys.executable, "-m", "scorbot_drake", "control", "--scenario", "hardware",
                                "--controller", args.controller, "--duration", str(args.duration), "--lcm", args.lcm])
    try:
        station = run_station("hardware", f"{args.out}/station", duration=args.duration, lcm_url=args.lcm)
    finally:
        try:
            control.wait(timeout=30)
        except subprocess.TimeoutExpired:
            control.kill()
            control.wait()
    if station["status"] != "completed":  # its reason names the controller's cause when the controller said it
        sys.exit(f"the split run {station['status']} at t = {station['stopped_at']:.3f} s: {station['reason']}")
    if control.returncode != 0:
        sys.exit(f"the arm completed, but the controller's process ended with exit code {control.returncode}")
    link = station["link"]
    print(f"split, lockstep: {station['status']}; eps_s = {station['eps_s']:.5f} rad/s, eps_lambda = "
          f"{station['eps_lambda']:.4f} N (on the wire's samples: {station['measured']['eps_s']:.5f} rad/s); "
          "round trip p50 / p99 "
          f"{link['round_trip_p50_ms']:.2f} / {link['round_trip_p99_ms']:.2f} ms")
    one = scorbot_drake.simulate("hardware", controller=args.controller, out_dir=f"{args.out}/one_process",
                                 duration=args.duration)
    a = np.load(f"{args.out}/station/log.npz")
    b = np.load(f"{args.out}/one_process/log.npz")
    n = len(a["t"])
    print(f"one process: eps_s = {one['eps_s']:.5f} rad/s; the split run's arm against it: |q| differs by at most "
          f"{np.abs(a['plant_state'] - b['plant_state'][:n]).max():.1e} rad, lambda by "
          f"{np.abs(a['lambda'] - b['lambda'][:n]).max():.1e} N")


if __name__ == "__main__":
    main()
