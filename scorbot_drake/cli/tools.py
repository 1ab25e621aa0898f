"""plot, reference, press, slide, controllers and keys: the figures of a run, the task, the
contact checks and the package's lists."""

from __future__ import annotations

import sys

from ..control.registry import CONTROLLERS
from ..scenario.schema import load_scenario


def add_tool_commands(sub) -> None:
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
    s.add_argument("--start", action="store_true",
                   help="print the task's first pose (where a real arm must stand at sample 0, docs/hardware-interface.md)")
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


def _cmd_plot(args) -> int:
    from ..views.plots import plot_run

    try:
        paths = plot_run(args.run_dir, out_dir=args.out, joint=args.joint)
    except (FileNotFoundError, ValueError) as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2
    for p in paths:
        print(f"  wrote {p}")
    return 0


def _cmd_reference(args) -> int:
    from ..task.validation import validate_reference, write_reference
    from ..views.plots import plot_reference

    scenario = load_scenario(args.scenario)
    if not args.out and not args.plot and not args.start:
        print("scorbot-drake: error: give --start, --out FILE.npz and/or --plot FILE.png", file=sys.stderr)
        return 2
    if args.start:
        import math

        from ..common.arm import JOINT_NAMES
        from ..task.reference import initial_state

        q0 = initial_state(scenario)[0]
        print(f"the task's first pose, at rest (scenario {scenario.name}; within checks.start_tolerance = "
              f"{scenario.checks.start_tolerance:g} rad at sample 0):")
        for name, q in zip(JOINT_NAMES, q0):
            print(f"  {name:12s} {q: .6f} rad  ({math.degrees(q): .3f} deg)")
    if args.out:
        path = write_reference(scenario, args.out)
        print(f"  wrote {path} (t, q_d, qdot_d, qddot_d, theta1d, theta1d_dot, theta1d_ddot, lambda_d at "
              f"{scenario.plant.time_step * 1e3:g} ms)")
    if args.plot:
        data = args.out if args.out else validate_reference(scenario)
        print(f"  wrote {plot_reference(data, args.plot, scenario)}")
    return 0


def _cmd_press(args) -> int:
    from ..station.statics import press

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
    from ..station.contact_rig import slide

    scenario = load_scenario(args.scenario)
    print(f"scenario {scenario.name}: tip pad on the contact rig, {args.force} N, mu = {scenario.table.mu}")
    for v in args.speeds:
        r = slide(scenario, normal_force=args.force, speed=v)
        print(f"  v = {r.speed:.3f} m/s: T/N = {r.ratio:.4f}, N = {r.normal_force_mean:.4f} N "
              f"(min {r.normal_force_min:.4f}), {r.us_per_step:.0f} us/step")
    return 0


def _cmd_controllers(args) -> int:
    width = max(len(name) for name in CONTROLLERS)
    for e in CONTROLLERS.values():
        section = f" (controller.{e.section})" if e.section else ""
        print(f"  {e.name:<{width}}  {e.summary}{section}")
    print(f"  {'FILE.py:FUNCTION':<{width}}  one's own: FUNCTION(scenario, kinematics) returns the LeafSystem")
    return 0


def _cmd_keys(args) -> int:
    from ..scenario.keys import reference_markdown

    print(reference_markdown(), end="")
    return 0
