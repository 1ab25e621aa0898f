"""A driver of one's own for the arm, written to docs/hardware-interface.md: a template.

    python examples/own_driver.py [--duration 0.5] [--lcm URL] [--out DIR]

It speaks the wire's messages as a real SCORBOT's driver would: says hello, then every period
publishes the force-torque message and the status of sample k, waits for the command stamped
with it (sending the sample again after 5 ms without one: lockstep), checks the command before
it applies it, and keeps a watchdog; at the end it says that it is done. `Board` is the one part
to replace with the I/O of one's own drive electronics (read the encoders and the wrist sensor,
write the torques): here it is the package's simulated arm, so the template runs anywhere. It
starts `scorbot-drake control --out DIR` beside itself and prints the figures `control`
recorded of the run.

LCM's udpm needs a multicast route; where there is none (a container, CI), run it in a private
network namespace of its own:

    unshare -rn sh -c 'ip link set lo up; ip route add 224.0.0.0/4 dev lo; python examples/own_driver.py'
"""

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import lcm
import numpy as np
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status

from scorbot_drake import load_scenario
from scorbot_drake.wire.handshake import end_message, hello_message
from scorbot_drake.wire.sides import ArmSide, period_count

LIMITS = np.array([67.628, 54.166, 54.166, 13.356, 13.356])  # the drives' effort limits [N m] (the URDF's)
WATCHDOG = 1.0  # [s] without a valid command, in lockstep: the drive cuts the torque and sets the brakes
RESEND = 0.005  # [s] without the command of the sample published: publish it again


class Board:
    """The arm's I/O: replace read() and write() with one's own board's. Here: the simulated arm."""

    def __init__(self, scenario):
        self.arm = ArmSide(scenario)

    def read(self):
        """(t, q, qdot, wrench at D in D [moment; force], torque applied over the last period, its
        measurement): the encoders (angles in the URDF's convention, velocities estimated),
        the wrist sensor tared and moved to point D, the drive's torque."""
        state, wrench, applied, measured = self.arm.status()
        return self.arm.t, state[:5], state[5:], wrench, applied, measured

    def write(self, tau):
        """Holds tau on the joints from now on."""
        self.arm.step()  # the simulated arm's period: its plant steps on the torque held before
        self.arm.latch(tau)

    def brake(self):
        self.arm.brake()


def status(t, q, qdot, applied, measured):
    """Sample k's status: stamped t_k [us], q [rad] and qdot [rad/s] at t_k, and the torque the drive
    applied over the period that ends at t_k with its measurement [N m]."""
    msg = lcmt_panda_status()
    msg.utime = msg.robot_utime = round(t * 1e6)
    msg.num_joints = 5
    msg.joint_position, msg.joint_velocity = [float(v) for v in q], [float(v) for v in qdot]
    msg.joint_torque, msg.joint_torque_desired = [float(v) for v in measured], [float(v) for v in applied]
    msg.joint_position_desired = msg.joint_velocity_desired = msg.joint_acceleration_desired = [0.0] * 5
    msg.joint_torque_external = [0.0] * 5
    msg.control_command_success_rate = 1.0
    msg.control_mode = lcmt_panda_status.CONTROL_MODE_TORQUE
    return msg


def wrench_message(t, wrench):
    """Sample k's wrench of the table on the tool at D, in the tool frame D: [moment; force]."""
    msg = lcmt_force_torque()
    msg.timestamp = round(t * 1e6)
    msg.tx, msg.ty, msg.tz, msg.fx, msg.fy, msg.fz = (float(v) for v in wrench)
    return msg


def checked(data, utime):
    """The command's torques if it is the one awaited and safe to apply, else None."""
    try:
        msg = lcmt_panda_command.decode(data)
    except ValueError:
        return None
    tau = np.asarray(msg.joint_torque, float)
    good = (msg.utime == utime and msg.num_joint_torque == 5 and msg.control_mode_expected == 4 and tau.shape == (5,)
            and np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= LIMITS))
    return tau if good else None


def drive(board, bus, n, hello):
    """n periods in lockstep; the reason it stopped, or None when it completed."""
    inbox = []
    bus.subscribe("SCORBOT_COMMAND", lambda channel, data: inbox.append(data))
    bus.subscribe("SCORBOT_END", lambda channel, data: inbox.append(b"end:" + data))
    for k in range(n + 1):
        t, q, qdot, wrench, applied, measured = board.read()
        sample = [("SCORBOT_FORCE_TORQUE", wrench_message(t, wrench).encode()),
                  ("SCORBOT_STATUS", status(t, q, qdot, applied, measured).encode())]
        if k == n:  # the last status: what the drive applied over the last period
            for channel, data in sample:
                bus.publish(channel, data)
            return None
        tau, last_good, sent = None, time.monotonic(), -math.inf
        while tau is None:
            if time.monotonic() - sent > (0.1 if k == 0 else RESEND):  # the first: the controller may start late
                if k == 0:
                    bus.publish("SCORBOT_HELLO", hello.encode())
                for channel, data in sample:
                    bus.publish(channel, data)
                sent = time.monotonic()
            bus.handle_timeout(1)
            while inbox and tau is None:
                data = inbox.pop(0)
                if data.startswith(b"end:"):
                    return "the controller stopped"
                tau = checked(data, round(t * 1e6))
            if time.monotonic() - last_good > (60.0 if k == 0 else WATCHDOG):
                return f"watchdog at t = {t:.3f} s"
        board.write(tau)
    return None


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=0.5)
    p.add_argument("--lcm", default="udpm://239.255.76.67:7743?ttl=0")
    p.add_argument("--out", default="out/example_driver")
    args = p.parse_args()

    scenario = load_scenario("hardware")
    n = period_count(scenario, args.duration)
    control = subprocess.Popen([sys.executable, "-m", "scorbot_drake", "control", "--scenario", "hardware",
                                "--duration", str(args.duration), "--lcm", args.lcm, "--out", f"{args.out}/control",
                                "--no-report"])
    board, bus = Board(scenario), lcm.LCM(args.lcm)
    why = drive(board, bus, n, hello_message(scenario, "arm", n))
    if why is not None:
        board.brake()  # zero torque, the brakes on
    bus.publish("SCORBOT_END", end_message("arm", "completed" if why is None else "failed",
                                           "completed" if why is None else "watchdog", why or "",
                                           round(n * board.arm.period * 1e6)).encode())
    control.wait(timeout=60)
    if why is not None or control.returncode != 0:
        sys.exit(f"the driver stopped: {why or 'the controller failed'}")
    m = json.loads((Path(args.out) / "control" / "metrics.json").read_text())
    print(f"the driver ran {n} periods; control recorded eps_s = {m['eps_s']:.5f} rad/s, eps_lambda = "
          f"{m['eps_lambda']:.4f} N (its samples as received)")


if __name__ == "__main__":
    main()
