"""station, control and import-lcm: the arm and the controller as two processes over LCM, and an
LCM log of them as a run folder (docs/hardware-interface.md)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..control.registry import CONTROLLERS, default_controllers
from ..scenario.schema import load_scenario, with_overrides
from .runs import summary, write_run_report

_SET_HELP = ("scenario keys over the file's, e.g. hardware.watchdog=0.05; repeatable, and of a key given "
             "twice the later wins (docs/scenario.md)")


def add_split_commands(sub) -> None:
    """station, control, check-driver and import-lcm."""
    s = sub.add_parser("station", help="the simulated arm behind LCM: waits for a controller (`control`)")
    s.add_argument("--scenario", default="hardware", help="a name in scenarios/ or a YAML path (hardware.* set)")
    s.add_argument("--out", default=None, help="output folder for the run (log.npz, metrics.json, report.html)")
    s.add_argument("--lcm", default=None, metavar="URL", help="the LCM URL (default hardware.lcm_url)")
    mode = s.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", action="store_true", help="advance a period only once its command came (default)")
    mode.add_argument("--realtime", action="store_true", help="keep the wall clock and apply the newest command")
    s.add_argument("--rate", type=float, default=None,
                   help="with --realtime only: the pace, 1 = real time (the default), 0.25 = 4x slower")
    s.add_argument("--duration", type=float, default=None, help="only the first seconds of the task")
    s.add_argument("--controller-timeout", type=float, default=60.0,
                   help="how long [s] sample 0 waits for a controller's first command (default 60)")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_cmd_station)
    s = sub.add_parser("control", help="the controller behind LCM: drives a `station` or a real arm's driver")
    s.add_argument("--scenario", default="hardware", help="a name in scenarios/ or a YAML path (hardware.* set)")
    s.add_argument("--controller", default=default_controllers("simulate")[0],
                   help=f"{', '.join(CONTROLLERS)} or FILE.py:FUNCTION for one's own")
    s.add_argument("--lcm", default=None, metavar="URL", help="the LCM URL (default hardware.lcm_url)")
    s.add_argument("--duration", type=float, default=None, help="only the first seconds of the task")
    s.add_argument("--station-timeout", type=float, default=1.0, help="end when no status came for this long [s]")
    s.add_argument("--out", default=None,
                   help="output folder for the run as received (measured.*, metrics.json, report.html)")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html")
    s.add_argument("--poll", action="store_true",
                   help="spin on the socket instead of sleeping on it: answers sooner, takes a core's whole time "
                        "(for a controller with a core of its own, docs/hardware-interface.md)")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_cmd_control)
    s = sub.add_parser("check-driver", help="a communication test of a driver of one's own, holding the arm still")
    s.add_argument("--scenario", default="hardware", help="a name in scenarios/ or a YAML path (hardware.* set)")
    s.add_argument("--lcm", default=None, metavar="URL", help="the LCM URL (default hardware.lcm_url)")
    s.add_argument("--duration", type=float, default=2.0, help="how long [s] to hold the arm and listen")
    s.add_argument("--controller", default=default_controllers("simulate")[0], help="the controller whose step to time")
    s.add_argument("--press", type=float, default=0.0, metavar="F",
                   help="press the tool on the surface with F newtons in the second half, to check the wrench's sign")
    s.add_argument("--press-limit", type=float, default=2.0, help="the largest --press allowed [N] (default 2)")
    s.add_argument("--timeout", type=float, default=10.0, help="how long [s] to wait for the first status")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_cmd_check_driver)
    s = sub.add_parser("import-lcm", help="an LCM log of the wire (lcm-logger's) as a run folder")
    s.add_argument("logfile", help="the LCM log file")
    s.add_argument("--scenario", default="hardware", help="the task the arm ran (a name in scenarios/ or a YAML path)")
    s.add_argument("--out", required=True, help="output folder for the run")
    s.add_argument("--no-report", action="store_true", help="do not write OUT/report.html")
    s.add_argument("--run", type=int, default=1, help="which run of a log that holds more than one (from 1)")
    s.add_argument("--set", nargs="+", action="extend", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    s.set_defaults(func=_cmd_import)


def _cmd_station(args) -> int:
    from ..wire.programs import kept_up_line, run_station

    if args.rate is not None and not args.realtime:
        print("scorbot-drake: error: --rate is the pace of --realtime; lockstep keeps no pace (add --realtime)",
              file=sys.stderr)
        return 2
    args.rate = 1.0 if args.rate is None else args.rate
    scenario = with_overrides(load_scenario(args.scenario), args.set)
    mode = f"real time x{args.rate:g}" if args.realtime else "lockstep"
    url = args.lcm or scenario.hardware.lcm_url
    print(f"station: scenario {scenario.name}, {mode}, on {url}; waiting for a controller", flush=True)
    m = run_station(scenario, args.out, realtime=args.realtime, rate=args.rate, duration=args.duration, lcm_url=url,
                    controller_timeout=args.controller_timeout)
    print(summary(m))
    link = m["link"]
    if "round_trip_p50_ms" in link:
        print(f"  round trip  {link['round_trip_p50_ms']:.3f} / {link['round_trip_p99_ms']:.3f} / "
              f"{link['round_trip_max_ms']:.3f} ms (p50 / p99 / max); commands late {link['commands_late']}, "
              f"missing {link['commands_missing']}, refused {sum(link['commands_refused'].values())}; "
              f"deadline misses {link['deadline_misses']}, pauses of the machine {link['machine_pauses']}")
    if link.get("statuses_resent") or link.get("commands_resent"):
        print(f"  sent again  {link['statuses_resent']} samples whose command had not come, {link['commands_resent']} "
              "commands the arm already had (each taken once)")
    if m["status"] == "completed" and (line := kept_up_line(link)) is not None:
        print(f"scorbot-drake: station: {line}", file=sys.stderr)
    if args.out and not args.no_report:
        write_run_report(args.out)
    if m["status"] != "completed":
        print(f"scorbot-drake: station {m['status']} at t = {m['stopped_at']:.3f} s: {m['reason']}"
              + (f"; the log up to there is in {args.out}" if args.out else ""), file=sys.stderr)
        return 1
    return 0


def _cmd_control(args) -> int:
    from ..wire.programs import run_control

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    url = args.lcm or scenario.hardware.lcm_url
    print(f"control: scenario {scenario.name}, controller {args.controller}, on {url}", flush=True)
    try:
        n = run_control(scenario, args.controller, duration=args.duration, lcm_url=url,
                        station_timeout=args.station_timeout, poll=args.poll, out_dir=args.out)
    except KeyboardInterrupt as e:
        print(f"scorbot-drake: control {e or 'interrupted by the user (Ctrl-C)'}; the arm was told so (the end "
              "message), and its watchdog stops it if it did not hear", file=sys.stderr)
        return 130
    finally:
        if args.out and not args.no_report and (Path(args.out) / "metrics.json").is_file():
            write_run_report(args.out)
    print(f"  answered {n} samples" + (f"; the run as received is in {args.out}" if args.out else ""))
    return 0


def _cmd_check_driver(args) -> int:
    from ..wire.check_driver import run_check_driver

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    url = args.lcm or scenario.hardware.lcm_url
    print(f"check-driver: scenario {scenario.name}, on {url}; holding the arm for {args.duration:g} s", flush=True)
    ok, rows = run_check_driver(scenario, url, args.duration, args.controller, args.press, args.press_limit,
                                args.timeout)
    width = max(len(row[0]) for row in rows)
    for check, value, verdict, fix in rows:
        print(f"  {verdict:4s} {check:{width}s}  {value}" + (f"  ({fix})" if verdict == "FAIL" and fix else ""))
    print("all checks passed" if ok else "scorbot-drake: check-driver: some checks failed (above)",
          file=sys.stdout if ok else sys.stderr)
    return 0 if ok else 1


def _cmd_import(args) -> int:
    from ..wire.import_lcm import holes_line, import_lcm, runs_line, tail_line

    scenario = with_overrides(load_scenario(args.scenario), args.set)
    m = import_lcm(args.logfile, scenario, args.out, run=args.run)
    print(f"imported {m['link']['samples_published']} samples of {args.logfile} into {args.out}")
    for line in (runs_line(m["link"]), holes_line(m["link"]), tail_line(m["link"])):
        if line is not None:
            print(f"scorbot-drake: import-lcm: {line}", file=sys.stderr)
    print(summary(m))
    if not args.no_report:
        write_run_report(args.out)
    return 0


__all__ = ["add_split_commands"]
