"""The tutorial notebook (examples/tutorial.ipynb) runs as a user runs it, every cell, with the
paper's run shortened. Pinned: it executes with no error, draws the station's diagram (an SVG
from Drake's GetGraphvizString where Graphviz is installed, as .ci/run installs it), runs the
paper's task and a compensator of one's own and prints their figures of merit."""

import shutil
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parent.parent / "examples" / "tutorial.ipynb"


def test_the_tutorial_runs_every_cell(tmp_path, monkeypatch):
    monkeypatch.setenv("SCORBOT_TUTORIAL_DURATION", "0.5")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    assert "completed: eps_s = " in text and "gravity model: eps_s = " in text
    assert "controller" in text and "plant" in text  # the station's systems, by name
    out = tmp_path / "out" / "tutorial"
    assert "digraph" in (out / "station.dot").read_text()
    if shutil.which("dot"):
        assert (out / "station.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    assert (out / "paper" / "metrics.json").is_file() and len(list((out / "paper").glob("fig*.png"))) == 4
