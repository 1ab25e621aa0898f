"""The command line: `scorbot-drake COMMAND --scenario NAME_OR_FILE ...`.

Commands:
  press   the arm held by a constant (statics) torque presses on the table; prints the
          measured force beside the commanded one.
  slide   the tip on the contact rig, pressed at 10 N and slid; prints T/N beside mu.
"""

from __future__ import annotations

import argparse
import sys

from .scenario import ScenarioError, load_scenario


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


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="scorbot-drake", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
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
    return p


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    try:
        return args.func(args)
    except ScenarioError as e:
        print(f"scorbot-drake: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
