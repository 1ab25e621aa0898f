"""A run's figures: the envelope a long line is drawn from, the batch kinematics of Fig. 7, and
the processes that draw them beside the run (scorbot_drake/drawing.py).

Pinned: `drawn` keeps every stretch's smallest and largest sample (so every extreme of the log
is on the figure) and leaves short signals alone; `ScrewChain.positions` is `forward`'s position
row by row, to the bit; figures drawn by `FigureDrawers` are the same files, byte for byte, as
`plot_run` draws in the caller, and a drawing process that is gone costs nothing but time (its
share is drawn in the caller).
"""

import filecmp

import numpy as np
import pytest

from scorbot_drake.model.kinematics import ConstraintKinematics
from scorbot_drake.runs.simulate import simulate
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.views.drawing import FigureDrawers
from scorbot_drake.views.plots import drawn, plot_run


def test_drawn_keeps_each_stretchs_extremes_in_the_order_the_signal_meets_them():
    t = np.arange(10_001) * 1e-3
    y = np.sin(7 * t) + 0.01 * np.random.default_rng(0).standard_normal(t.size)
    y[1234] = 5.0  # a spike one sample wide
    t_d, y_d = drawn(t, y, buckets=100)
    assert t_d.shape == y_d.shape == (200,)
    assert y_d.max() == 5.0 and y_d.min() == y.min()
    assert np.all(np.diff(t_d) >= 0)  # time runs forward
    edges = np.linspace(0, t.size, 101).astype(int)
    for k in range(100):
        stretch = y[edges[k] : edges[k + 1]]
        assert sorted(y_d[2 * k : 2 * k + 2]) == sorted([stretch.min(), stretch.max()])
        rising = stretch[0] <= stretch[-1]
        assert (y_d[2 * k] <= y_d[2 * k + 1]) == rising


def test_drawn_leaves_short_signals_and_keeps_columns():
    t = np.linspace(0, 1, 50)
    y = np.column_stack([t, -t])
    assert drawn(t, y, buckets=100)[1] is y
    t_d, y_d = drawn(np.linspace(0, 1, 5000), np.column_stack([np.linspace(0, 1, 5000)] * 3), buckets=10)
    assert y_d.shape == (20, 3) and t_d.shape == (20,)
    np.testing.assert_array_equal(y_d[:, 0], y_d[:, 2])


def test_positions_is_forward_row_by_row_to_the_bit():
    chain = ConstraintKinematics.from_scenario(load_scenario("paper"))._chain
    Q = np.random.default_rng(1).uniform(-1.5, 1.5, size=(40, 5))
    expected = np.array([chain.forward(np.ascontiguousarray(q))[1] for q in Q])
    np.testing.assert_array_equal(chain.positions(Q), expected)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("drawing") / "run"
    m = simulate(load_scenario("paper"), controller="neural", out_dir=out, duration=0.3, progress=False)
    assert m["status"] == "completed"
    return out


def test_drawers_draw_the_same_files_as_plot_run(short_run, tmp_path):
    with FigureDrawers() as drawers:
        drawn_paths = drawers.start(short_run).result()
    local = plot_run(short_run, tmp_path)
    assert [p.name for p in drawn_paths] == [p.name for p in local] == [
        "fig4_joint2.png", "fig5_force.png", "fig6_learning_joint2.png", "fig7_path.png"]
    for theirs, ours in zip(drawn_paths, local):
        assert theirs.parent == short_run.resolve()
        assert filecmp.cmp(theirs, ours, shallow=False), theirs.name


def test_a_lost_drawing_process_leaves_its_share_to_the_caller(short_run):
    for png in short_run.glob("fig*.png"):
        png.unlink()
    drawers = FigureDrawers()
    try:
        drawers._second.join()
        for process in drawers._processes:
            process.kill()
            process.wait()
        paths = drawers.start(short_run, joint=3).result()
    finally:
        drawers.close()
    assert [p.name for p in paths] == ["fig4_joint3.png", "fig5_force.png", "fig6_learning_joint3.png",
                                       "fig7_path.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_a_relative_out_folder_takes_the_drawers_figures_without_drawing_them_again(tmp_path, monkeypatch):
    """`simulate --out REL` (as `make demo` gives it): the report takes the figures the drawing
    processes drew, and its own process draws none."""
    import scorbot_drake.views.plots as plots
    from scorbot_drake.cli import main

    drawn_here = []
    original = plots.plot_run
    monkeypatch.setattr(plots, "plot_run", lambda *a, **k: drawn_here.append(a[0]) or original(*a, **k))
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--scenario", "paper", "--duration", "0.3", "--out", "rel", "--quiet"]) == 0
    assert drawn_here == []
    assert len(list((tmp_path / "rel").glob("fig*.png"))) == 4 and (tmp_path / "rel" / "report.html").is_file()
