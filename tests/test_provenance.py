"""Results that cannot be mixed up (provenance.py, locks.py, the run's writes), on a real file
system and in real processes.

Pinned: every metrics.json, compare.json and sweep summary records the versions, the commit, the
host and the scenario's fingerprint, which any override changes; a sweep resumed with another
scenario is refused naming the difference, and with --fresh starts over; a second writer into a
folder is refused while the first runs, and a stale lock is taken over with a warning; a run on a
file system that fills up mid-run stops at once with one line naming the file, its checkpoint
pieces readable, no .tmp file left and no "running" status; a compensator of one's own that
raises is named by its file, line and function, and --debug prints the whole traceback.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.runs.locks import FolderLock
from scorbot_drake.runs.provenance import fingerprint, provenance
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario, with_overrides

CLI = [sys.executable, "-m", "scorbot_drake.cli"]
REPO = Path(__file__).resolve().parent.parent


def test_provenance_has_every_field_and_the_fingerprint_follows_any_override():
    s = load_scenario("paper")
    p = provenance(s, "neural")
    for key in ("package", "drake", "numpy", "python", "platform", "scenario_fingerprint", "controller"):
        assert p[key], key
    if (REPO / ".git").exists():
        assert len(p["commit"]) == 40 and isinstance(p["dirty"], bool)
    base = fingerprint(s)
    assert fingerprint(load_scenario("paper")) == base  # the same scenario, the same print
    for override in ("task.lap_period=12", "controller.K_F=2", "table.mu=0.2000001", "controller.neural.seed=1"):
        assert fingerprint(with_overrides(load_scenario("paper"), [override])) != base, override
    assert fingerprint(load_scenario("tuned")) != base  # its base chain expanded: another scenario


def test_a_run_and_a_comparison_record_their_provenance(tmp_path):
    m = simulate(load_scenario("paper"), duration=0.1, out_dir=tmp_path / "run")
    saved = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert saved["provenance"]["scenario_fingerprint"] == fingerprint(load_scenario("paper"))
    assert saved["provenance"] == m["provenance"]
    own = tmp_path / "mine.py"
    own.write_text(_RAISING.replace("RAISE_AT", "1e9"))
    r = subprocess.run(CLI + ["compare", "--scenario", "paper", "--controllers", "pd", f"{own}:make", "--duration",
                              "0.1", "--out", str(tmp_path / "cmp"), "--no-report", "--quiet"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    result = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert len(result["provenance"]["study_fingerprint"]) == 64 and result["provenance"]["drake"]
    runs = {c: v["runs"][0] for c, v in result["controllers"].items()}
    mine = json.loads((Path(runs["mine.make"]["out_dir"]) / "metrics.json").read_text())["provenance"]
    assert mine["controller"].endswith("mine.py:make") and len(mine["controller_file_sha256"]) == 64


def _sweep(out, scenario, *extra):
    return subprocess.run(CLI + ["sweep", "--scenario", scenario, "--vary", "table.mu=0.1:0.3", "--samples", "2",
                                 "--controllers", "pd", "--duration", "0.1", "--out", str(out), "--quiet", *extra],
                          capture_output=True, text=True, timeout=600)


def test_a_sweep_resumed_with_another_scenario_is_refused_and_fresh_starts_over(tmp_path):
    out = tmp_path / "sweep"
    assert _sweep(out, "paper").returncode == 0
    first = (out / "rows.csv").read_text()
    r = _sweep(out, "tuned")
    assert r.returncode == 2
    assert f"'{out}' holds another study: scenario is 'paper' there and 'tuned' here; give --fresh" in r.stderr
    assert (out / "rows.csv").read_text() == first  # nothing mixed in
    r = _sweep(out, "tuned", "--fresh")
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "tuned" and summary["controllers"]["pd"]["runs"] == 2
    rows = (out / "rows.csv").read_text().splitlines()
    assert rows[0].endswith(",study") and len(rows) == 3
    assert {line.rsplit(",", 1)[1] for line in rows[1:]} == {summary["provenance"]["study_fingerprint"]}


def test_a_second_writer_into_a_folder_is_refused_and_a_stale_lock_taken_over(tmp_path):
    out = tmp_path / "run"
    first = subprocess.Popen(CLI + ["simulate", "--scenario", "paper", "--set", "task.laps=10", "--out", str(out),
                                    "--quiet", "--no-report"],  # 101 s of task: it is still running when killed
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not (out / "checkpoint").exists() and time.time() < deadline:
            time.sleep(0.1)
        assert (out / ".lock").read_text().split()[0] == str(first.pid)
        r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--duration", "0.1", "--out", str(out)],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 2
        assert f"'{out}' is being written by process {first.pid}" in r.stderr
        assert first.poll() is None  # still writing
    finally:
        first.kill()  # SIGKILL: its lock stays behind, stale
        first.wait()
    assert (out / ".lock").exists()
    with pytest.warns(UserWarning, match=f"taking over the lock of process {first.pid}, which is gone"):
        m = simulate(load_scenario("paper"), duration=0.1, out_dir=out)
    assert m["status"] == "completed" and not (out / ".lock").exists()
    with FolderLock(out):
        with pytest.raises(ScenarioError, match="is being written by process"):
            _other_process_lock(out)


def _other_process_lock(out):
    """Taking the lock from another process while this one holds it."""
    r = subprocess.run([sys.executable, "-c", f"from scorbot_drake.runs.locks import FolderLock; FolderLock({str(out)!r}).acquire()"],
                       capture_output=True, text=True, timeout=60)
    if r.returncode != 0 and "is being written by process" in r.stderr:
        raise ScenarioError(r.stderr.strip().splitlines()[-1])


def _small_disk(tmp_path, size_mb: int):
    """A tmpfs of size_mb mounted under tmp_path (root), or None where mounting is not allowed."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_mb}m", "tmpfs", str(mnt)], capture_output=True)
    return mnt if r.returncode == 0 else None


def _file_size_limit(limit):
    def preexec():
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


def test_a_disk_that_fills_up_mid_run_ends_in_one_line_with_the_pieces_kept(tmp_path):
    mnt = _small_disk(tmp_path, 10)
    try:
        if mnt is not None:  # a real tmpfs, filled by another writer while the run runs
            out = mnt / "run"
            run = subprocess.Popen(CLI + ["simulate", "--scenario", "paper", "--duration", "3", "--out", str(out),
                                          "--quiet", "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   text=True)
            deadline = time.time() + 120
            while not (out / "checkpoint" / "log-00000.npz").exists() and time.time() < deadline:
                time.sleep(0.02)
            with open(mnt / "filler", "wb") as f:  # the rest of the disk, all but a few kB
                try:
                    f.write(b"\0" * (os.statvfs(mnt).f_bavail * os.statvfs(mnt).f_frsize - 8192))
                except OSError:
                    pass
            stdout, stderr = run.communicate(timeout=300)
            code = run.returncode
            failed_file = "checkpoint/log-0000"
        else:  # no mount here: each file of the run may not grow past 2 MB (the log.npz cannot be written)
            out = tmp_path / "run"
            r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--duration", "2.5", "--out", str(out),
                                      "--quiet", "--no-report"], capture_output=True, text=True, timeout=300,
                               preexec_fn=_file_size_limit(2 << 20))
            stderr, code = r.stderr, r.returncode
            failed_file = "log.npz"
        assert code == 1, stderr[-2000:]
        assert "Traceback" not in stderr and len(stderr.strip().splitlines()) == 1, stderr
        assert "could not write" in stderr and failed_file in stderr and "the log up to t = " in stderr
        m = json.loads((out / "metrics.json").read_text())
        assert m["status"] == "failed" and m["write_failed"] is True and "could not write" in m["reason"]
        assert not list(out.rglob("*.tmp"))
        pieces = sorted((out / "checkpoint").glob("log-*.npz"))
        assert pieces
        with np.load(pieces[0]) as f:
            assert f["t"].size > 0 and np.all(np.isfinite(f["plant_state"]))
        if mnt is not None:
            assert m["stopped_at"] < 3.0  # stopped at once, not simulated on to the end
    finally:
        if mnt is not None:
            subprocess.run(["umount", str(mnt)], capture_output=True)


def test_a_folder_without_room_for_the_log_is_refused_before_the_run(tmp_path):
    mnt = _small_disk(tmp_path, 2)
    if mnt is None:
        pytest.skip("mounting a small tmpfs is not allowed here")
    try:
        r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--out", str(mnt / "run")], capture_output=True,
                           text=True, timeout=300)
        assert r.returncode == 2
        assert f"output folder '{mnt / 'run'}' has" in r.stderr and "MB free, and this run's log needs about" in r.stderr
        assert not (mnt / "run" / "metrics.json").exists()
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


_RAISING = textwrap.dedent('''
    from scorbot_drake.control import Compensator, HybridForceController, effort_limits


    class Buggy(Compensator):
        num_states = 0

        def output(self, state, sig, kinematics):
            if sig.t > RAISE_AT:
                raise RuntimeError("bug in my compensator")
            return sig.q * 0.0

        def derivative(self, state, sig, kinematics):
            return state


    def make(scenario, kinematics):
        return HybridForceController(kinematics, scenario.controller, Buggy(), effort_limits(kinematics.plant))
''')


def test_a_raising_compensator_is_named_by_its_file_line_and_function(tmp_path):
    own = tmp_path / "buggy.py"
    own.write_text(_RAISING.replace("RAISE_AT", "0.05"))
    line = next(k for k, text in enumerate(own.read_text().splitlines(), 1) if "raise RuntimeError" in text)
    args = CLI + ["simulate", "--scenario", "paper", "--controller", f"{own}:make", "--duration", "0.2", "--quiet",
                  "--out", str(tmp_path / "run"), "--no-report"]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1
    assert f"RuntimeError: bug in my compensator (raised in {own}, line {line}, in output)" in r.stderr
    assert "Traceback" not in r.stderr
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["status"] == "failed" and f"line {line}, in output" in m["reason"] and "traceback" not in m
    r = subprocess.run(args + ["--debug"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "Traceback (most recent call last)" in r.stderr and 'raise RuntimeError' in r.stderr
