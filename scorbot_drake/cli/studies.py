"""report, replay and sweep: views of saved runs, and an uncertainty study."""

from __future__ import annotations

import sys
from pathlib import Path

from ..control.registry import CONTROLLERS, default_controllers
from ..scenario.schema import load_scenario
from .runs import keep_open


def add_study_commands(sub) -> None:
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
    s.add_argument("--vary", nargs="+", action="extend", required=True, metavar="KEY=LOW:HIGH",
                   help="scenario fields to draw uniformly, e.g. table.mu=0.1:0.4 robot.mass_scale=0.8:1.2")
    s.add_argument("--samples", type=int, default=10, help="scenarios to draw (default 10)")
    s.add_argument("--out", default="out/sweep", help="output folder (default out/sweep); a sweep resumes there")
    s.add_argument("--controllers", nargs="+", default=list(default_controllers("sweep")),
                   help=f"any of {', '.join(CONTROLLERS)} or FILE.py:FUNCTION "
                   f"(default: {' '.join(default_controllers('sweep'))})")
    s.add_argument("--duration", type=float, default=None, help="simulate only the first seconds")
    s.add_argument("--address", default=None, help="a Dask scheduler, tcp://host:8786 (default: the local cores)")
    s.add_argument("--workers", type=int, default=None, help="local processes at once (default: the cores)")
    s.add_argument("--seed", type=int, default=0, help="seed of the draws")
    s.add_argument("--quiet", action="store_true", help="no line per finished run")
    s.add_argument("--fresh", action="store_true", help="OUT holds another sweep: clear it and start over")
    s.set_defaults(func=_cmd_sweep)


def _cmd_report(args) -> int:
    from ..views.report import write_report

    try:
        replaced = (Path(args.dir) / "report.html").is_file()
        path = write_report(args.dir, replay=not args.no_replay)
        print(f"  {'replaced' if replaced else 'wrote'} {path}" + (" (without the 3D replay)" if args.no_replay else ""))
    except FileNotFoundError as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    return 0


def _cmd_replay(args) -> int:
    from ..station.visualizers import start_meshcat
    from ..views.viewing import replay_run, run_folder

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


def _cmd_sweep(args) -> int:
    from ..runs.sweep import HEAD_TO_HEAD, sweep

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
    ours = HEAD_TO_HEAD[0]
    if f"{ours}_wins_eps_s" in summary:
        w = summary[f"{ours}_wins_eps_s"]
        print(f"  {ours} has the lower eps_s on {w[f'{ours}_lower']} of {w['samples_with_both']} samples")
    print(f"  wrote {args.out}/rows.csv, summary.json, summary.png")
    return 0
