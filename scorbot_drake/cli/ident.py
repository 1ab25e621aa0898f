"""excite and identify: the arm's dynamics from its own logs (docs/identification.md)."""

from __future__ import annotations

from ..scenario.schema import load_scenario, with_overrides

_SET_HELP = ("scenario keys over the file's, e.g. robot.plant_urdf=my_arm.urdf hardware.torque_noise_std=0.02; "
             "repeatable, and of a key given twice the later wins (docs/scenario.md)")


def add_ident_commands(sub) -> None:
    """excite and identify."""
    s = sub.add_parser("excite", help="run a designed excitation in free space on the simulated arm")
    s.add_argument("--scenario", default="paper", help="a name in scenarios/ or a YAML path: the arm and its model")
    s.add_argument("--out", required=True, help="output folder: a run folder with excitation.json")
    s.add_argument("--periods", type=int, default=2, help="periods of the excitation (10 s each; default 2)")
    s.add_argument("--duration", type=float, default=None, help="run this many seconds instead")
    s.add_argument("--seed", type=int, default=0, help="the design's random seed (another seed: another motion)")
    s.add_argument("--tries", type=int, default=100, help="random candidates of the design (default 100)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_cmd_excite)
    s = sub.add_parser("identify", help="the arm's parameters from run folders: identified.urdf, identified.yaml")
    s.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders with joint angles and torques")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--validate", nargs="+", action="extend", default=[], metavar="RUN_DIR", help="held-out run folders to check on")
    s.add_argument("--scenario", default=None, help="the model (default: the first run's scenario.yaml)")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_cmd_identify)


def _cmd_excite(args) -> int:
    from ..ident.excite import run_excite

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    print(f"excite: scenario {scenario.name}, designing the excitation (seed {args.seed}, {args.tries} tries)", flush=True)
    m = run_excite(scenario, args.out, periods=args.periods, duration=args.duration, seed=args.seed, tries=args.tries,
                   progress=not args.quiet)
    print(f"  condition number {m['excitation_condition']:.1f} (the task's reference: {m['paper_task_condition']:.1f}); "
          f"tracking RMS error {max(m['tracking_rms_error']):.2e} rad; {m['status']}")
    print(f"  written: {args.out}/log.npz, metrics.json, excitation.json")
    return 0 if m["status"] == "completed" else 1


def _cmd_identify(args) -> int:
    from ..ident.identify import run_identify

    scenario = load_scenario(args.scenario) if args.scenario else None
    m = run_identify(args.runs, args.out, scenario=scenario, validate=args.validate, overrides=args.set)
    print(f"identified {m['base_parameter_count']} base parameters from {m['samples']} samples; the consistent "
          f"estimate by {m['solver']} in {m['solve_time']:.3f} s")
    for run, errors in m["torque_rms_error_percent"].items():
        print(f"  {run}: torque RMS error per joint [% of RMS torque]")
        for model, e in errors.items():
            print(f"    {model:14s} " + " ".join(f"{x:6.2f}" for x in e))
    from ..views.ident_report import write_identify_report

    write_identify_report(args.out)
    print(f"  written: {args.out}/identified.urdf, identified.yaml, metrics.json, report.html")
    return 0


__all__ = ["add_ident_commands"]
