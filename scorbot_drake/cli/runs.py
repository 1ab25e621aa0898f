"""simulate and compare: the runs, their summary, their figures and their report."""

from __future__ import annotations

import sys
from pathlib import Path

from ..common.checks import ScenarioError
from ..common.paper import PAPER
from ..control.registry import CONTROLLERS, default_controllers
from ..scenario.schema import load_scenario, with_overrides


def add_run_commands(sub) -> None:
    """simulate and compare."""
    s = sub.add_parser("simulate", help="run the closed loop on the task")
    s.add_argument("--scenario", default="paper", help="a name in scenarios/ or a YAML path")
    s.add_argument("--controller", default=default_controllers("simulate")[0],
                   help=f"{', '.join(CONTROLLERS)} (see `scorbot-drake controllers`) or FILE.py:FUNCTION for one's own")
    s.add_argument("--out", default=None, help="output folder for log.npz and metrics.json")
    s.add_argument("--duration", type=float, default=None, help="simulate only the first seconds")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html (figures, 3D replay)")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                   help="scenario keys over the file's, e.g. task.lap_period=12 controller.K_F=2; repeatable, and of a "
                        "key given twice the later wins (docs/scenario.md)")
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
    s.add_argument("--controllers", nargs="+", default=list(default_controllers("compare")),
                   help=f"any of {', '.join(CONTROLLERS)} or FILE.py:FUNCTION "
                   f"(default: {' '.join(default_controllers('compare'))})")
    s.add_argument("--seeds", type=int, default=1, help="neural runs, one per seed of D (default 1)")
    s.add_argument("--duration", type=float, default=None, help="simulate only the first seconds")
    s.add_argument("--workers", type=int, default=None, help="processes at once (default: the cores)")
    s.add_argument("--quiet", action="store_true", help="no line per finished run")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE",
                   help="scenario keys over the file's, e.g. task.lap_period=12 controller.K_F=2; repeatable, and of a "
                        "key given twice the later wins (docs/scenario.md)")
    s.add_argument("--trials", type=int, default=1, help="each run repeated N times, each trial from the state the "
                   "last one learned; the table gives trial 1 (cold, the paper's protocol) and trial N")
    s.add_argument("--fresh", action="store_true", help="OUT holds another comparison: clear it and start over")
    s.set_defaults(func=_cmd_compare)


def _cmd_simulate(args) -> int:
    from ..runs.simulate import simulate

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    _check_before_set_up(args)
    print(f"scenario {scenario.name}, controller {args.controller}" + (f", first {args.duration} s" if args.duration else ""))
    if args.trials != 1:
        return _cmd_trials(scenario, args)
    learned = None
    if args.warm_start:
        from ..runs.trials import learned_state_from

        learned = learned_state_from(args.warm_start, scenario, args.controller)
        print(f"  starting from the state {args.warm_start} learned")
    meshcat = _live_meshcat(scenario, args) if args.meshcat else None
    drawers = _figure_drawers() if args.out and not args.no_report else None
    try:
        m = simulate(scenario, controller=args.controller, out_dir=args.out, duration=args.duration,
                     progress=not args.quiet, meshcat=meshcat, learned_state=learned)
        print(summary(m))
        if not args.out:
            print("  nothing saved: give --out DIR for the log, the metrics, the figures and the report")
        elif not args.no_report and not m.get("write_failed"):
            write_run_report(args.out, drawers.start(args.out) if drawers else None)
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
    from ..runs.trials import run_trials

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
        from ..views.studies import draw_study

        draw_study(args.out)
        print(f"  written: {args.out}/trial-1 ... trial-{len(results)}, {args.out}/trials.json, {args.out}/trials.png")
        if not args.no_report:
            write_run_report(args.out)
    last = results[-1]
    if last["status"] != "completed":
        print(f"scorbot-drake: trial {last['trial']} {last['status']} at t = {last['stopped_at']:.3f} s: {last['reason']}",
              file=sys.stderr)
        return 1
    return 0


def _cmd_compare(args) -> int:
    from ..runs.compare import compare, print_progress

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    _check_before_set_up(args)
    print(f"scenario {scenario.name}: {', '.join(args.controllers)}"
          + (f", the networks for {args.seeds} seeds" if args.seeds > 1 and _seeds_networks(args.controllers) else "")
          + (f", first {args.duration} s" if args.duration else "") + f", out {args.out}")
    try:
        result = compare(scenario, args.out, controllers=args.controllers, seeds=args.seeds, duration=args.duration,
                         workers=args.workers, progress=None if args.quiet else print_progress, trials=args.trials,
                         fresh=args.fresh)
    except KeyboardInterrupt:
        print(f"scorbot-drake: comparison interrupted; the table of the finished runs is in {args.out}/compare.md",
              file=sys.stderr)
        return 130
    from ..views.studies import draw_study

    draw_study(args.out)
    print((Path(args.out) / "compare.md").read_text())
    print(f"  wrote {args.out}/compare.json, compare.md, compare.png, runs/")
    if not args.no_report:
        write_run_report(args.out)
    failed = [r["label"] for c in result["controllers"].values() for r in c["runs"] if r["status"] != "completed"]
    if failed:
        print(f"scorbot-drake: runs that did not complete: {', '.join(failed)} (see compare.md)", file=sys.stderr)
    return 0


def _seeds_networks(controllers) -> bool:
    """Whether `--seeds` steps the paper's networks' seed (controller.neural.seed, the registry's
    seed_section) for one of the controllers."""
    return any(getattr(CONTROLLERS.get(name), "seed_section", None) == "neural" for name in controllers)


def _check_before_set_up(args) -> None:
    """What the arguments alone can refuse, before any header or set-up: the run's length and
    whether the output folder can be made and written (nothing is made here)."""
    from ..runs.out_dir import check_out_dir

    if args.duration is not None and not args.duration > 0:
        raise ScenarioError(f"--duration {args.duration:g} is out of range: allowed a number > 0 [s]")
    if args.out:
        check_out_dir(Path(args.out), create=False)


def _live_meshcat(scenario, args):
    """The Meshcat of `simulate --meshcat`, the run paced to real time unless --set gives a pace."""
    from ..station.visualizers import start_meshcat

    if not any(kv.startswith("simulator.target_realtime_rate=") for kv in args.set):
        scenario.simulator.target_realtime_rate = 1.0
    return start_meshcat()


def keep_open(meshcat) -> None:
    from ..views.viewing import keep_open as wait

    print(f"  closed on {wait(meshcat)}")


def _figure_drawers():
    """The processes that draw the run's figures while it runs its loop (views/drawing.py), or None
    where they cannot be started (the figures are then drawn after the loop, here)."""
    from ..views.drawing import FigureDrawers

    try:
        return FigureDrawers()
    except OSError:
        return None


def write_run_report(folder, figures=None) -> bool:
    """The run's report.html (figures, metrics, 3D replay); a failure to draw it is said, and
    noted in the run's metrics.json as `"report": "failed: ..."`, not raised: the log and the
    metrics are written before it."""
    from ..views.report import write_report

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


def summary(m: dict) -> str:
    """The run's figures in a few lines; the paper's beside them only where they describe the run
    (metrics paper_figures_apply: the paper's task run whole), and a figure the run has no
    samples for left out, with why (metrics.json's figures_absent)."""
    offset = m.get("mean_lambda_err_after_ramp", 0.0) < -1.0  # (P-29)'s signature: the weight left to the force loop
    why = ("; ours is larger with the paper's gains: its law leaves the arm's weight along J_h^T to the force loop, "
           "docs/results.md") if offset else ""
    paper_s, paper_l = ("   (paper: " + ", ".join(f"{c} {f['eps_s']}" for c, f in PAPER.items()) + ")",
                        "       (paper: " + ", ".join(f"{c} {f['eps_lambda']}" for c, f in PAPER.items()) + f"{why})"
                        ) if m.get("paper_figures_apply") else ("", "")
    lines = [f"  status      {m['status']} at t = {m['stopped_at']:.3f} s" + (f" ({m['reason']})" if m["reason"] else "")]
    if "eps_s" in m:
        lines += [f"  eps_s       {m['eps_s']:.4f} rad/s{paper_s}", f"  eps_lambda  {m['eps_lambda']:.4f} N{paper_l}"]
    if "max_abs_lambda_err_after_ramp" in m:
        lines.append(f"  max |lambda_err| after the ramp {m['max_abs_lambda_err_after_ramp']:.4f} N, "
                     f"mean {m['mean_lambda_err_after_ramp']:+.4f} N")
    if "mean_T_over_lambda_sliding" in m:
        lines.append(f"  T/lambda sliding {m['mean_T_over_lambda_sliding']:.4f}")
    if "tip_error_rms_after_ramps" in m:
        lines.append(f"  after the ramps: lambda_err RMS {m['rms_lambda_err_after_ramps']:.4f} N, max "
                     f"{m['max_abs_lambda_err_after_ramps']:.4f} N; tip error RMS "
                     f"{1e3 * m['tip_error_rms_after_ramps']:.3f} mm, max {1e3 * m['tip_error_max_after_ramps']:.3f} mm")
    if "touchdown_time" in m:  # a phased task (task/schedule.py): its paper figures are the tracking phase's
        lines.append(f"  touchdown at t = {m['touchdown_time']:.3f} s: peak {m['touchdown_peak_force']:.2f} N against "
                     f"lambda_d {m['touchdown_target_force']:.2f} N there (+{m['touchdown_excess_force']:.2f} N), within "
                     f"10% of the held force after {m['touchdown_settle_time']:.3f} s"
                     + (f"; lift-off: the force gone {m['liftoff_time_to_zero_force']:.2f} s into the release, the "
                        f"tip {1e3 * m['final_tip_height']:.1f} mm above the surface at the end"
                        if "liftoff_time_to_zero_force" in m else ""))
    if "max_W_fro" in m:
        lines.append(f"  max ||W||_F {m['max_W_fro']:.4f}")
    if "wall_time" in m:  # an imported log has none
        lines.append(f"  wall {m['wall_time']:.1f} s, {m['real_time_factor']:.2f}x real time")
    if m.get("paper_figures_note"):
        lines.append(f"  the paper's figures: not shown, {m['paper_figures_note']}")
    absent = sorted(set(m.get("figures_absent", {}).values()))
    if absent:
        lines.append(f"  not measured: {'; '.join(absent)} (metrics.json figures_absent)")
    if m.get("out_dir"):
        lines.append(f"  written: {m['out_dir']}/log.npz, {m['out_dir']}/metrics.json")
    return "\n".join(lines)
