"""Figures of the paper, drawn headless (matplotlib's Agg canvas; pyplot is never imported, so
the global backend is left alone).

`plot_reference`: Fig. 3, the desired task: (a) the path in the table plane, (b) the desired
normal force lambda_d(t), (c) the desired joint trajectories q_d(t).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

REFERENCE_KEYS = ("t", "p_d", "q_d", "lambda_d")


def _load(data_or_npz_path) -> dict[str, np.ndarray]:
    if isinstance(data_or_npz_path, (str, Path)):
        with np.load(data_or_npz_path) as f:
            data = {k: f[k] for k in f.files}
    else:
        data = dict(data_or_npz_path)
    missing = [k for k in REFERENCE_KEYS if k not in data]
    if missing:
        raise ValueError(
            f"reference data lacks {missing}: it needs {list(REFERENCE_KEYS)} (see reference.write_reference)"
        )
    return data


def plot_reference(data_or_npz_path, png_path) -> Path:
    """Draws Fig. 3 from reference samples (a dict as from `reference.validate_reference`, or
    the .npz of `reference.write_reference`) into png_path; returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .world import JOINT_NAMES

    d = _load(data_or_npz_path)
    t, p, q, lam = d["t"], d["p_d"], d["q_d"], d["lambda_d"]
    fig = Figure(figsize=(15, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax_path, ax_force, ax_q = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1, 1.2, 1.5]})

    ax_path.plot(p[:, 0], p[:, 1], lw=1.5)
    ax_path.plot(p[0, 0], p[0, 1], "o", label="start")
    k = len(p) // 8  # an arrow for the sense of travel
    ax_path.annotate("", xy=p[k + 1], xytext=p[k], arrowprops={"arrowstyle": "-|>", "lw": 1.5})
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.set_xlabel("x [m]")
    ax_path.set_ylabel("y [m]")
    ax_path.set_title("(a) desired path on the table")
    ax_path.legend(loc="best")
    ax_path.grid(True, alpha=0.3)

    ax_force.plot(t, lam, lw=1.5)
    ax_force.set_xlabel("t [s]")
    ax_force.set_ylabel(r"$\lambda_d$ [N]")
    ax_force.set_title("(b) desired normal force")
    ax_force.grid(True, alpha=0.3)

    for i, name in enumerate(JOINT_NAMES):
        ax_q.plot(t, q[:, i], lw=1.2, label=f"$q_{{{i + 1}d}}$ {name}")
    ax_q.set_xlabel("t [s]")
    ax_q.set_ylabel("[rad]")
    ax_q.set_title("(c) desired joint trajectories")
    ax_q.legend(loc="best", fontsize="small")
    ax_q.grid(True, alpha=0.3)

    png_path = Path(png_path)
    fig.savefig(png_path, dpi=110)
    return png_path
