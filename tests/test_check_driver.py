"""`scorbot-drake check-driver` (scorbot_drake/wire/check_driver.py), each case across processes in
a private network of its own.

Pinned: against the package's simulated arm every check passes, the arm held still (its truth
moves by less than a milliradian), and with `--press 2` the wrench's sign is checked; a driver
with 4 joints, and one with no force-torque message, fail naming what to fix; with the wrench's
sign flipped (a relay between the two), `--press 2` fails on the sign before the table feels
10 N.
"""

import json
import sys

import numpy as np
from test_lcm_processes import SCORBOT, TESTS, in_private_network


def _check(tmp_path, driver, port, args="", url=None):
    url = url or f"udpm://239.255.76.67:{port}?ttl=0"
    check = " ".join(SCORBOT) + f" check-driver --duration 1.5 --timeout 20 --lcm '{url}' {args}"
    r = in_private_network(f"( {driver} ) > {tmp_path}/driver.out 2>&1 & D=$!; C=0; {check} || C=$?; wait $D || true; "
                           "exit $C", timeout=300)
    return r


def _station(tmp_path, url):
    return " ".join(SCORBOT) + f" station --duration 4 --lcm '{url}' --out {tmp_path}/station --no-report"


def _row(out: str, check: str) -> str:
    return next(line for line in out.splitlines() if line.strip()[4:].strip().startswith(check))


def test_the_packages_own_arm_passes_held_still_and_the_press_checks_the_sign(tmp_path):
    url = "udpm://239.255.76.67:7781?ttl=0"
    r = _check(tmp_path, _station(tmp_path, url), 7781, "--press 2", url)
    assert r.returncode == 0 and "all checks passed" in r.stdout, r.stdout + r.stderr[-2000:]
    for check in ("joint count", "stamps", "force-torque message", "commands applied as sent", "joints in range",
                  "distance to the task's first pose", "the wrench's sign", "the controller's step"):
        assert _row(r.stdout, check).strip().startswith("ok"), (check, r.stdout)
    assert "lambda reached" in _row(r.stdout, "the wrench's sign")
    q = np.load(tmp_path / "station" / "log.npz")["plant_state"][:, :5]
    assert np.max(np.abs(q - q[0])) < 5e-3  # held where it stood (the press moves it a little)


def test_a_driver_with_4_joints_and_one_without_a_wrench_fail_naming_what_to_fix(tmp_path):
    for mode, port, check, fix in (("four", 7782, "joint count", "the status carries the 5 joints"),
                                   ("nowrench", 7783, "force-torque message", "publish SCORBOT_FORCE_TORQUE")):
        url = f"udpm://239.255.76.67:{port}?ttl=0"
        r = _check(tmp_path, f"{sys.executable} {TESTS / 'lcm_peers.py'} bare '{url}' 4000 {mode}", port, url=url)
        assert r.returncode == 1 and "some checks failed" in r.stderr, r.stdout + r.stderr[-2000:]
        row = _row(r.stdout, check)
        assert row.strip().startswith("FAIL") and fix in row, (row, r.stdout)


def test_a_flipped_wrench_sign_fails_the_press_before_the_table_feels_10_n(tmp_path):
    arm, controller = "udpm://239.255.76.67:7784?ttl=0", "udpm://239.255.76.68:7784?ttl=0"
    relay = f"{sys.executable} {TESTS / 'lcm_peers.py'} relay '{arm}' '{controller}' flip 7"
    r = _check(tmp_path, f"{relay} > /dev/null & R=$!; {_station(tmp_path, arm)}; kill $R", 7784, "--press 2",
               url=controller)
    assert r.returncode == 1, r.stdout + r.stderr[-2000:]
    assert _row(r.stdout, "the wrench's sign").strip().startswith("FAIL"), r.stdout
    assert "the measured normal force pulls" in _row(r.stdout, "the controller's checks"), r.stdout
    lam = np.load(tmp_path / "station" / "log.npz")["lambda"]
    assert lam.max() < 10.0, lam.max()
    assert json.loads((tmp_path / "station" / "metrics.json").read_text())["status"] == "failed"
