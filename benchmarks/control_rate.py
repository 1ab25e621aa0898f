"""How fast `scorbot-drake control` answers at 1 kHz, beside the machine's own floor and the link's.

    python benchmarks/control_rate.py [--duration 60] [--controllers neural rbf_force] [--out FILE]

Three figures, one run, one machine (ratios and shares, since these machines are noisy):
- the machine's floor: a 1 kHz loop that only waits for each deadline, sleeping and then polling
  the clock; the share of its wake-ups within 1 ms of the deadline;
- the link's floor: a controller that only decodes each status and its force-torque message and
  answers zeros, waiting as `control` waits;
- `control` itself (the `hardware` scenario, its task made 6 laps long so that it lasts 61 s).
Each of the last two twice: asleep on its socket (the default), then spinning on it (`--poll`).
They answer a driver that costs nothing: it publishes sample k (the force-torque message, then
the status: the task's first pose at rest) at its wall-clock time k T, sleeps on its socket in
between (it leaves the cores to the controller), and times each command from just before the
sample's first publish to the moment it reads the command off the socket. An answer counts as
within 1 ms when it arrived within 1 ms; one that never came counts as not. Everything runs inside a private network namespace
(`unshare -rn`, lo up, the multicast route on lo): no packet leaves the machine.
Writes benchmarks/control_rate.json.
"""

from __future__ import annotations

import argparse
import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
PERIOD = 0.001
LAPS = 6.0  # the task's length: 6 laps of 10 s and the ramps (61 s), room for a 60 s run


def machine_floor(seconds: float, poll: bool) -> dict:
    """A loop that waits for each 1 ms deadline: the share of wake-ups within 1 ms of it."""
    n = int(round(seconds / PERIOD))
    late = np.empty(n)
    start = time.perf_counter()
    for k in range(n):
        deadline = start + (k + 1) * PERIOD
        if poll:
            while time.perf_counter() < deadline:
                pass
        else:
            left = deadline - time.perf_counter()
            if left > 0:
                time.sleep(left)
        late[k] = time.perf_counter() - deadline
    return {"wait": "poll" if poll else "sleep", "wakeups": n, "within_1ms": float(np.mean(late <= 1e-3)),
            "late_p50_ms": float(np.percentile(late, 50) * 1e3), "late_p99_ms": float(np.percentile(late, 99) * 1e3),
            "late_max_ms": float(late.max() * 1e3)}


def _bus(url: str):
    import lcm

    return lcm.LCM(url)


def _ready(bus, timeout: float) -> bool:
    return bool(select.select([bus.fileno()], [], [], timeout)[0])


def driver(url: str, seconds: float, q0) -> dict:
    """The driver that costs nothing (the module's docstring); sample 0 is sent again every 0.1 s
    until the controller answers it, and the clock starts then."""
    from scorbot_drake.wire.messages import (
        channels,
        force_torque_message,
        status_message,
    )

    ch, n = channels(), int(round(seconds / PERIOD))
    arrival = {}
    bus = _bus(url)
    bus.subscribe(ch["command"], lambda channel, data: arrival.setdefault(_stamp(data), time.perf_counter()))
    zeros, wrench = np.zeros(5), np.zeros(6)
    encoded = [None] * n  # each sample's bytes, made before the clock starts: the driver costs nothing

    def messages(k):
        t = k * PERIOD
        return force_torque_message(t, wrench).encode(), status_message(t, q0, zeros, zeros, zeros).encode()

    sent = np.full(n, np.nan)
    for k in range(n):
        encoded[k] = messages(k)
    deadline = time.perf_counter() + 60.0
    while 0 not in arrival:  # the controller builds its diagram first
        for channel, data in zip(("force_torque", "status"), encoded[0]):
            bus.publish(ch[channel], data)
        if time.perf_counter() > deadline:
            raise SystemExit("driver: no controller answered sample 0 within 60 s")
        if _ready(bus, 0.1):
            bus.handle()
    start = time.perf_counter()
    for k in range(1, n):
        due = start + k * PERIOD
        while (left := due - time.perf_counter()) > 0:  # asleep until a command or the sample's time
            if _ready(bus, left):
                bus.handle()
        sent[k] = time.perf_counter()
        bus.publish(ch["force_torque"], encoded[k][0])
        bus.publish(ch["status"], encoded[k][1])
    until = time.perf_counter() + 0.2  # the last answers
    while time.perf_counter() < until:
        if _ready(bus, 0.01):
            bus.handle()
    rtt = np.array([arrival[k * 1000] - sent[k] if k * 1000 in arrival else np.inf for k in range(1, n)])
    got = rtt[np.isfinite(rtt)] if np.isfinite(rtt).any() else np.array([np.nan])
    return {"samples": n - 1, "answered": int(np.isfinite(rtt).sum()), "never": int(np.sum(~np.isfinite(rtt))),
            "within_1ms": float(np.mean(rtt <= 1e-3)), "p50_ms": float(np.percentile(got, 50) * 1e3),
            "p99_ms": float(np.percentile(got, 99) * 1e3), "max_ms": float(got.max() * 1e3)}


def _stamp(data: bytes) -> int:
    from drake import lcmt_panda_command

    return lcmt_panda_command.decode(data).utime


def zeros_controller(url: str, seconds: float, poll: bool) -> None:
    """The link's floor: decodes each status and its force-torque message, answers zero torque."""
    from drake import lcmt_force_torque, lcmt_panda_status

    from scorbot_drake.wire.messages import channels, command_message

    ch, n = channels(), int(round(seconds / PERIOD))
    statuses, wrenches = [], {}
    bus = _bus(url)
    bus.subscribe(ch["status"], lambda channel, data: statuses.append(lcmt_panda_status.decode(data)))
    bus.subscribe(ch["force_torque"],
                  lambda channel, data: wrenches.__setitem__(lcmt_force_torque.decode(data).timestamp, data))
    zeros, answered, quiet = np.zeros(5), -1, time.perf_counter() + 60.0  # poll: spin on the socket
    while answered < (n - 1) * 1000 and time.perf_counter() < quiet:
        if _ready(bus, 0.0 if poll else 0.1):
            bus.handle()
        while statuses:
            msg = statuses.pop(0)
            if msg.utime > answered and wrenches.pop(msg.utime, None) is not None:
                bus.publish(ch["command"], command_message(msg.utime, zeros).encode())
                answered = msg.utime
                quiet = time.perf_counter() + 2.0


def _controller_process(kind: str, url: str, seconds: float, poll: bool) -> subprocess.Popen:
    """The link floor's controller ("zeros") or `scorbot-drake control --controller kind`, both
    asleep on their socket, or spinning on it with poll."""
    if kind == "zeros":
        cmd = [sys.executable, __file__, "--role", "zeros", "--url", url, "--duration", str(seconds)]
    else:
        cmd = [sys.executable, "-m", "scorbot_drake", "control", "--controller", kind, "--lcm", url,
               "--duration", str(seconds), "--set", f"task.laps={LAPS}"]
    cmd += ["--poll"] if poll else []
    return subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def inner(args) -> dict:
    """The benchmark inside its network namespace."""
    from scorbot_drake.scenario.schema import load_scenario, with_overrides
    from scorbot_drake.task.reference import initial_state

    q0 = initial_state(with_overrides(load_scenario("hardware"), [f"task.laps={LAPS}"]))[0]
    out = {"duration": args.duration, "period": PERIOD, "cpu_count": os.cpu_count(), "machine_floor": [],
           "answers": []}
    if not args.skip_floor:
        for poll in (False, True):
            out["machine_floor"].append(machine_floor(args.duration, poll))
            f = out["machine_floor"][-1]
            print(f"machine floor, {f['wait']:>5s}: {100 * f['within_1ms']:6.2f}% of wake-ups within 1 ms, late "
                  f"p50 {f['late_p50_ms']:.3f} / p99 {f['late_p99_ms']:.3f} / max {f['late_max_ms']:.3f} ms", flush=True)
    port = 7900
    for poll in (False, True):
        for kind in ["zeros", *args.controllers]:
            port += 1
            out["answers"].append(_answers(kind, poll, f"udpm://239.255.76.67:{port}?ttl=0", args.duration, q0))
    for poll in (False, True):
        rows = [r for r in out["answers"] if r["wait"] == ("poll" if poll else "sleep")]
        for row in rows[1:]:
            row["p50_over_link_floor_ms"] = row["p50_ms"] - rows[0]["p50_ms"]
            row["within_1ms_below_link_floor_points"] = 100 * (rows[0]["within_1ms"] - row["within_1ms"])
    return out


def _answers(kind: str, poll: bool, url: str, seconds: float, q0) -> dict:
    """One controller's answers to the driver, printed in one line."""
    process = _controller_process(kind, url, seconds, poll)
    row = {"controller": "link floor (decode, answer zeros)" if kind == "zeros" else kind,
           "wait": "poll" if poll else "sleep", **driver(url, seconds, q0)}
    try:
        process.wait(timeout=30)
    except subprocess.TimeoutExpired:
        process.kill()
    row["controller_exit"] = process.returncode
    if process.returncode:
        row["controller_stderr"] = process.stderr.read()[-2000:]
    print(f"{row['controller']:>34s}, {row['wait']:>5s}: {100 * row['within_1ms']:6.2f}% within 1 ms, p50 "
          f"{row['p50_ms']:.3f} / p99 {row['p99_ms']:.3f} / max {row['max_ms']:.3f} ms, never {row['never']}", flush=True)
    return row


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=60.0, help="seconds of each run [s]")
    p.add_argument("--controllers", nargs="+", default=["neural", "rbf_force"])
    p.add_argument("--skip-floor", action="store_true", help="leave out the machine's floor")
    p.add_argument("--out", default=str(Path(__file__).with_name("control_rate.json")))
    p.add_argument("--role", choices=["main", "inner", "zeros"], default="main", help=argparse.SUPPRESS)
    p.add_argument("--url", default=None, help=argparse.SUPPRESS)
    p.add_argument("--poll", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.role == "zeros":
        return zeros_controller(args.url, args.duration, args.poll)
    if args.role == "inner":
        result = inner(args)
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
        print(f"written {args.out}")
        return None
    forwarded = [a for a in sys.argv[1:]]
    script = ("set -e; ip link set lo up; ip route add 224.0.0.0/4 dev lo; "
              f"exec {sys.executable} {__file__} --role inner " + " ".join(f"'{a}'" for a in forwarded))
    return subprocess.run(["unshare", "-rn", "bash", "-c", script], cwd=REPO).returncode


if __name__ == "__main__":
    sys.exit(main() or 0)
