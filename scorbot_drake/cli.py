"""The command line: `scorbot-drake COMMAND --scenario NAME_OR_FILE ...`.

Commands:
  simulate  the closed loop on the task, headless: DIR/log.npz, DIR/metrics.json,
            DIR/scenario.yaml, the figures and DIR/report.html (--no-report: without them), a summary.
  compare   the neural, adaptive and PD controllers on the same task (neural for several
            seeds), in parallel processes: DIR/compare.json, compare.md, compare.png, runs/,
            report.html.
  report    DIR/report.html for a simulate or compare folder: one offline page with the
            figures of merit beside the paper's, the figures, the scenario and a 3D replay.
  replay    a saved run played in Meshcat (a browser page), looped, until Enter or Ctrl-C.
  sweep     an uncertainty study: N scenarios drawn with --vary KEY=LOW:HIGH, neural and
            adaptive on each, on the local cores or a Dask cluster (--address): DIR/rows.csv,
            summary.json, summary.png; an interrupted sweep resumes.
  plot      Figs. 4 to 6 of the paper from a run's folder, and the tip's path on the surface (7).
  reference the desired task sampled at the plant step (.npz), and Fig. 3.
  press   the arm held by a constant (statics) torque presses on the table; prints the
          measured force beside the commanded one.
  slide   the tip on the contact rig, pressed at 10 N and slid; prints T/N beside mu.
  controllers  the controllers by name (registry.py), each with what its f_hat is.
  keys    every scenario key with its type, default and meaning (docs/scenario.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import sys
import warnings
from pathlib import Path

from .registry import CONTROLLERS
from .checkpoint import WriteError
from .scenario import ScenarioError, load_scenario, with_overrides


def _cmd_press(args) -> int:
    from .statics import press

    scenario = load_scenario(args.scenario)
    r = press(scenario, normal_force=args.force, duration=args.duration)
    print(f"scenario {scenario.name}: arm held by the statics torque for lambda = {r.normal_force:.3f} N")
    print(f"  sensor lambda       {r.lambda_measured:9.4f} N  ({100 * (r.lambda_measured / r.normal_force - 1):+.3f} %)")
    print(f"  ContactResults f_z  {r.contact_force_z:9.4f} N")
    print(f"  min lambda (settled){r.lambda_min_after_settle:9.4f} N")
    print(f"  tip height          {1e6 * r.tip_z:9.1f} um (below 0: sunk into the table)")
    print(f"  plant step          {r.us_per_step:9.1f} us (whole diagram)")
    return 0


def _cmd_slide(args) -> int:
    from .contact_rig import slide

    scenario = load_scenario(args.scenario)
    print(f"scenario {scenario.name}: tip pad on the contact rig, {args.force} N, mu = {scenario.table.mu}")
    for v in args.speeds:
        r = slide(scenario, normal_force=args.force, speed=v)
        print(f"  v = {r.speed:.3f} m/s: T/N = {r.ratio:.4f}, N = {r.normal_force_mean:.4f} N "
              f"(min {r.normal_force_min:.4f}), {r.us_per_step:.0f} us/step")
    return 0


def _cmd_simulate(args) -> int:
    from .simulate import simulate

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    print(f"scenario {scenario.name}, controller {args.controller}" + (f", first {args.duration} s" if args.duration else ""))
    if args.trials != 1:
        return _cmd_trials(scenario, args)
    learned = None
    if args.warm_start:
        from .trials import learned_state_from

        learned = learned_state_from(args.warm_start, scenario, args.controller)
        print(f"  starting from the state {args.warm_start} learned")
    meshcat = _live_meshcat(scenario, args) if args.meshcat else None
    drawers = _figure_drawers() if args.out and not args.no_report else None
    try:
        m = simulate(scenario, controller=args.controller, out_dir=args.out, duration=args.duration,
                     progress=not args.quiet, meshcat=meshcat, learned_state=learned)
        print(summary(m, papers_task=is_papers_task(scenario)))
        if not args.out:
            print("  nothing saved: give --out DIR for the log, the metrics, the figures and the report")
        elif not args.no_report and not m.get("write_failed"):
            _write_report(args.out, drawers.start(args.out) if drawers else None)
    finally:
        if drawers:
            drawers.close()
    if meshcat is not None:
        keep_open(meshcat)
    if args.debug and m.get("traceback"):
        print(m["traceback"], file=sys.stderr, end="")
    if m["status"] != "completed":
        where = "" if m.get("write_failed") or not args.out else f"; the log up to there is in {args.out}"
        print(f"scorbot-drake: run {m['status']} at t = {m['stopped_at']:.3f} s: {m['reason']}{where}", file=sys.stderr)
        return 1
    return 0


def _cmd_trials(scenario, args) -> int:
    """simulate --trials N: the task N times, each trial from the last one's learned state."""
    from .trials import run_trials

    if args.meshcat:
        raise ScenarioError("--meshcat watches one run: leave out --trials, or watch a trial after with "
                            "`scorbot-drake replay DIR/trial-K`")

    def line(k, m):
        print(f"  trial {k} ({m['start']}): {m['status']}, eps_s {m.get('eps_s', float('nan')):.4f} rad/s, "
              f"eps_lambda {m.get('eps_lambda', float('nan')):.4f} N, after the landing "
              f"{m.get('eps_s_after_landing', float('nan')):.4f} / {m.get('eps_lambda_after_landing', float('nan')):.4f}")

    results = run_trials(scenario, args.controller, args.trials, out_dir=args.out, duration=args.duration,
                         progress=not args.quiet, warm_start=args.warm_start, on_trial=line)
    if not args.out:
        print("  nothing saved: give --out DIR for DIR/trial-1 ... and DIR/trials.json, trials.png, report.html")
    else:
        print(f"  written: {args.out}/trial-1 ... trial-{len(results)}, {args.out}/trials.json, {args.out}/trials.png")
        if not args.no_report:
            _write_report(args.out)
    last = results[-1]
    if last["status"] != "completed":
        print(f"scorbot-drake: trial {last['trial']} {last['status']} at t = {last['stopped_at']:.3f} s: {last['reason']}",
              file=sys.stderr)
        return 1
    return 0


def _live_meshcat(scenario, args):
    """The Meshcat of `simulate --meshcat`, the run paced to real time unless --set gives a pace."""
    from .viewing import start_meshcat

    if not any(kv.startswith("simulator.target_realtime_rate=") for kv in args.set):
        scenario.simulator.target_realtime_rate = 1.0
    return start_meshcat()


def _cmd_replay(args) -> int:
    from .viewing import replay_run, run_folder, start_meshcat

    try:
        folder = run_folder(args.dir)
        if not args.fps > 0:
            raise ValueError(f"--fps = {args.fps} is out of range: allowed > 0")
        meshcat = start_meshcat(args.port)
        length = replay_run(folder, meshcat, fps=args.fps)
    except (FileNotFoundError, ValueError) as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    print(f"  {folder}: {length:.2f} s of the run, looped (the animation controls are in the page's panel)")
    keep_open(meshcat)
    return 0


def keep_open(meshcat) -> None:
    from .viewing import keep_open as wait

    print(f"  closed on {wait(meshcat)}")


def _figure_drawers():
    """The processes that draw the run's figures while it runs its loop (drawing.py), or None
    where they cannot be started (the figures are then drawn after the loop, here)."""
    from .drawing import FigureDrawers

    try:
        return FigureDrawers()
    except OSError:
        return None


def _write_report(folder, figures=None) -> bool:
    """The run's report.html (figures, metrics, 3D replay); a failure to draw it is said, and
    noted in the run's metrics.json as `"report": "failed: ..."`, not raised: the log and the
    metrics are written before it."""
    from .report import write_report

    try:
        print(f"  wrote {write_report(folder, figures=figures)}")
        return True
    except Exception as e:  # the run's own files are written; the report is a view of them
        reason = f"{type(e).__name__}: {e}"
        print(f"scorbot-drake: could not write the report of {folder}: {reason}", file=sys.stderr)
        run = Path(folder) / "metrics.json"
        _note_failed_step(run if run.is_file() else Path(folder) / "compare.json", "report", reason)
        return False


def _note_failed_step(metrics_path: Path, step: str, reason: str) -> None:
    """Adds `step: "failed: reason"` to a metrics.json (a comparison's compare.json alike)."""
    import json

    try:
        m = json.loads(metrics_path.read_text())
        m[step] = f"failed: {reason}"
        metrics_path.write_text(json.dumps(m, indent=2))
    except (OSError, ValueError):
        pass  # no metrics to note it in: the message above is all there is


def _cmd_report(args) -> int:
    from .report import write_report

    try:
        replaced = (Path(args.dir) / "report.html").is_file()
        path = write_report(args.dir, replay=not args.no_replay)
        print(f"  {'replaced' if replaced else 'wrote'} {path}" + (" (without the 3D replay)" if args.no_replay else ""))
    except FileNotFoundError as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    return 0


def _cmd_compare(args) -> int:
    from .compare import compare, print_progress

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    print(f"scenario {scenario.name}: {', '.join(args.controllers)}"
          + (f", the networks for {args.seeds} seeds" if args.seeds > 1 and ({"neural", "neural_force"} & set(args.controllers)) else "")
          + (f", first {args.duration} s" if args.duration else "") + f", out {args.out}")
    try:
        result = compare(scenario, args.out, controllers=args.controllers, seeds=args.seeds, duration=args.duration,
                         workers=args.workers, progress=None if args.quiet else print_progress, trials=args.trials,
                         fresh=args.fresh)
    except KeyboardInterrupt:
        print(f"scorbot-drake: comparison interrupted; the table of the finished runs is in {args.out}/compare.md",
              file=sys.stderr)
        return 130
    print((Path(args.out) / "compare.md").read_text())
    print(f"  wrote {args.out}/compare.json, compare.md, compare.png, runs/")
    if not args.no_report:
        _write_report(args.out)
    failed = [r["label"] for c in result["controllers"].values() for r in c["runs"] if r["status"] != "completed"]
    if failed:
        print(f"scorbot-drake: runs that did not complete: {', '.join(failed)} (see compare.md)", file=sys.stderr)
    return 0


def _cmd_sweep(args) -> int:
    from .sweep import sweep

    scenario = load_scenario(args.scenario)

    def line(row):
        if row["status"] == "completed":
            print(f"  sample {row['sample']:>3} {row['controller']:9s} eps_s {float(row['eps_s']):.4f} rad/s, "
                  f"eps_lambda {float(row['eps_lambda']):.4f} N", flush=True)
        else:
            print(f"  sample {row['sample']:>3} {row['controller']:9s} {row['status']} at t = {float(row['stopped_at']):.3f} s: "
                  f"{row['reason']}", flush=True)

    print(f"scenario {scenario.name}: {args.samples} samples of {', '.join(args.vary)}, out {args.out}"
          + (f", on {args.address}" if args.address else ""))
    try:
        summary = sweep(scenario, args.vary, args.samples, args.out, controllers=args.controllers, duration=args.duration,
                        address=args.address, workers=args.workers, seed=args.seed, progress=None if args.quiet else line,
                        fresh=args.fresh)
    except KeyboardInterrupt:
        print(f"scorbot-drake: sweep interrupted; the finished rows are in {args.out}/rows.csv, run the same command "
              "again to finish it", file=sys.stderr)
        return 130
    for name, c in summary["controllers"].items():
        eps = c.get("eps_s")
        print(f"  {name:9s} {c['completed']}/{c['runs']} completed" + (f", eps_s median {eps['median']:.4f} "
              f"(p25 {eps['p25']:.4f}, p75 {eps['p75']:.4f})" if eps else ""))
    if "neural_wins_eps_s" in summary:
        w = summary["neural_wins_eps_s"]
        print(f"  neural has the lower eps_s on {w['neural_lower']} of {w['samples_with_both']} samples")
    print(f"  wrote {args.out}/rows.csv, summary.json, summary.png")
    return 0


def _cmd_plot(args) -> int:
    from .plots import plot_run

    try:
        paths = plot_run(args.run_dir, out_dir=args.out, joint=args.joint)
    except (FileNotFoundError, ValueError) as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    for p in paths:
        print(f"  wrote {p}")
    return 0


def _cmd_reference(args) -> int:
    from .plots import plot_reference
    from .reference import validate_reference, write_reference

    scenario = load_scenario(args.scenario)
    if not args.out and not args.plot:
        print("scorbot-drake: error: give --out FILE.npz and/or --plot FILE.png", file=sys.stderr)
        return 2
    if args.out:
        path = write_reference(scenario, args.out)
        print(f"  wrote {path} (t, q_d, qdot_d, qddot_d, theta1d, theta1d_dot, theta1d_ddot, lambda_d at "
              f"{scenario.plant.time_step * 1e3:g} ms)")
    if args.plot:
        data = args.out if args.out else validate_reference(scenario)
        print(f"  wrote {plot_reference(data, args.plot, scenario)}")
    return 0


def is_papers_task(scenario) -> bool:
    """The paper's task: its surface, tip and task as scenarios/paper.yaml has them (the gains
    and the rest may differ), where the paper's figures are the ones to stand beside."""
    paper = load_scenario("paper")

    def section(x):
        return type(x).__name__, dataclasses.asdict(x)

    return all(section(getattr(scenario, k)) == section(getattr(paper, k)) for k in ("surface", "tip", "task"))


def summary(m: dict, papers_task: bool = True) -> str:
    offset = m.get("mean_lambda_err_after_ramp", 0.0) < -1.0  # (P-29)'s signature: the weight left to the force loop
    why = ("; ours is larger with the paper's gains: its law leaves the arm's weight along J_h^T to the force loop, "
           "docs/results.md") if offset else ""
    paper_s, paper_l = ("   (paper: neural 0.0363, adaptive 0.0439)",
                        f"       (paper: neural 0.0667, adaptive 0.0671{why})") if papers_task else ("", "")
    lines = [
        f"  status      {m['status']} at t = {m['stopped_at']:.3f} s" + (f" ({m['reason']})" if m["reason"] else ""),
        f"  eps_s       {m.get('eps_s', float('nan')):.4f} rad/s{paper_s}",
        f"  eps_lambda  {m.get('eps_lambda', float('nan')):.4f} N{paper_l}",
        f"  max |lambda_err| after the ramp {m.get('max_abs_lambda_err_after_ramp', float('nan')):.4f} N, "
        f"mean {m.get('mean_lambda_err_after_ramp', float('nan')):+.4f} N",
        f"  T/lambda sliding {m.get('mean_T_over_lambda_sliding', float('nan')):.4f}",
    ]
    if "tip_error_rms_after_ramps" in m:
        lines.append(f"  after the ramps: lambda_err RMS {m['rms_lambda_err_after_ramps']:.4f} N, max "
                     f"{m['max_abs_lambda_err_after_ramps']:.4f} N; tip error RMS "
                     f"{1e3 * m['tip_error_rms_after_ramps']:.3f} mm, max {1e3 * m['tip_error_max_after_ramps']:.3f} mm")
    if "touchdown_overshoot" in m:  # a phased task (phases.py): its paper figures are the tracking phase's
        lines.append(f"  touchdown at t = {m['touchdown_time']:.3f} s: overshoot {100 * m['touchdown_overshoot']:.1f}% of "
                     f"lambda_d, within 10% after {m['touchdown_settle_time']:.3f} s"
                     + (f"; lift-off: the force gone {m['liftoff_time_to_zero_force']:.2f} s into the release, the "
                        f"tip {1e3 * m['final_tip_height']:.1f} mm above the surface at the end"
                        if "liftoff_time_to_zero_force" in m else ""))
    if "max_W_fro" in m:
        lines.append(f"  max ||W||_F {m['max_W_fro']:.4f}")
    lines.append(f"  wall {m['wall_time']:.1f} s, {m['real_time_factor']:.2f}x real time")
    if m.get("out_dir"):
        lines.append(f"  written: {m['out_dir']}/log.npz, {m['out_dir']}/metrics.json")
    return "\n".join(lines)


def _add_runs(sub) -> None:
    """simulate and compare."""
    s = sub.add_parser("simulate", help="run the closed loop on the task")
    s.add_argument("--scenario", default="paper", help="a name in scenarios/ or a YAML path")
    s.add_argument("--controller", default="neural", help=f"{', '.join(CONTROLLERS)} (see `scorbot-drake "
                   "controllers`) or FILE.py:FUNCTION for one's own")
    s.add_argument("--out", default=None, help="output folder for log.npz and metrics.json")
    s.add_argument("--duration", type=float, default=None, help="simulate only the first seconds")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html (figures, 3D replay)")
    s.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE",
                   help="scenario keys over the file's, e.g. task.lap_period=12 controller.K_F=2 (docs/scenario.md)")
    s.add_argument("--debug", action="store_true", help="a run that an error stops: print the whole traceback")
    s.add_argument("--trials", type=int, default=1, help="repeat the task N times, each trial from the state the "
                   "last one learned (the arm and the task reset): OUT/trial-1 ..., trials.json, trials.png")
    s.add_argument("--warm-start", default=None, metavar="RUN_DIR", help="start the controller from the state a saved "
                   "run of the same controller and task learned (its log's meta.learned_state)")
    s.add_argument("--meshcat", action="store_true", help="watch the run live in Meshcat (a browser page at the "
                   "printed URL), paced to real time (another pace: --set simulator.target_realtime_rate=R), "
                   "the page kept with the run's recording until Enter or Ctrl-C")
    s.set_defaults(func=_cmd_simulate)
    s = sub.add_parser("compare", help="the controllers side by side on the same task")
    s.add_argument("--scenario", default="paper", help="a name in scenarios/ or a YAML path")
    s.add_argument("--out", default="out/compare", help="output folder (default out/compare)")
    s.add_argument("--controllers", nargs="+", default=["neural", "adaptive", "pd"],
                   help=f"any of {', '.join(CONTROLLERS)} or FILE.py:FUNCTION (default: neural adaptive pd)")
    s.add_argument("--seeds", type=int, default=1, help="neural runs, one per seed of D (default 1)")
    s.add_argument("--duration", type=float, default=None, help="simulate only the first seconds")
    s.add_argument("--workers", type=int, default=None, help="processes at once (default: the cores)")
    s.add_argument("--quiet", action="store_true", help="no line per finished run")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html")
    s.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE",
                   help="scenario keys over the file's, e.g. task.lap_period=12 controller.K_F=2 (docs/scenario.md)")
    s.add_argument("--trials", type=int, default=1, help="each run repeated N times, each trial from the state the "
                   "last one learned; the table gives trial 1 (cold, the paper's protocol) and trial N")
    s.add_argument("--fresh", action="store_true", help="OUT holds another comparison: clear it and start over")
    s.set_defaults(func=_cmd_compare)


def _add_studies(sub) -> None:
    """report and sweep."""
    s = sub.add_parser("report", help="DIR/report.html: one offline page with a run's (or a comparison's) "
                       "figures, metrics and 3D replay")
    s.add_argument("dir", help="the --out folder of simulate or compare")
    s.add_argument("--no-replay", action="store_true", help="leave out the 3D replay (a smaller file)")
    s.set_defaults(func=_cmd_report)
    s = sub.add_parser("replay", help="a saved run played in Meshcat, looped, until Enter or Ctrl-C")
    s.add_argument("dir", help="the --out folder of simulate (or of compare: its first run)")
    s.add_argument("--fps", type=float, default=30.0, help="frames per simulated second (default 30)")
    s.add_argument("--port", type=int, default=None, help="Meshcat's port (default: the first free from 7000)")
    s.set_defaults(func=_cmd_replay)
    s = sub.add_parser("sweep", help="an uncertainty study over drawn scenarios")
    s.add_argument("--scenario", default="paper", help="a name in scenarios/ or a YAML path")
    s.add_argument("--vary", nargs="+", required=True, metavar="KEY=LOW:HIGH",
                   help="scenario fields to draw uniformly, e.g. table.mu=0.1:0.4 robot.mass_scale=0.8:1.2")
    s.add_argument("--samples", type=int, default=10, help="scenarios to draw (default 10)")
    s.add_argument("--out", default="out/sweep", help="output folder (default out/sweep); a sweep resumes there")
    s.add_argument("--controllers", nargs="+", default=["neural", "adaptive"],
                   help=f"any of {', '.join(CONTROLLERS)} or FILE.py:FUNCTION (default: neural adaptive)")
    s.add_argument("--duration", type=float, default=None, help="simulate only the first seconds")
    s.add_argument("--address", default=None, help="a Dask scheduler, tcp://host:8786 (default: the local cores)")
    s.add_argument("--workers", type=int, default=None, help="local processes at once (default: the cores)")
    s.add_argument("--seed", type=int, default=0, help="seed of the draws")
    s.add_argument("--quiet", action="store_true", help="no line per finished run")
    s.add_argument("--fresh", action="store_true", help="OUT holds another sweep: clear it and start over")
    s.set_defaults(func=_cmd_sweep)


def _add_tools(sub) -> None:
    """plot, reference, press, slide, controllers, keys."""
    s = sub.add_parser("plot", help="Figs. 4 to 6 of a run")
    s.add_argument("run_dir", help="the --out folder of a simulate run")
    s.add_argument("--joint", type=int, default=2, help="joint of Figs. 4 and 6, 1 to 5 (default 2)")
    s.add_argument("--out", default=None, help="folder for the PNGs (default: the run's folder)")
    s.set_defaults(func=_cmd_plot)
    s = sub.add_parser("reference", help="the desired task, sampled and plotted")
    s.add_argument("--scenario", default="paper")
    s.add_argument("--out", default=None, help="FILE.npz")
    s.add_argument("--plot", default=None, help="FILE.png, the paper's Fig. 3")
    s.set_defaults(func=_cmd_reference)
    s = sub.add_parser("press", help="the arm pressing on the table under a statics torque")
    s.add_argument("--scenario", default="paper", help="a name in scenarios/ or a YAML path")
    s.add_argument("--force", type=float, default=10.0, help="commanded normal force [N]")
    s.add_argument("--duration", type=float, default=1.0, help="simulated time [s]")
    s.set_defaults(func=_cmd_press)
    s = sub.add_parser("slide", help="the tip pressed and slid on the contact rig")
    s.add_argument("--scenario", default="paper")
    s.add_argument("--force", type=float, default=10.0)
    s.add_argument("--speeds", type=float, nargs="+", default=[0.03, 0.1])
    s.set_defaults(func=_cmd_slide)
    s = sub.add_parser("controllers", help="the controllers by name, each with what its f_hat is")
    s.set_defaults(func=_cmd_controllers)
    s = sub.add_parser("keys", help="every scenario key with its type, default and meaning (docs/scenario.md)")
    s.set_defaults(func=_cmd_keys)


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="scorbot-drake", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"scorbot-drake {_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    _add_runs(sub)
    _add_studies(sub)
    _add_tools(sub)
    return p


def _cmd_controllers(args) -> int:
    width = max(len(name) for name in CONTROLLERS)
    for e in CONTROLLERS.values():
        section = f" (controller.{e.section})" if e.section else ""
        print(f"  {e.name:<{width}}  {e.summary}{section}")
    print(f"  {'FILE.py:FUNCTION':<{width}}  one's own: FUNCTION(scenario, kinematics) returns the LeafSystem")
    return 0


def _cmd_keys(args) -> int:
    from .keys import reference_markdown

    print(reference_markdown(), end="")
    return 0


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("scorbot-drake")
    except PackageNotFoundError:  # run from a checkout that is not installed
        from . import __version__

        return __version__


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"scorbot-drake: warning: {' '.join(str(message).split())}", file=file or sys.stderr)


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    warnings.showwarning = _one_line_warning  # a scenario's old form, say: one line, not a traceback's three
    try:
        return args.func(args)
    except ScenarioError as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a file that could not be written or read: one line naming it
        name = f" {e.filename}" if getattr(e, "filename", None) else ""
        print(f"scorbot-drake: error:{name} {e.strerror or e}" if not isinstance(e, WriteError)
              else f"scorbot-drake: error: {e}", file=sys.stderr)
        return 1
    finally:
        if argv is None:  # the command line's own process, about to exit: its last garbage
            gc.freeze()  # collections would walk every object Drake, numba and the run made (0.3 s)


if __name__ == "__main__":
    sys.exit(main())
