"""Two peers of the wire interface for tests across processes (tests/test_lcm_processes.py):

    python tests/lcm_peers.py arm URL N         publishes N samples (force-torque, then status),
                                                waits for each one's command through the gate,
                                                prints a JSON summary
    python tests/lcm_peers.py controller URL N  answers each status with a torque command; at
                                                sample 3 it first sends a NaN command
    python tests/lcm_peers.py faulty URL N      answers a station's statuses with zero torque,
                                                each of samples 3 to 7 preceded or followed by a
                                                malformed command, and kills itself (SIGKILL)
                                                after N answers
    python tests/lcm_peers.py intruder URL N    a second controller: at status N it publishes one
                                                zero-torque command stamped with it, then leaves
    python tests/lcm_peers.py relay URL N MODE SEED   between an arm on URL and a controller on
                                                another bus N (a URL): drops 1% of the datagrams each
                                                way (MODE lossy), and also duplicates 1% and holds 1%
                                                back until the next one (MODE chaos), seeded; or
                                                makes a driver's mistake (MODE flip, offset, nan:
                                                `fault`); ends after 3 s without a datagram,
                                                printing its counts
    python tests/lcm_peers.py bare URL N MODE   publishes N statuses of an arm at rest at 1 kHz with 4
                                                joints (MODE four) or no force-torque message
                                                (nowrench), answering nothing
    python tests/lcm_peers.py patchy URL N      answers a station's statuses with zero torque, but
                                                never those of k = 3 (mod 10), and those of
                                                k = 7 (mod 10) only once status k + 1 came; ends
                                                at the status of sample N

They read with the `lcm` package's LCM, whose subscriptions queue every message: Drake's DrakeLcm
keeps the first pending message of a subscription and drops the rest (drake#15234), which loses a
good command that follows a refused one in the same burst. Both end by themselves: the arm after
N samples or 10 s without a command, the controller after N answers or 10 s without a status.
"""

import json
import os
import signal
import sys
import time

import lcm
import numpy as np
from drake import lcmt_force_torque, lcmt_panda_status

from scorbot_drake.wire.lcmtypes.scorbot import link_end_t, link_hello_t
from scorbot_drake.wire.messages import (
    CommandGate,
    channels,
    command_message,
    force_torque_message,
    status_message,
)

LIMITS = np.array([67.0, 54.0, 54.0, 13.0, 13.0])
PERIOD = 0.001


def arm(bus: lcm.LCM, n: int) -> dict:
    ch, gate = channels(), CommandGate(LIMITS)
    inbox, lines, rtt = [], [], []
    bus.subscribe(ch["command"], lambda channel, data: inbox.append(data))
    applied = []
    for k in range(n):
        t = k * PERIOD
        q = np.array([0.01 * k, -0.1, -0.9, -0.5, 0.0])
        status = status_message(t, q, np.zeros(5), np.zeros(5), np.zeros(5)).encode()
        wrench = force_torque_message(t, [0, 0, 0, 0, 0, -10.0]).encode()
        bus.publish(ch["force_torque"], wrench)
        t0 = time.perf_counter()
        bus.publish(ch["status"], status)
        tau, deadline = None, time.monotonic() + 10.0
        while tau is None:
            while not inbox:
                if time.monotonic() > deadline:
                    return {"applied": applied, "rejected": dict(gate.rejected), "lines": lines, "stopped": t}
                if bus.handle_timeout(100) == 0 and k == 0:  # the controller may not listen yet
                    bus.publish(ch["force_torque"], wrench)
                    bus.publish(ch["status"], status)
            tau, why = gate.check(inbox.pop(0), expected_utime=round(t * 1e6))
            if why:
                lines.append(why)
        rtt.append(time.perf_counter() - t0)
        applied.append([round(t * 1e6), float(tau[0])])
    return {"applied": applied, "rejected": dict(gate.rejected), "lines": lines,
            "rtt_us": [float(np.percentile(rtt, p)) * 1e6 for p in (50, 99, 100)]}


def controller(bus: lcm.LCM, n: int) -> dict:
    ch, answered, inbox = channels(), [], []
    bus.subscribe(ch["status"], lambda channel, data: inbox.append(data))
    while len(answered) < n:
        if not inbox and bus.handle_timeout(10_000) == 0:
            break
        while inbox:
            s = lcmt_panda_status.decode(inbox.pop(0))
            if answered and s.utime <= answered[-1]:  # a status sent again before this side listened
                continue
            tau = -np.asarray(s.joint_position)
            if s.utime == 3000:  # a malformed command first: the arm must refuse it and wait
                bad = tau.copy()
                bad[1] = float("nan")
                bus.publish(ch["command"], command_message(s.utime, bad).encode())
            bus.publish(ch["command"], command_message(s.utime, tau).encode())
            answered.append(s.utime)
    return {"answered": len(answered)}


def faulty(bus: lcm.LCM, n: int) -> dict:
    ch, answered, inbox = channels(), [], []
    bus.subscribe(ch["status"], lambda channel, data: inbox.append(data))
    while True:
        if not inbox and bus.handle_timeout(10_000) == 0:
            return {"answered": len(answered)}
        while inbox:
            s = lcmt_panda_status.decode(inbox.pop(0))
            if answered and s.utime <= answered[-1]:
                continue
            zero = np.zeros(5)
            good = command_message(s.utime, zero).encode()
            k = s.utime // 1000
            if k == 3:
                bus.publish(ch["command"], command_message(s.utime, [0, float("nan"), 0, 0, 0]).encode())
            if k == 4:
                four = command_message(s.utime, zero)
                four.num_joint_torque, four.joint_torque = 4, [0.0] * 4
                bus.publish(ch["command"], four.encode())
            if k == 5:
                bus.publish(ch["command"], command_message(s.utime, [0, 0, 0, 99.0, 0]).encode())
            bus.publish(ch["command"], good)
            if k == 6:  # the same command again (a re-send: taken once), and the last one's
                bus.publish(ch["command"], good)
                bus.publish(ch["command"], command_message(s.utime - 1000, [0.5, 0, 0, 0, 0]).encode())
            if k == 7:  # one for a sample to come
                bus.publish(ch["command"], command_message(s.utime + 5000, [0.5, 0, 0, 0, 0]).encode())
            answered.append(s.utime)
            if len(answered) == n:
                os.kill(os.getpid(), signal.SIGKILL)


def patchy(bus: lcm.LCM, n: int) -> dict:
    ch, inbox, held, sent = channels(), [], None, 0
    bus.subscribe(ch["status"], lambda channel, data: inbox.append(data))
    last = -1
    while True:
        if not inbox and bus.handle_timeout(10_000) == 0:
            return {"sent": sent, "ended": "no status for 10 s"}
        while inbox:
            s = lcmt_panda_status.decode(inbox.pop(0))
            k = s.utime // 1000
            if k <= last:  # sample 0 sent again before this side listened
                continue
            last = k
            if k >= n:
                return {"sent": sent}
            if held is not None:  # the last period's answer, a period late
                bus.publish(ch["command"], held)
                held, sent = None, sent + 1
            answer = command_message(s.utime, np.zeros(5)).encode()
            if k % 10 == 7:
                held = answer
            elif k % 10 != 3:
                bus.publish(ch["command"], answer)
                sent += 1


def relay(arm_url: str, controller_url: str, mode: str, seed: int) -> dict:
    import select
    from collections import Counter

    to_arm, to_controller = lcm.LCM(arm_url), lcm.LCM(controller_url)
    rng, counts, held = np.random.default_rng(seed), Counter(), {}
    ch = channels()

    def forward(bus, way, channel, data):
        r = rng.random() if mode in ("lossy", "chaos") else 1.0
        data = fault(mode, channel, data)
        if r < 0.01:
            counts[f"dropped {way}"] += 1
            return
        if mode == "chaos" and r < 0.02:
            counts[f"duplicated {way}"] += 1
            bus.publish(channel, data)
        elif mode == "chaos" and r < 0.03 and way not in held:
            counts[f"held back {way}"] += 1
            held[way] = (channel, data)
            return
        bus.publish(channel, data)
        if way in held:  # the one held back goes after this one: the two reordered
            bus.publish(*held.pop(way))

    for key in ("status", "force_torque"):
        to_arm.subscribe(ch[key], lambda channel, data: forward(to_controller, "to the controller", channel, data))
    to_controller.subscribe(ch["command"], lambda channel, data: forward(to_arm, "to the arm", channel, data))
    for key, kind in (("hello", link_hello_t), ("end", link_end_t)):  # each side's own, one way (not back)
        to_arm.subscribe(ch[key], lambda channel, data, kind=kind: kind.decode(data).side == "arm" and
                         forward(to_controller, "to the controller", channel, data))
        to_controller.subscribe(ch[key], lambda channel, data, kind=kind: kind.decode(data).side == "controller" and
                                forward(to_arm, "to the arm", channel, data))
    quiet = time.monotonic() + 60.0  # the sides start
    while time.monotonic() < quiet:
        ready, _, _ = select.select([to_arm.fileno(), to_controller.fileno()], [], [], 0.1)
        for fd in ready:
            (to_arm if fd == to_arm.fileno() else to_controller).handle()
            quiet = time.monotonic() + 3.0
    return dict(counts)


def fault(mode: str, channel: str, data: bytes) -> bytes:
    """What a driver's first-day mistake makes of a message to the controller: the wrench's sign
    flipped (MODE flip), the shoulder 0.08 rad off in every status (offset), the wrench of
    sample 100 not finite (nan)."""
    ch = channels()
    if mode == "flip" and channel == ch["force_torque"]:
        msg = lcmt_force_torque.decode(data)
        msg.fx, msg.fy, msg.fz, msg.tx, msg.ty, msg.tz = (-msg.fx, -msg.fy, -msg.fz, -msg.tx, -msg.ty, -msg.tz)
        return msg.encode()
    if mode == "offset" and channel == ch["status"]:
        msg = lcmt_panda_status.decode(data)
        msg.joint_position = [q + (0.08 if j == 1 else 0.0) for j, q in enumerate(msg.joint_position)]
        return msg.encode()
    if mode == "nan" and channel == ch["force_torque"]:
        msg = lcmt_force_torque.decode(data)
        if msg.timestamp == 100000:
            msg.fz = float("nan")
        return msg.encode()
    return data


def intruder(bus: lcm.LCM, n: int) -> dict:
    ch, inbox = channels(), []
    bus.subscribe(ch["status"], lambda channel, data: inbox.append(data))
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline:
        bus.handle_timeout(100)
        while inbox:
            s = lcmt_panda_status.decode(inbox.pop(0))
            if s.utime == n * 1000:
                bus.publish(ch["command"], command_message(s.utime, np.zeros(5)).encode())
                return {"intruded_at": s.utime}
    return {"intruded_at": None}


def bare(bus: lcm.LCM, n: int, mode: str) -> dict:
    """A driver's first day: n statuses at 1 kHz of an arm at rest, each with its force-torque
    message, but with 4 joints (MODE four) or no force-torque message at all (MODE nowrench)."""
    ch = channels()
    joints = 4 if mode == "four" else 5
    q = [0.0, -0.307895, -0.360879, -0.902023, 0.0][:joints]
    for k in range(n):
        msg = status_message(k * PERIOD, q, np.zeros(joints), np.zeros(joints), np.zeros(joints))
        msg.num_joints = joints
        if mode != "nowrench":
            bus.publish(ch["force_torque"], force_torque_message(k * PERIOD, np.zeros(6)).encode())
        bus.publish(ch["status"], msg.encode())
        time.sleep(PERIOD)
    return {"published": n}


if __name__ == "__main__":
    if sys.argv[1] == "bare":
        print(json.dumps(bare(lcm.LCM(sys.argv[2]), int(sys.argv[3]), sys.argv[4])))
        sys.exit(0)
    if sys.argv[1] == "relay":
        print(json.dumps(relay(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]))))
        sys.exit(0)
    role, url, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    roles = {"arm": arm, "controller": controller, "faulty": faulty, "intruder": intruder, "patchy": patchy}
    result = roles[role](lcm.LCM(url), count)
    print(json.dumps(result))
