"""The run report (scorbot_drake/report.py), opened as a person would: in a real browser.

Pinned: `scorbot-drake simulate --out DIR` writes DIR/report.html; the page is one file that
loads nothing from the network (every request but the file itself is refused, and it still
renders); Debian's chromium, headless, shows it with no console error and a 3D replay whose
canvas is not blank (the table and the arm in it, the replay moving); the figures of merit stand
beside the paper's; a comparison's report holds each run, with one replay per controller.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scorbot_drake.runs.compare import compare
from scorbot_drake.views.report import write_report

CHROMIUM = shutil.which("chromium")
needs_browser = pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                                   reason="Debian's chromium is not installed (.ci/run installs it)")


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "paper"
    r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", "simulate", "--scenario", "paper", "--duration",
                        "1.5", "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "report.html" in r.stdout
    return out / "report.html"


def test_report_is_one_self_contained_file(paper_report):
    page = paper_report.read_text()
    assert page.count("<iframe") == 1 and "data:image/png;base64," in page
    assert not re.search(r"""(src|href)\s*=\s*["']?https?:""", page)  # nothing fetched from the network
    # 1.5 s of the paper's 21 s task: the paper's figures are not its yardstick, and the page says why
    assert "0.0363 (neural)" not in page and "not shown: the first 1.5 s of the task&#x27;s 21 s" in page
    assert "eps_s" in page and "scenario" in page
    assert paper_report.stat().st_size < 10e6


def _pixels(png: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    return mpimg.imread(png)[..., :3]


@needs_browser
def test_report_holds_the_runs_own_system_diagram(paper_report):
    """simulate writes the run's diagram.dot (Drake's GetGraphvizString of its own station) and
    the report draws it, as SVG where Graphviz is installed, naming the station's systems."""
    dot = (paper_report.parent / "diagram.dot").read_text()
    assert dot.startswith("digraph") and "controller" in dot and "plant" in dot
    page = paper_report.read_text()
    start = page.index('<details class="diagram">')
    diagram = page[start : page.index("</details>", start)]
    if shutil.which("dot"):
        assert "<svg" in diagram and "controller" in diagram and "ft_sensor" in diagram
    else:
        assert "Graphviz's dot is not installed" in diagram and "digraph" in diagram


def test_report_renders_in_headless_chromium_with_a_live_3d_replay(paper_report, tmp_path):
    from playwright.sync_api import sync_playwright

    assert CHROMIUM, "chromium is missing: .ci/run installs it"
    errors = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox",
            "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"])
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        page.on("console", lambda m: errors.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(f"page error: {e}"))
        refused = []

        def offline(route):
            if route.request.url.startswith(("file:", "data:", "about:", "blob:")):
                route.continue_()
            else:
                refused.append(route.request.url)
                route.abort()

        page.route("**/*", offline)
        page.goto(paper_report.as_uri())
        page.wait_for_timeout(2500)
        replay = page.locator("iframe.replay")
        shots = []
        for k in range(2):
            shots.append(tmp_path / f"replay{k}.png")
            replay.screenshot(path=str(shots[-1]))
            page.wait_for_timeout(700)
        frame = page.frame_locator("iframe.replay")
        assert frame.locator("canvas").count() >= 1
        browser.close()
    assert errors == [], errors
    assert refused == [], refused  # it asked for nothing beyond the file
    a, b = _pixels(shots[0]), _pixels(shots[1])
    assert a.std() > 0.05  # not a blank canvas
    table = (a[..., 0] > 0.5) & (a[..., 0] > a[..., 2] + 0.15) & (a[..., 1] > a[..., 2])  # the brown table
    assert table.mean() > 0.05
    assert np.abs(a - b).max() > 0.1  # the replay plays: the arm moved between the two shots


def test_a_comparison_report_holds_every_run_with_one_replay_per_controller(tmp_path):
    compare("paper", tmp_path, controllers=["neural", "pd"], duration=0.3, workers=2)
    page = write_report(tmp_path).read_text()
    assert page.count("<section>") == 3  # the comparison, then each run
    assert page.count("<iframe") == 2
    assert "neural" in page and "pd" in page


def test_the_metrics_table_sets_the_papers_figures_beside_the_papers_task_run_whole_only():
    from scorbot_drake.views.report import _metrics_table

    whole = {"controller": "neural", "status": "completed", "eps_s": 0.0635, "eps_lambda": 5.937,
             "paper_figures_apply": True}
    assert "0.0363 (neural)" in _metrics_table(whole) and "0.0667 (neural)" in _metrics_table(whole)
    short = dict(whole, paper_figures_apply=False, paper_figures_note="the first 3 s of the task's 21 s",
                 figures_absent={"mean_T_over_lambda_sliding": "no sample slides in contact"})
    table = _metrics_table(short)
    assert "0.0363" not in table and "not shown: the first 3 s of the task&#x27;s 21 s" in table
    assert "mean_T_over_lambda_sliding: no sample slides in contact" in table and "nan" not in table.lower()
