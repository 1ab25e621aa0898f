"""Live viewing in Meshcat (scorbot_drake/viewing.py, `simulate --meshcat`, `replay DIR`).

Pinned: a run drawn in a Meshcat is the headless run to the bit (its frames fall on plant
steps), and draws the arm and the contact forces; `simulate --meshcat` is paced to real time and
keeps its page until Enter or the end of input; `replay DIR` serves a page that Debian's
chromium, headless, shows with the table and the arm moving, and ends on Enter; a folder with no
run, or a frame rate that is not positive, is one line naming it.
"""

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from test_report import CHROMIUM, _pixels, needs_browser

from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.station.visualizers import frame_period

CLI = [sys.executable, "-m", "scorbot_drake.cli"]


def test_frames_fall_on_plant_steps():
    assert frame_period(0.001) == pytest.approx(0.02)
    assert frame_period(0.003) == pytest.approx(0.021)  # 7 steps, the nearest to 20 ms
    assert frame_period(0.05) == pytest.approx(0.05)  # never less than one step
    assert frame_period(0.0) == pytest.approx(0.02)  # a continuous plant: the period itself


def test_a_run_drawn_in_meshcat_is_the_headless_run_to_the_bit():
    from pydrake.geometry import Meshcat

    meshcat = Meshcat()
    drawn = simulate(load_scenario("paper"), duration=0.3, meshcat=meshcat)
    headless = simulate(load_scenario("paper"), duration=0.3)
    for key in ("eps_s", "eps_lambda", "max_W_fro", "mean_T_over_lambda_sliding"):
        assert drawn[key] == headless[key], key
    assert meshcat.HasPath("/drake/visualizer/scorbot")  # the arm
    assert meshcat.HasPath("/drake/contact_forces")  # the tool's contact force
    assert "animation" in meshcat.StaticHtml().lower()  # the run's recording, left to play again


def test_simulate_meshcat_is_paced_to_real_time_and_ends_at_the_end_of_input(tmp_path):
    out = tmp_path / "live"
    r = subprocess.run(CLI + ["simulate", "--scenario", "paper", "--duration", "0.5", "--out", str(out), "--quiet",
                              "--no-report", "--meshcat"], stdin=subprocess.DEVNULL, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Meshcat at http://" in r.stdout and "closed on the end of input" in r.stdout
    m = json.loads((out / "metrics.json").read_text())
    assert 0.8 < m["real_time_factor"] <= 1.02, m["real_time_factor"]  # paced: not faster than real time


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "run"
    m = simulate(load_scenario("paper"), duration=1.0, out_dir=out)
    assert m["status"] == "completed"
    return out


@needs_browser
def test_replay_serves_a_page_chromium_shows_with_the_arm_moving(saved_run, tmp_path):
    from playwright.sync_api import sync_playwright

    proc = subprocess.Popen(CLI + ["replay", str(saved_run)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=dict(os.environ, PYTHONUNBUFFERED="1"))
    try:
        url = None
        for line in proc.stdout:
            found = re.search(r"Meshcat at (http://\S+?): press Enter", line)
            if found:
                url = found.group(1)
                break
        assert url and url.startswith("http://localhost:"), url
        errors, shots = [], []
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=[
                "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox"])
            page = browser.new_page(viewport={"width": 1000, "height": 750})
            page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
            page.goto(url)
            page.wait_for_timeout(3000)
            for k in range(2):
                shots.append(tmp_path / f"live{k}.png")
                page.screenshot(path=str(shots[-1]))
                page.wait_for_timeout(400)
            browser.close()
        assert errors == [], errors
        a, b = _pixels(shots[0]), _pixels(shots[1])
        table = (a[..., 0] > 0.5) & (a[..., 0] > a[..., 2] + 0.15) & (a[..., 1] > a[..., 2])  # the brown table
        assert table.mean() > 0.02
        assert np.abs(a - b).max() > 0.1  # the recording plays: the arm moved between the shots
        out, _ = proc.communicate("\n", timeout=60)
        assert proc.returncode == 0 and "closed on Enter" in out
    finally:
        if proc.poll() is None:
            proc.kill()


def test_replay_refuses_a_folder_without_a_run_and_a_bad_frame_rate(tmp_path, saved_run):
    r = subprocess.run(CLI + ["replay", str(tmp_path)], capture_output=True, text=True, timeout=120,
                       stdin=subprocess.DEVNULL)
    assert r.returncode == 2 and f"no run in '{tmp_path}'" in r.stderr
    r = subprocess.run(CLI + ["replay", str(saved_run), "--fps", "0"], capture_output=True, text=True, timeout=120,
                       stdin=subprocess.DEVNULL)
    assert r.returncode == 2 and "--fps = 0.0 is out of range: allowed > 0" in r.stderr
