"""The run report: one self-contained HTML file that opens offline (DIR/report.html).

It holds, for each run: its figures of merit beside the paper's (SPEC section 7), Figs. 4 to 7
(PNG, embedded), the scenario as YAML, and a 3D replay of the logged run, Drake's Meshcat
recording of the logged joint trajectory exported with `Meshcat.StaticHtml()` (its scripts
inside), with the desired contact path drawn on the surface and the measured contact force as an
arrow (5 mm per newton) drawn 4 cm beside the contact point, towards the viewer (at the point the
tool would hide it). `simulate` and `compare` write it; `scorbot-drake report DIR` after the fact.

The replay is built in a Meshcat of its own (a local server nothing needs to connect to): the
world's plant, scene graph and illustration geometry set to each logged sample at `fps`.
"""

from __future__ import annotations

import base64
import html
import json
import logging
import math
import tempfile
from pathlib import Path

import numpy as np

from ..common.paper import PAPER
from ..station.visualizers import FORCE_SCALE

ARROW_OFFSET = 0.04
"""How far beside the contact point the force arrow is drawn, towards the viewer [m]."""

_METRIC_ROWS = (
    ("status", "status", "{}"),
    ("eps_s", "eps_s [rad/s]", "{:.4f}"),
    ("eps_lambda", "eps_lambda [N]", "{:.4f}"),
    ("rms_lambda_err_after_ramps", "RMS lambda_err after the ramps [N]", "{:.4f}"),
    ("max_abs_lambda_err_after_ramps", "max |lambda_err| after the ramps [N]", "{:.4f}"),
    ("tip_error_rms_after_ramps", "tip error RMS after the ramps [m]", "{:.5f}"),
    ("mean_T_over_lambda_sliding", "T / lambda sliding", "{:.4f}"),
    ("max_W_fro", "max ||W||_F", "{:.4f}"),
    ("stopped_at", "stopped at [s]", "{:.3f}"),
    ("real_time_factor", "x real time", "{:.2f}"),
)


def _cone_obj(path: Path, radius: float = 0.006, height: float = 0.015, n: int = 16) -> Path:
    """A cone along +z, its base at z = 0: the arrow's head."""
    lines = ["v 0 0 %.6f" % height, "v 0 0 0"]
    for k in range(n):
        a = 2 * math.pi * k / n
        lines.append("v %.6f %.6f 0" % (radius * math.cos(a), radius * math.sin(a)))
    for k in range(n):
        i, j = 3 + k, 3 + (k + 1) % n
        lines.append(f"f 1 {i} {j}")
        lines.append(f"f 2 {j} {i}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _rotation_to(direction: np.ndarray):
    """A RotationMatrix whose z axis is direction (unit)."""
    from pydrake.math import RotationMatrix

    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(z, x), z]))


def replay_html(scenario, log: dict, fps: float = 30.0) -> str:
    """The 3D replay of a logged run, as Meshcat's static HTML (one file, scripts inside)."""
    return record_replay(scenario, log, _quiet_meshcat(), fps)


def record_replay(scenario, log: dict, meshcat, fps: float = 30.0) -> str:
    """Draws the world in meshcat and sets the recording of a logged run (the arm, the desired
    contact path, the contact force) playing in it, looped; returns the page as static HTML."""
    from ..model.surfaces.base import surface_from_config
    from ..runs.metrics import tip_points

    replay = _Replay(scenario, fps, meshcat)
    p_D, p_D_d, normals = tip_points(log, scenario, with_normals=True)
    surface = surface_from_config(scenario)
    rho = scenario.tip.rho
    beside = replay.draw_scene(p_D_d - rho * normals)

    def contact_point(k):  # D, or for a ball tip the foot of D on the surface
        return p_D[k] - rho * surface.gradient(p_D[k]) if rho else p_D[k]

    return replay.record(log, contact_point, beside)


def _quiet_meshcat():
    """A Meshcat of its own, without its "listening at" line: nothing connects to it."""
    from pydrake.geometry import Meshcat

    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        drake_log.setLevel(level)


class _Replay:
    """The world drawn in a Meshcat, and the recording of a logged run in it."""

    def __init__(self, scenario, fps: float, meshcat):
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
        from pydrake.systems.framework import DiagramBuilder

        from ..model.world import add_world

        self.meshcat = meshcat
        self.fps = fps
        builder = DiagramBuilder()
        self.world = add_world(builder, scenario)
        params = MeshcatVisualizerParams()
        params.role = Role.kIllustration
        params.publish_period = 1.0 / fps
        self.visualizer = MeshcatVisualizer.AddToBuilder(builder, self.world.scene_graph, self.meshcat, params)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.world.plant.GetMyMutableContextFromRoot(self.context)
        self.vis_context = self.visualizer.GetMyContextFromRoot(self.context)

    def draw_scene(self, desired_contact: np.ndarray):
        """Aims the camera at the desired contact path and draws it; the force arrow's offset."""
        from pydrake.geometry import Rgba

        target = desired_contact.mean(axis=0) if len(desired_contact) else np.array([0.3, 0.0, 0.0])
        view = np.array([0.25, -0.6, 0.4])
        self.meshcat.SetCameraPose(target + view, target)
        # The force runs along the tool's axis, inside its links: the arrow is drawn ARROW_OFFSET
        # beside the contact point, towards the viewer, at the contact's height.
        beside = ARROW_OFFSET * np.array([view[0], view[1], 0.0]) / np.hypot(view[0], view[1])
        self.meshcat.SetProperty("/Grid", "visible", False)
        step = max(1, len(desired_contact) // 2000)
        self.meshcat.SetLine("/desired_path", np.ascontiguousarray(desired_contact[::step].T), 3.0,
                             Rgba(0.1, 0.1, 0.1, 1.0))
        return beside

    def record(self, log: dict, contact_point, beside) -> str:
        """Records the logged arm and contact force at fps frames per second; the static HTML."""
        from pydrake.geometry import Cylinder, Mesh, MeshcatAnimation, Rgba

        t = log["t"]
        q = log["plant_state"][:, :5]
        with tempfile.TemporaryDirectory() as tmp:
            cone = _cone_obj(Path(tmp) / "cone.obj", radius=0.008, height=0.02)
            red = Rgba(0.85, 0.15, 0.1, 1.0)
            self.meshcat.SetObject("/contact_force/shaft", Cylinder(0.003, 1.0), red)
            self.meshcat.SetObject("/contact_force/head", Mesh(str(cone)), red)
            recording = self.visualizer.StartRecording(set_transforms_while_recording=False)
            wrench = log.get("wrench_D_W")
            frames = np.arange(0.0, t[-1] + 1e-9, 1.0 / self.fps) if len(t) else np.zeros(0)
            for frame, time in enumerate(frames):
                k = min(int(np.searchsorted(t, time)), len(t) - 1)
                self.context.SetTime(float(time))
                self.world.plant.SetPositions(self.plant_context, self.world.model, q[k])
                self.visualizer.ForcedPublish(self.vis_context)
                force = wrench[k, 3:] if wrench is not None else np.zeros(3)
                _record_force(recording, frame, force, contact_point(k) + beside)
            self.visualizer.StopRecording()
            recording.set_loop_mode(MeshcatAnimation.LoopMode.kLoopRepeat)  # it plays on until paused
            recording.set_repetitions(1_000_000)
            self.visualizer.PublishRecording()
            return self.meshcat.StaticHtml()


def _record_force(recording, frame: int, force: np.ndarray, where: np.ndarray) -> None:
    """The contact-force arrow in one frame: FORCE_SCALE long per newton, its tail at where."""
    from pydrake.math import RigidTransform

    length = FORCE_SCALE * float(np.linalg.norm(force))
    visible = length > 1e-4 and np.all(np.isfinite(force))
    R = _rotation_to(force) if visible else _rotation_to(np.array([0.0, 0.0, 1.0]))
    recording.SetTransform(frame, "/contact_force", RigidTransform(R, where))
    recording.SetTransform(frame, "/contact_force/shaft", RigidTransform([0.0, 0.0, max(length, 1e-4) / 2]))
    recording.SetProperty(frame, "/contact_force/shaft", "scale", [1.0, 1.0, max(length, 1e-4)])
    recording.SetTransform(frame, "/contact_force/head", RigidTransform([0.0, 0.0, max(length, 1e-4)]))
    recording.SetProperty(frame, "/contact_force", "visible", bool(visible))


def _provenance(record: dict | None) -> str:
    """What made the result (runs/provenance.py): versions, commit, host, the scenario's fingerprint."""
    if not record:
        return ""
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for k, v in record.items())
    return f'<details class="provenance"><summary>provenance: what made this result</summary><table>{rows}</table></details>'


def _diagram(run_dir: Path) -> str:
    """The run's system diagram (its diagram.dot, Drake's GetGraphvizString), drawn as SVG by
    Graphviz's dot where it is installed, else its source; folded, as it is wide."""
    import shutil
    import subprocess

    dot = run_dir / "diagram.dot"
    if not dot.is_file():
        return ""
    source = dot.read_text()
    summary = "<summary>the system diagram of this run (Drake's GetGraphvizString)</summary>"
    if shutil.which("dot"):
        try:
            svg = subprocess.run(["dot", "-Tsvg"], input=source, capture_output=True, text=True, timeout=60,
                                 check=True).stdout
            return f'<details class="diagram">{summary}{svg[svg.find("<svg"):]}</details>'
        except (OSError, subprocess.SubprocessError):
            pass
    return (f"<details class=\"diagram\">{summary}<p>Graphviz's dot is not installed here: its source, for "
            f"<code>dot -Tsvg diagram.dot</code>:</p><pre>{html.escape(source)}</pre></details>")


def img_tag(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<figure><img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}"><figcaption>{html.escape(path.stem)}</figcaption></figure>'


def _metrics_table(metrics: dict) -> str:
    name = metrics.get("controller", "")
    paper = PAPER.get(name) if metrics.get("paper_figures_apply") else None  # only beside the paper's task, whole
    rows = ["<tr><th>figure</th><th>this run</th><th>paper (Gierlak 2012)</th></tr>"]
    for key, label, fmt in _METRIC_ROWS:
        if key not in metrics or metrics[key] is None:
            continue
        value = metrics[key]
        text = fmt.format(value) if not isinstance(value, str) else value
        ref = ""
        if paper and key in ("eps_s", "eps_lambda"):
            ref = f"{paper[key]:.4f} ({name})"
        rows.append(f"<tr><td>{html.escape(label)}</td><td>{html.escape(text)}</td><td>{ref}</td></tr>")
    if metrics.get("reason"):
        rows.append(f"<tr><td>reason</td><td colspan=2>{html.escape(metrics['reason'])}</td></tr>")
    if metrics.get("signals") == "measured":  # an imported recording: no truth to measure
        rows.append("<tr><td>measured on</td><td colspan=2>the wire's samples alone (a recording)</td></tr>")
    rows += _link_rows(metrics.get("link"), metrics.get("measured"))
    for why in sorted(set(metrics.get("figures_absent", {}).values())):
        keys = ", ".join(k for k, w in metrics["figures_absent"].items() if w == why)
        rows.append(f"<tr><td>not measured</td><td colspan=2>{html.escape(keys)}: {html.escape(why)}</td></tr>")
    if metrics.get("paper_figures_note"):
        rows.append(f"<tr><td>the paper's figures</td><td colspan=2>not shown: {html.escape(metrics['paper_figures_note'])}"
                    "</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def _link_rows(link: dict | None, measured: dict | None) -> list[str]:
    """A split run's link (metrics.json `link`) and the figures of what was measured (`measured`)."""
    rows = []
    if measured and "eps_s" in measured:
        rows.append(f"<tr><td>measured eps_s / eps_lambda</td><td colspan=2>{measured['eps_s']:.4f} rad/s / "
                    f"{measured['eps_lambda']:.4f} N, of {html.escape(measured['from'])}</td></tr>")
    if not link:
        return rows
    text = f"{link['mode']}" + (f" at {link['rate']:g}x real time" if link.get("rate") else "")
    text += f", {link['samples_published']} samples of {1e3 * link['control_period']:g} ms"
    if "commands_on_time" in link:
        text += (f"; commands on time {link['commands_on_time']}, late {link['commands_late']}, missing "
                 f"{link['commands_missing']}, refused {sum(link['commands_refused'].values())}; "
                 f"deadline misses {link['deadline_misses']}")
    rows.append(f"<tr><td>the wire</td><td colspan=2>{html.escape(text)}</td></tr>")
    if "round_trip_p50_ms" in link:
        rows.append(f"<tr><td>round trip p50 / p99 / max</td><td colspan=2>{link['round_trip_p50_ms']:.3f} / "
                    f"{link['round_trip_p99_ms']:.3f} / {link['round_trip_max_ms']:.3f} ms; within one period "
                    f"{100 * link['within_one_period']:.1f}%</td></tr>")
    if "arm_step_p50_ms" in link:
        rows.append(f"<tr><td>the arm's step p50 / p99 / max</td><td colspan=2>{link['arm_step_p50_ms']:.3f} / "
                    f"{link['arm_step_p99_ms']:.3f} / {link['arm_step_max_ms']:.3f} ms; the machine's pauses "
                    f"{link['machine_pauses']} ({link['machine_paused_ms']:.0f} ms), the clock's slips after an overrun "
                    f"{link['clock_slips']} ({link['clock_slipped_ms']:.0f} ms)</td></tr>")
    if link.get("kept_up") is not None:  # real time
        rows.append("<tr><td>kept up with real time</td>" + ("<td colspan=2>yes</td></tr>" if link["kept_up"] else
                    "<td colspan=2 class=bad><b>no</b>: its figures are not those of a run at this pace</td></tr>"))
    return rows


STYLE = """body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.2em .6em;text-align:left}
td.bad{color:#b00}figure{display:inline-block;margin:.3em}img{max-width:560px}figcaption{font-size:small;color:#555}
iframe.replay{width:100%;height:560px;border:1px solid #ccc}pre{background:#f6f6f6;padding:.5em;overflow:auto;
max-height:24em}section{border-top:2px solid #ddd;margin-top:1.5em}details.diagram svg{max-width:100%;height:auto}"""


def run_section(run_dir: Path, replay: bool = True, title: str | None = None, figures=None) -> str:
    """The HTML of one run folder (as simulate writes it): metrics, figures, replay, scenario.
    figures: the run's figures being drawn elsewhere (`drawing.PendingFigures`), waited for after
    the replay is built; without it, the folder's own, drawn here if it has none."""
    from ..runs.run_folder import load_run, logged_scenario, signals_of
    from ..scenario.schema import scenario_from_text

    run_dir = Path(run_dir)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    log = signals_of(load_run(run_dir))
    scenario_text = (run_dir / "scenario.yaml").read_text() if (run_dir / "scenario.yaml").is_file() else None
    heading = title or f"{metrics.get('scenario')} / {metrics.get('controller')}"
    parts = [f"<section><h2>{html.escape(heading)}</h2>", _metrics_table(metrics)]
    if replay and scenario_text and len(log.get("t", [])):
        page = replay_html(logged_scenario(log) or scenario_from_text(scenario_text), log)
        parts.append("<h3>3D replay of the logged run</h3><p>The arm as logged, the desired contact path (black) "
                     "and the measured contact force (red, 5 mm per N, drawn 4 cm beside the contact point so "
                     "that the tool does not hide it). Drag to turn, scroll to zoom; the animation controls "
                     "are in the panel on the right.</p>")
        parts.append(f'<iframe class="replay" title="3D replay" srcdoc="{html.escape(page, quote=True)}"></iframe>')
    parts.append("".join(img_tag(p) for p in _figures(run_dir, log, figures)))
    parts.append(_diagram(run_dir))
    parts.append(_provenance(metrics.get("provenance")))
    if scenario_text:
        parts.append(f"<details><summary>scenario</summary><pre>{html.escape(scenario_text)}</pre></details>")
    parts.append("</section>")
    return "".join(parts)


def _figures(run_dir: Path, log: dict, pending) -> list[Path]:
    """The run's figure files: those being drawn (pending), else the folder's, else drawn now."""
    from .plots import plot_run

    if pending is not None:
        return pending.result()
    figures = sorted(run_dir.glob("fig*.png"))
    if not figures and len(log.get("t", [])):
        figures = plot_run(run_dir)
    return figures


def _comparison_header(folder: Path) -> tuple[str, list[Path]]:
    """The comparison's table and overlay, and its runs' folders (compare.json)."""
    result = json.loads((folder / "compare.json").read_text())
    runs = [Path(r["out_dir"]) for c in result["controllers"].values() for r in c["runs"]
            if r.get("out_dir") and (Path(r["out_dir"]) / "metrics.json").is_file()]
    parts = ["<section><h2>The comparison</h2>"]
    if (folder / "compare.md").is_file():
        parts.append(f"<pre>{html.escape((folder / 'compare.md').read_text())}</pre>")
    if (folder / "compare.png").is_file():
        parts.append(img_tag(folder / "compare.png"))
    parts.append(_provenance(result.get("provenance")))
    parts.append("</section>")
    return "".join(parts), runs


def _trials_header(folder: Path) -> tuple[str, list[Path]]:
    """A --trials folder's learning curve and table (trials.json), and its trials' folders."""
    summary = json.loads((folder / "trials.json").read_text())
    rows = ["<tr><th>trial</th><th>start</th><th>status</th><th>eps_s [rad/s]</th><th>eps_lambda [N]</th>"
            "<th>after the landing: eps_s, eps_lambda</th><th>per lap: RMS ||L s||, RMS lambda_err</th></tr>"]

    def f(x, d=4):
        return "-" if x is None else f"{x:.{d}f}"

    for r in summary["trials"]:
        laps = "; ".join(f"lap {lap['lap']}: {lap['rms_L_s']:.4f}, {lap['rms_lambda_err']:.4f}" for lap in r["laps"])
        rows.append(f"<tr><td>{r['trial']}</td><td>{html.escape(str(r['start']))}</td><td>{html.escape(r['status'])}</td>"
                    f"<td>{f(r['eps_s'])}</td><td>{f(r['eps_lambda'])}</td><td>{f(r.get('eps_s_after_landing'))}, "
                    f"{f(r.get('eps_lambda_after_landing'))}</td><td>{html.escape(laps)}</td></tr>")
    parts = [f"<section><h2>Learning across trials ({html.escape(summary['controller'])}, trial 1 from "
             f"{html.escape(summary['first_start'])})</h2><table>{''.join(rows)}</table>"]
    if (folder / "trials.png").is_file():
        parts.append(img_tag(folder / "trials.png"))
    parts.append("</section>")
    runs = [folder / f"trial-{r['trial']}" for r in summary["trials"] if (folder / f"trial-{r['trial']}" / "metrics.json").is_file()]
    return "".join(parts), runs


def write_report(folder, run_dirs=None, replay: bool = True, title: str | None = None, figures=None) -> Path:
    """Writes folder/report.html for the run in folder (simulate's --out), for a comparison's
    folder (compare.json: its table, overlay and every run, each controller's first run
    replayed), for a --trials folder (trials.json: the learning curve and every trial), or for
    run_dirs; returns its path. figures: the figures of the run in folder
    being drawn elsewhere (`drawing.PendingFigures`)."""
    folder = Path(folder)
    header = ""
    if run_dirs is None and (folder / "compare.json").is_file():
        header, run_dirs = _comparison_header(folder)
    elif run_dirs is None and (folder / "trials.json").is_file():
        header, run_dirs = _trials_header(folder)
    elif run_dirs is None:
        run_dirs = [folder] if (folder / "metrics.json").is_file() else sorted(
            p.parent for p in folder.glob("*/metrics.json"))
    if not run_dirs:
        raise FileNotFoundError(f"no run in '{folder}': give the --out folder of `scorbot-drake simulate` or `compare`")
    sections, replayed = [header], set()
    for run in run_dirs:
        controller = json.loads((Path(run) / "metrics.json").read_text()).get("controller")
        drawing = figures if figures is not None and Path(run).resolve() == Path(figures.run_dir).resolve() else None
        sections.append(run_section(Path(run), replay=replay and controller not in replayed,
                                    title=Path(run).name if len(run_dirs) > 1 else None, figures=drawing))
        replayed.add(controller)
    if title is None and len(run_dirs) == 1:
        m = json.loads((Path(run_dirs[0]) / "metrics.json").read_text())
        title = f"scorbot_drake report: {m.get('scenario')}, {m.get('controller')} controller"
    head = title or f"scorbot_drake report: {folder.name}"
    page = (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>{html.escape(head)}</title>"
            f"<style>{STYLE}</style></head><body><h1>{html.escape(head)}</h1>"
            "<p>Hybrid position/force control of the SCORBOT-ER 4pc (P. Gierlak, ICAISC 2012), simulated with "
            "Drake by scorbot_drake. Figures of merit: SPEC section 7.</p>" + "".join(sections) + "</body></html>")
    out = folder / "report.html"
    out.write_text(page)
    return out
