"""The two programs of a split run: `run_station` (the simulated arm behind the wire, writing a
run folder) and `run_control` (the controller behind the wire). `scorbot-drake station` and
`scorbot-drake control` call them; docs/hardware-interface.md says what they exchange.

The station's run folder is a simulated run's: log.npz holds the simulated arm's truth under the
names `simulate` uses (`t`, `plant_state`, `lambda`, `reference.*`, ...), and what went over the
wire under `measured.*` (wire/log.py: `measured.t`, `measured.q`, `measured.lambda`, ...);
metrics.json the figures of merit of the truth (in lockstep those of `simulate` to rounding),
beside `measured` (the same figures of the wire's samples, what `import-lcm` computes from an
LCM log of the run) and `link` (the round trip, the late and missing commands, the deadline
misses, the refused commands).
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np

from ..common.checks import ScenarioError
from ..control.registry import check_controller_spec, effort_limits
from ..runs.metrics import compute_metrics, measured_figures, station_errors
from ..runs.out_dir import claimed, folders_to_make, remove_if_empty
from ..runs.provenance import provenance
from ..runs.run_folder import as_signals
from ..runs.simulate import run_length, run_meta
from ..runs.stops import StopRequest, stopped_by
from ..scenario.schema import (
    Scenario,
    as_scenario,
)
from .arm_loop import ArmStats, arm_loop
from .controller_loop import controller_loop
from .handshake import Peer, end_message, hello_message, say_end
from .import_lcm import LoggedRun, measured_run
from .link import STARTUP, Link, to_stderr, without_gc_pauses
from .log import WireSamples, wire_log, write_run_folder
from .messages import LinkFailure, NeverStarted, utime_of
from .sides import ArmSide, ControllerSide, period_count


def _scenario_and_length(scenario, duration) -> tuple[Scenario, float]:
    scenario = as_scenario(scenario)
    return scenario, run_length(scenario, duration)


def run_station(scenario, out_dir=None, realtime: bool = False, rate: float = 1.0, duration: float | None = None,
                lcm_url: str | None = None, say=None, controller_timeout: float = STARTUP) -> dict:
    """The simulated arm behind the wire for the task (or its first `duration` s), in lockstep or
    in real time at `rate`; returns the metrics, and with out_dir writes the run folder. A run
    that never started (no controller's first command within controller_timeout s, a mismatch,
    a stop before it) raises NeverStarted and leaves no folder."""
    scenario, t_end = _scenario_and_length(scenario, duration)
    if not (rate > 0 and np.isfinite(rate)):
        raise ScenarioError(f"rate = {rate!r} is out of range: allowed a number > 0 (1: real time)")
    if not (controller_timeout > 0 and np.isfinite(controller_timeout)):
        raise ScenarioError(f"controller_timeout = {controller_timeout!r} is out of range: allowed a number of "
                            "seconds > 0")
    with claimed(out_dir) as out_path:
        return _station(scenario, ArmSide(scenario), period_count(scenario, t_end), out_path, realtime, rate,
                        lcm_url or scenario.hardware.lcm_url, say, controller_timeout)


def _station(scenario, arm: ArmSide, n: int, out_path, realtime, rate, url, say, startup) -> dict:
    samples, stats = WireSamples(), ArmStats()
    stop = StopRequest()
    wall0 = time.perf_counter()
    status, reason, brakes, cause = "completed", "", False, "completed"
    with Link(url, scenario.hardware.channel_suffix, reads=("command", "hello", "end")) as link:
        peer = Peer(link, hello_message(scenario, "arm", n), say or to_stderr)
        stop.install()
        try:
            with without_gc_pauses():
                hw = scenario.hardware
                arm_loop(arm, link, n, samples, stats, effort_limits(arm.station.plant),
                         hw.watchdog if realtime else hw.lockstep_watchdog, realtime=realtime, rate=rate, say=say,
                         stop=stop, peer=peer, startup=startup)
        except LinkFailure as e:  # the drive's safe stop (zero torque, the brakes on) where its code says
            status, reason, brakes, cause = "failed", str(e), e.brakes, e.code
        except (Exception, KeyboardInterrupt) as e:  # Ctrl-C, a signal, a solver's failure: keep what we have
            status, reason = stopped_by(e, stop.requested)
            cause = "interrupted" if status == "interrupted" else "error"
        finally:
            stop.restore()
            say_end(link, end_message("arm", status, cause, reason, utime_of(arm.t)))
    wall = time.perf_counter() - wall0
    t_stop = arm.t
    if not len(samples) and status != "completed":  # no command ever applied: nothing to record
        raise NeverStarted(f"{reason}; the run never started: nothing recorded", cause)
    if brakes:
        reason += f"; the drive stopped with zero torque and the brakes on at t = {t_stop:.3f} s"
        arm.brake()
    return _finish(scenario, arm, samples, stats, (status, reason, t_stop, n * arm.period), wall, realtime, rate,
                   out_path)


KEPT_UP = 0.99
"""A real-time run kept up when at least this share of its samples had their command within one
period, and at most 1 - KEPT_UP of its periods missed their deadline."""


def link_figures(stats: ArmStats, realtime: bool, rate: float, period: float) -> dict:
    """The link's figures (the module's docstring): the round trip [ms] (ArmStats.round_trip says
    what it includes), commands by fate, the share of samples whose command came within one
    period (of wall clock: period / rate in real time; one that never came is not within), the
    arm's own step, the machine's pauses, and whether a real-time run kept up (KEPT_UP; None
    in lockstep, which waits)."""
    rtt = np.asarray(stats.round_trip, float) * 1e3
    step = np.asarray(stats.step, float) * 1e3
    answered = stats.on_time + stats.late
    wall_period = period / rate if realtime else period
    out = {"mode": "realtime" if realtime else "lockstep", "rate": rate if realtime else None,
           "control_period": period, "samples_published": stats.published, "commands_on_time": stats.on_time,
           "commands_late": stats.late, "commands_missing": max(0, stats.published - answered),
           "deadline_misses": stats.deadline_misses, "commands_refused": dict(stats.refused),
           "commands_resent": stats.gate.resent if stats.gate is not None else 0,
           "statuses_resent": stats.statuses_resent,
           "machine_pauses": len(stats.pauses), "machine_paused_ms": 1e3 * float(sum(stats.pauses)),
           "machine_pause_max_ms": 1e3 * float(max(stats.pauses, default=0.0)),
           "clock_slips": len(stats.slips), "clock_slipped_ms": 1e3 * float(sum(stats.slips))}
    if rtt.size:
        within = int(np.sum(rtt <= 1e3 * wall_period)) + 1  # sample 0's command waited for the controller's start
        out.update(round_trip_p50_ms=float(np.percentile(rtt, 50)), round_trip_p99_ms=float(np.percentile(rtt, 99)),
                   round_trip_max_ms=float(rtt.max()), within_one_period=within / max(stats.published, 1))
    if step.size:
        out.update(arm_step_p50_ms=float(np.percentile(step, 50)), arm_step_p99_ms=float(np.percentile(step, 99)),
                   arm_step_max_ms=float(step.max()))
    out["kept_up"] = None if not realtime else bool(out.get("within_one_period", 0.0) >= KEPT_UP and
                                                    stats.deadline_misses <= (1 - KEPT_UP) * max(stats.published, 1))
    return out


def kept_up_line(link: dict) -> str | None:
    """One line saying that a real-time run did not keep up, with its figures, or None."""
    if link.get("kept_up") is not False:
        return None
    return (f"the link did not keep up at x{link['rate']:g}: {100 * link.get('within_one_period', 0.0):.1f}% of "
            f"commands within one period (at least {100 * KEPT_UP:g}% to keep up), {link['deadline_misses']} "
            f"deadline misses of {link['samples_published']} periods, {link['commands_missing']} commands missing, "
            f"{link['machine_pauses']} pauses of the machine ({link['machine_paused_ms']:.0f} ms); its figures "
            "are not those of a run at this pace (docs/hardware-interface.md)")


def _finish(scenario, arm, samples, stats, end, wall, realtime, rate, out_path) -> dict:
    """The metrics and the folder; end: (status, reason, the time it stopped, the planned duration).
    The headline figures are the simulated arm's truth (as `simulate` reports them); `measured`
    the same figures of what went over the wire."""
    status, reason, t_stop, duration = end
    wire = wire_log(samples, scenario)
    metrics = {"scenario": scenario.name, "controller": "over the wire", "status": status, "stopped_at": t_stop,
               "reason": reason, "duration": duration, "wall_time": wall,
               "real_time_factor": t_stop / wall if wall > 0 else float("nan"),
               "provenance": provenance(scenario, None)}
    # the arm's own log, but for the command port's output: the controller is not in this process
    # (what the arm took from the wire is measured.command)
    log = {key: value for key, value in arm.log().items() if not key.startswith(("meta.", "controller."))}
    if len(log["t"]):
        metrics.update(compute_metrics(log, scenario))
    metrics["signals"] = "truth"
    if len(samples):
        metrics["measured"] = measured_figures(*station_errors(as_signals(wire), scenario), "the wire's samples")
    metrics["link"] = link_figures(stats, realtime, rate, arm.period)
    metrics["paper_figures_apply"] = False
    metrics["paper_figures_note"] = ("a split run: the simulated arm's truth; `measured` holds the wire's figures "
                                     "(docs/hardware-interface.md)")
    log.update({key: value for key, value in wire.items() if key.startswith("measured.")})
    log.update(run_meta(scenario, arm.station, "over the wire"))
    if out_path is not None:
        write_run_folder(out_path, scenario, log, metrics)
    return metrics


def run_control(scenario, controller="neural", duration: float | None = None, lcm_url: str | None = None,
                station_timeout: float = 1.0, say=None, poll: bool = False, out_dir=None) -> int:
    """The controller behind the wire for the task (or its first `duration` s); the samples it
    answered; poll: spin on the socket instead of sleeping on it (Link: for a core of its own).
    Says hello before its first answer, and its end of the run (handshake.py) however it ends, so
    that an arm that listens stops at once, naming why (a controller that fails to build too).
    With out_dir, writes the run folder of what it received (`measured.*`, as `import-lcm` does
    of a recording), however the run ends. Raises LinkFailure when the wire cannot be opened,
    the station goes, stops (naming its cause) or runs another task, or another controller is on
    the wire; KeyboardInterrupt on Ctrl-C or a stop signal."""
    scenario, t_end = _scenario_and_length(scenario, duration)
    if not (station_timeout > 0 and np.isfinite(station_timeout)):
        raise ScenarioError(f"station_timeout = {station_timeout!r} is out of range: allowed a number of seconds > 0")
    made = folders_to_make(out_dir) if out_dir is not None else []
    with claimed(out_dir) as out_path, Link(lcm_url or scenario.hardware.lcm_url, scenario.hardware.channel_suffix,
                                            reads=("status", "force_torque", "command", "hello", "end"),
                                            poll=poll) as link:  # opened first: a wrong URL says so at once
        say = say or to_stderr
        n = period_count(scenario, t_end)
        peer = Peer(link, hello_message(scenario, "controller", n), say, answers=True)
        stop, counts, end, side = StopRequest(), Counter(), ("failed", "error", ""), None
        record = LoggedRun(first_event=0) if out_path is not None else None
        try:
            if isinstance(controller, str):
                check_controller_spec(controller)
            side = ControllerSide(scenario, controller)
            peer.hello()
            stop.install()
            with without_gc_pauses():
                answered = controller_loop(side, link, n, station_timeout, say, stop=stop, counts=counts, peer=peer,
                                           record=record)
            end = ("completed", "completed", f"answered {answered} samples")
            return answered
        except KeyboardInterrupt:
            end = ("interrupted", "interrupted", f"interrupted by {stop.requested or 'Ctrl-C'}")
            raise KeyboardInterrupt(end[2]) from None
        except LinkFailure as e:
            end = ("failed", e.code, str(e))
            raise
        except Exception as e:  # the controller's own error: the arm is told why before the traceback
            end = ("failed", "error", " ".join(stopped_by(e, None)[1].split()))
            raise
        finally:
            stop.restore()
            say_end(link, end_message("controller", *end, 0 if side is None else utime_of(side.k * side.period)))
            _control_summary(side, counts)
            if out_path is not None:
                _control_folder(out_path, made, scenario, record, end, side, say)


def _control_summary(side, counts) -> None:
    """On stdout: how close the run came to each check's bound, and the statuses refused."""
    if side is not None and side.guard is not None:
        print("  " + side.guard.closest_line(), flush=True)
    if counts:  # the lines of each refusal went to say
        print("  " + ", ".join(f"{what} {count}" for what, count in sorted(counts.items()))
              + " (statuses refused, by reason; sent again: commands answering a status that came again)", flush=True)


def _control_folder(out_path, made, scenario, record, end, side, say) -> None:
    """`control --out`: the run folder of what the controller received, its figures the wire's."""
    status, _, reason = end
    try:
        log, metrics = measured_run(record, scenario, "control --out", source="control",
                                    status=status, reason="" if status == "completed" else reason)
    except ScenarioError as e:  # too few samples came to make a run of
        remove_if_empty(made)
        say(f"control: nothing recorded in {out_path}: {str(e).split(': ', 1)[-1]}")
        return
    metrics["link"]["mode"] = "control"
    if side is not None and side.guard is not None:
        metrics["checks"] = dict(side.guard.worst, held=side.guard.held)
    write_run_folder(out_path, scenario, log, metrics)


__all__ = ["KEPT_UP", "kept_up_line", "link_figures", "run_control", "run_station"]
