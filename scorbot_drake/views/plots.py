"""Figures of the paper, drawn headless (matplotlib's Agg canvas; pyplot is never imported, so
the global backend is left alone).

`plot_reference`: Fig. 3, the desired task: (a) the path in the table plane (on any other surface:
the surface and the path of D in 3D), (b) the desired normal force lambda_d(t), (c) the desired
joint trajectories q_d(t).
`plot_path`: the surface with the desired path of D, and the one the run made, in 3D.
`plot_run`: Figs. 4 to 6 of a run: the parts of one joint's control signal (u, f_hat, u_F,
u_PD, nu), the normal and tangential forces with the force error, ||L s|| and the weights.
`plot_compare`: the comparison's overlay of ||L s|| and lambda_err of several runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..runs.run_folder import load_run, logged_scenario, signals_of

REFERENCE_KEYS = ("t", "p_d", "q_d", "lambda_d")
DRAWN_BUCKETS = 2000
"""How many stretches of time a figure's line keeps (its envelope, two points each): above the
pixel columns of the widest figure (11 in at 110 dpi), so the drawing is the full log's."""


def drawn(t, y, buckets: int = DRAWN_BUCKETS):
    """(t, y) as drawn: a long signal cut into `buckets` stretches of consecutive samples, each
    kept as its smallest and largest value (in the order the signal runs through them, at the
    stretch's first and last time). Every stretch is narrower than a pixel, so the figure shows
    the same line, extremes included, as with every 1 ms sample, at a fraction of the cost.
    y is (n,) or (n, k)."""
    t, y = np.asarray(t), np.asarray(y)
    n = len(t)
    if n <= 2 * buckets:
        return t, y
    starts = np.linspace(0, n, buckets + 1).astype(int)
    first, last = starts[:-1], starts[1:] - 1
    low, high = np.minimum.reduceat(y, first, axis=0), np.maximum.reduceat(y, first, axis=0)
    rising = y[first] <= y[last]
    pair = np.stack([np.where(rising, low, high), np.where(rising, high, low)], axis=1)
    return np.stack([t[first], t[last]], axis=1).ravel(), pair.reshape((2 * buckets,) + y.shape[1:])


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


def _surface_grid(surface, p_path: np.ndarray, margin: float = 0.03):
    """(X, Y, Z) of a patch of the surface around the path points p_path (n x 3), or None for a
    surface that gives no patch (a kind of one's own may not)."""
    try:
        P = surface.patch(p_path, margin)
    except NotImplementedError:
        return None
    return P[..., 0], P[..., 1], P[..., 2]


def surface_kind(scenario) -> str:
    """What the task's surface is called in titles ("table", "sphere", ...)."""
    from ..model.surfaces.base import surface_from_config

    return surface_from_config(scenario).kind


def _spare_color(taken: dict) -> str:
    """A colour that no registered controller and no line drawn so far has."""
    from ..control.registry import CONTROLLERS, SPARE_COLORS

    used = {e.color for e in CONTROLLERS.values()} | set(taken.values())
    return next((c for c in SPARE_COLORS if c not in used), "black")


def color_of(name: str):
    """A controller's plot colour (registry.CONTROLLERS), None for one not registered."""
    from ..control.registry import CONTROLLERS

    entry = CONTROLLERS.get(name)
    return entry.color if entry else None


def draw_surface_path(ax, scenario, p_D_d: np.ndarray, p_D: np.ndarray | None = None) -> None:
    """Draws on a 3D axes the task's surface, the desired path of the contact point (D, or for a
    ball tip the foot of D on the surface) and the run's, the start and a few surface normals."""
    from ..model.surfaces.base import surface_from_config

    surf = surface_from_config(scenario)
    rho = scenario.tip.rho

    def feet(points):
        return np.array([p - rho * surf.gradient(p) for p in points]) if rho else points

    c_d = feet(p_D_d)
    grid = _surface_grid(surf, c_d)
    if grid is not None:
        ax.plot_surface(*grid, color="tab:gray", alpha=0.25, linewidth=0.3, edgecolor="0.55")
    ax.plot(*c_d.T, "k--", lw=1.2, label="desired contact path")
    if p_D is not None:
        ax.plot(*feet(p_D).T, color="tab:blue", lw=0.9, label="contact path in the run")
    ax.plot(*c_d[0], "o", color="tab:red", label="start")
    pts = np.vstack([c_d] + ([np.column_stack([g.ravel() for g in grid])] if grid is not None else []))
    centre, span = (pts.max(axis=0) + pts.min(axis=0)) / 2, np.ptp(pts, axis=0)
    extent = np.maximum(span, 0.2 * span.max())  # one scale on every axis, none flatter than a fifth
    for k in np.linspace(0, len(c_d) - 1, 9).astype(int)[:-1]:
        ax.quiver(*c_d[k], *(0.1 * span.max() * surf.gradient(p_D_d[k])), color="tab:green", lw=0.8,
                  label="surface normal" if k == 0 else None)
    ax.set_xlim(centre[0] - extent[0] / 2, centre[0] + extent[0] / 2)
    ax.set_ylim(centre[1] - extent[1] / 2, centre[1] + extent[1] / 2)
    ax.set_zlim(centre[2] - extent[2] / 2, centre[2] + extent[2] / 2)
    ax.set_box_aspect(extent)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize="small")


def plot_reference(data_or_npz_path, png_path, scenario=None) -> Path:
    """Draws Fig. 3 from reference samples (a dict as from `reference.validate_reference`, or
    the .npz of `reference.write_reference`) into png_path; returns the path. With a scenario
    whose surface is not the table, panel (a) draws the surface and D's path in 3D."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..common.arm import JOINT_NAMES

    d = _load(data_or_npz_path)
    t, p, q, lam = d["t"], d["p_d"], d["q_d"], d["lambda_d"]
    fig = Figure(figsize=(16, 4.8), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(1, 3, width_ratios=[1.3, 1.2, 1.5])
    kind = surface_kind(scenario) if scenario is not None else "table"
    in_3d = kind != "table" and "p_D_d" in d
    if in_3d:
        ax_path = fig.add_subplot(grid[0], projection="3d")
        draw_surface_path(ax_path, scenario, d["p_D_d"])
        ax_path.set_title(f"(a) desired path on the {kind}")
    else:
        ax_path = fig.add_subplot(grid[0])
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
    ax_force, ax_q = fig.add_subplot(grid[1]), fig.add_subplot(grid[2])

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


def plot_path(scenario, log, png_path) -> Path:
    """The surface with the desired path of D and the path D took in the run (from the logged
    q and q_d), in 3D; returns the PNG path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..runs.metrics import tip_points

    p_D, p_D_d = tip_points(log, scenario)
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    every = max(1, len(p_D) // (2 * DRAWN_BUCKETS))  # a smooth path in 3D: every few ms is the same line
    draw_surface_path(ax, scenario, p_D_d[::every], p_D[::every])
    err = 1e3 * np.linalg.norm(p_D - p_D_d, axis=1)
    task = scenario.task
    after = log["t"] > max(task.ramp_time, task.force_ramp_time)  # as metrics.json's *_after_ramps
    which = "after the ramps" if after.any() else "whole run"
    err = err[after] if after.any() else err
    ax.set_title(f"{scenario.name}: the tip's path on the {surface_kind(scenario)}\ntip error {which}: "
                 f"RMS {np.sqrt(np.mean(err**2)):.2f} mm, max {err.max():.2f} mm", fontsize="medium")
    png_path = Path(png_path)
    fig.savefig(png_path, dpi=110)
    return png_path


# --- the figures of a run (Figs. 4 to 6) -----------------------------------------------------


def _new_figure(rows, size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True)
    return fig, np.atleast_1d(axes)


def _finish(ax, ylabel, title):
    ax.set_ylabel(ylabel)
    ax.set_title(title, loc="left", fontsize="medium")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small", ncol=3)


FIGURES = ("fig4", "fig5", "fig6", "fig7")
"""A run's figures, by the first part of their file names: Figs. 4 to 6 of the paper, and Fig. 7,
the path of D on the surface in 3D."""


def plot_run(run_dir_or_log, out_dir=None, joint: int = 2, which=FIGURES) -> list[Path]:
    """Draws Figs. 4 to 7 (those named in which, of FIGURES) from a run's log (joint is 1-based,
    as in the paper) into out_dir (default: the run's folder). Returns the PNG paths."""
    log = signals_of(load_run(run_dir_or_log))
    if not 1 <= joint <= 5:
        raise ValueError(f"joint = {joint} is out of range: allowed 1 to 5")
    unknown = sorted(set(which) - set(FIGURES))
    if unknown:
        raise ValueError(f"which = {unknown}: allowed {list(FIGURES)}")
    out_dir = _run_out_dir(run_dir_or_log, out_dir)
    paths = []
    for name, draw in (("fig4", _plot_control_signal), ("fig5", _plot_forces), ("fig6", _plot_learning)):
        if name in which:
            paths.append(draw(log, joint, out_dir))
    # The path of D on the surface, in 3D (the scenario is in the log of every run since the
    # surfaces came; older logs lack it and get Figs. 4 to 6 alone).
    scenario = logged_scenario(log) if "fig7" in which else None
    if scenario is not None and "reference.q_d" in log and len(log["t"]):
        paths.append(plot_path(scenario, log, out_dir / "fig7_path.png"))
    return paths


def _run_out_dir(run_dir_or_log, out_dir) -> Path:
    """Where a run's figures go, made: out_dir, or by default the run's folder."""
    if out_dir is None:
        if isinstance(run_dir_or_log, dict):
            raise ValueError("out_dir is needed when the log is given as a dict")
        out_dir = Path(run_dir_or_log) if Path(run_dir_or_log).is_dir() else Path(run_dir_or_log).parent
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir


def _plot_signals(ax, log, t, j, lines) -> bool:
    """Plots those of lines (key, label, width) that the log holds; False if it holds none."""
    held = [(key, label, lw) for key, label, lw in lines if key in log]
    for key, label, lw in held:
        ax.plot(*drawn(t, log[key][:, j]), lw=lw, label=label)
    return bool(held)


def _plot_control_signal(log, joint: int, out_dir: Path) -> Path:
    """Fig. 4: the parts of the control signal of one joint (1-based): those the controller logs
    (a controller of one's own may give its actuation alone)."""
    j, t = joint - 1, log["t"]
    label = str(log.get("meta.controller", "controller"))
    fig, (a, b) = _new_figure(2, (11, 6.5))
    _plot_signals(a, log, t, j, [("controller.actuation", f"$u_{joint}$", 1.2),
                                 ("controller.f_hat", rf"$\hat f_{joint}$", 1.2),
                                 ("controller.u_F", f"$u_{{F{joint}}}$ (enters u with -)", 1.2)])
    _finish(a, "[N m]", f"Fig. 4a: control signal of joint {joint} and its compensating part ({label})")
    if _plot_signals(b, log, t, j, [("controller.u_PD", rf"$u_{{PD{joint}}} = [K_D L s]_{joint}$", 1.0),
                                    ("controller.nu", rf"$\nu_{joint} = [-J_b^T F_E]_{joint}$", 1.0)]):
        _finish(b, "[N m]", "Fig. 4b: PD part and friction-wrench cancellation")
    else:
        b.text(0.5, 0.5, "this controller logs no parts of its law (u_PD, nu)", ha="center", transform=b.transAxes)
    b.set_xlabel("t [s]")
    path = out_dir / f"fig4_joint{joint}.png"
    fig.savefig(path, dpi=110)
    return path


def _plot_forces(log, joint: int, out_dir: Path) -> Path:
    """Fig. 5: the normal and tangential forces, and the force error."""
    t = log["t"]
    lam = log["lambda"].ravel()
    T = np.linalg.norm(log["F_E"][:, 3:], axis=1)
    mu = float(log["meta.mu"]) if "meta.mu" in log else None
    fig, (a, b) = _new_figure(2, (11, 6.5))
    a.plot(*drawn(t, log["reference.lambda_d"].ravel()), "k--", lw=1.0, label=r"$\lambda_d$")
    a.plot(*drawn(t, lam), lw=1.0, label=r"$\lambda$ (measured)")
    a.plot(*drawn(t, T), lw=1.0, label="T (tangential, measured)")
    if mu is not None:
        a.plot(*drawn(t, mu * lam), ":", lw=1.0, label=rf"$\mu \lambda$, $\mu$ = {mu:g}")
    _finish(a, "[N]", "Fig. 5a: normal force and tangential (friction) force")
    b.plot(*drawn(t, errors_of(log)[1]), lw=1.0, label=r"$\lambda_{err} = \lambda_d - \lambda$")
    _finish(b, "[N]", "Fig. 5b: force error")
    b.set_xlabel("t [s]")
    path = out_dir / "fig5_force.png"
    fig.savefig(path, dpi=110)
    return path


def _plot_learning(log, joint: int, out_dir: Path) -> Path:
    """Fig. 6: ||L s|| and the weights of one joint's network (or the compensator's state)."""
    j, t = joint - 1, log["t"]
    fig, (a, b) = _new_figure(2, (11, 6.5))
    a.plot(*drawn(t, errors_of(log)[0]), lw=1.0, label=r"$\|L s\|$")
    _finish(a, "[rad/s]", "Fig. 6a: filtered tracking error")
    W = log.get("controller.compensator_state")
    sizes = log.get("meta.W_sizes")
    if W is not None and W.shape[1] and sizes is not None and len(sizes) == 5:
        start = int(np.sum(sizes[:j]))
        Wj = W[:, start : start + int(sizes[j])]
        b.plot(*drawn(t, Wj), lw=0.8)
        b.plot([], [], lw=0.8, label=f"the {Wj.shape[1]} weights of $W_{joint}$")
        _finish(b, "[-]", f"Fig. 6b: weights of the network of joint {joint}")
    elif W is not None and W.shape[1]:
        b.plot(*drawn(t, W), lw=0.8)
        b.plot([], [], lw=0.8, label="compensator state")
        _finish(b, "[-]", "Fig. 6b: the compensator's adapted parameters")
    else:
        b.text(0.5, 0.5, "no adapted parameters in this controller", ha="center", transform=b.transAxes)
    b.set_xlabel("t [s]")
    path = out_dir / f"fig6_learning_joint{joint}.png"
    fig.savefig(path, dpi=110)
    return path


def errors_of(log) -> tuple[np.ndarray, np.ndarray]:
    """(||L s||, lambda_err) of a logged run: the controller's, or for a controller that logs
    none the station's (metrics.tracking_errors, from the scenario the run logged)."""
    from ..runs.metrics import tracking_errors

    if "controller.L_s_norm" in log and "controller.lambda_err" in log:
        return log["controller.L_s_norm"].ravel(), log["controller.lambda_err"].ravel()
    scenario = logged_scenario(log)
    if scenario is None:
        raise ValueError("the log holds neither the controller's L_s_norm and lambda_err nor its scenario")
    return tracking_errors(log, scenario)[:2]


def compare_style(name: str) -> dict:
    """A controller's z-order in the comparison overlay, and its opacity if its own (registry
    entries' plot_zorder, plot_alpha: the paper's controller on top, the baseline faded)."""
    from ..control.registry import CONTROLLERS

    entry = CONTROLLERS.get(name)
    style = {"zorder": entry.plot_zorder if entry else 2.5}
    if entry and entry.plot_alpha is not None:
        style["alpha"] = entry.plot_alpha
    return style


def plot_compare(logs: dict, png_path) -> Path:
    """The comparison overlay: ||L s|| and lambda_err over time, one line per run. logs maps a
    run's label (e.g. 'neural_seed0', 'adaptive') to its log.npz or folder. The first run of a
    controller is drawn bold and labelled; further seeds of it thin, in the same colour."""
    from ..control.registry import short_name

    fig, (a, b) = _new_figure(2, (11, 6.5))
    seen, colors = set(), {}
    for label, path in logs.items():
        log = signals_of(load_run(path))
        name = short_name(str(log.get("meta.controller", label)))
        first = name not in seen
        seen.add(name)
        style = {"color": colors.setdefault(name, color_of(name) or _spare_color(colors)), "lw": 1.0 if first else 0.5,
                 "alpha": 1.0 if first else 0.4, **compare_style(name)}
        t = log["t"]
        L_s_norm, lambda_err = errors_of(log)
        a.plot(*drawn(t, L_s_norm), label=name if first else None, **style)
        b.plot(*drawn(t, lambda_err), label=name if first else None, **style)
    a.set_yscale("log")
    _finish(a, "[rad/s]", r"$\|L s\|$, the filtered tracking error (log scale)")
    _finish(b, "[N]", r"$\lambda_{err} = \lambda_d - \lambda$")
    b.set_xlabel("t [s]")
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=110)
    return png_path
