"""The figures of a study: a comparison's overlay (compare.png, from compare.json and its runs'
logs) and a trials folder's learning curve (trials.png, from trials.json). runs/ writes the data;
these draw it, so that a study drawn again later draws the same figure."""

from __future__ import annotations

import json
from pathlib import Path

from ..common.paper import PAPER
from .plots import plot_compare


def draw_study(out_dir) -> list[Path]:
    """Draws what out_dir holds: compare.png beside a compare.json, trials.png beside every
    trials.json (the folder's own, or its runs' under runs/ for `compare --trials`). Returns the
    figures written."""
    out_dir = Path(out_dir)
    written = []
    if (out_dir / "compare.json").is_file():
        result = json.loads((out_dir / "compare.json").read_text())
        logs = {r["label"]: Path(r["out_dir"]) / "log.npz" for c in result["controllers"].values() for r in c["runs"]
                if r.get("out_dir") and (Path(r["out_dir"]) / "log.npz").exists()}
        if logs:
            written.append(plot_compare(logs, out_dir / "compare.png"))
    for summary in sorted(out_dir.glob("trials.json")) + sorted(out_dir.glob("runs/*/trials.json")):
        written.append(plot_learning_curve(json.loads(summary.read_text()), summary.with_name("trials.png")))
    return written


def plot_learning_curve(summary: dict, png_path) -> Path:
    """eps_s and eps_lambda per trial (the whole run) and per lap (RMS ||L s||, RMS lambda_err),
    on log scales, the paper's figures dotted where they apply (the paper's task run whole)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    rows = summary["trials"]
    for ax, whole, lap_key, unit in ((axes[0], "eps_s", "rms_L_s", "rad/s"), (axes[1], "eps_lambda", "rms_lambda_err", "N")):
        ks = [r["trial"] for r in rows if r.get(whole) is not None]
        ax.plot(ks, [r[whole] for r in rows if r.get(whole) is not None], "o-", label=f"{whole}, the whole trial")
        xs, ys = [], []
        for r in rows:
            laps = r.get("laps") or []
            for j, lap in enumerate(laps):
                xs.append(r["trial"] - 0.5 + (j + 1) / (len(laps) + 1))
                ys.append(lap[lap_key])
        if xs:
            ax.plot(xs, ys, "s", ms=4, label=f"RMS per lap ({lap_key})")
        if summary.get("paper_figures_apply"):  # the paper's task run whole (runs/paper_task.py)
            name = summary["controller"] if summary["controller"] in PAPER else "neural"
            ax.axhline(PAPER[name][whole], ls=":", color="k", lw=1, label=f"the paper's {name}: {PAPER[name][whole]}")
        ax.set_yscale("log")
        ax.set_xlabel("trial")
        ax.set_xticks([r["trial"] for r in rows])
        ax.set_ylabel(f"[{unit}]")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize="small")
    fig.suptitle(f"{summary['scenario']} / {summary['controller']}: learning across trials "
                 f"(trial 1 from {summary['first_start']})", fontsize="medium")
    png_path = Path(png_path)
    fig.savefig(png_path, dpi=110)
    return png_path
