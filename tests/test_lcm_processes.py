"""The wire interface across two processes over LCM's udpm multicast, inside a private network
namespace the test makes itself (`unshare -rn`: only its own loopback, `lo` up, the multicast
route on it), so that no packet leaves the machine.

Pinned: an arm and a controller in two processes exchange 300 samples in lockstep (each status
answered by its command, applied in order); a NaN command sent mid-run is refused in one line,
counted, and not applied, and the run goes on with the good command that follows.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent


def in_private_network(script: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Runs a bash script in a new user and network namespace with lo up and 224.0.0.0/4 on it."""
    prelude = "set -e; ip link set lo up; ip route add 224.0.0.0/4 dev lo; "
    return subprocess.run(["unshare", "-rn", "bash", "-c", prelude + script], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, PYTHONPATH=str(REPO)))


def test_an_arm_and_a_controller_in_two_processes_exchange_samples_in_lockstep():
    url = "udpm://239.255.76.67:7711?ttl=0"  # a port of this test's own
    py, peers = sys.executable, TESTS / "lcm_peers.py"
    r = in_private_network(f"{py} {peers} controller '{url}' 300 > controller.json & "
                           f"{py} {peers} arm '{url}' 300; wait; cat controller.json >&2")
    assert r.returncode == 0, r.stderr[-3000:]
    arm = json.loads(r.stdout.strip().splitlines()[-1])
    controller = json.loads(r.stderr.strip().splitlines()[-1])
    assert "stopped" not in arm, arm
    assert [u for u, _ in arm["applied"]] == [1000 * k for k in range(300)]  # every sample, in order, once
    assert [tau0 for _, tau0 in arm["applied"]][:3] == [-0.0, -0.01, -0.02]  # the controller's answer, applied
    assert arm["rejected"] == {"not finite": 1}
    assert arm["lines"] == ["not finite: joint_torque[1] (shoulder) is nan"]
    assert controller == {"answered": 300}
    print("round trip p50 / p99 / max [us]:", arm["rtt_us"])
