"""The two programs of a split run: `run_station` (the simulated arm behind the wire, writing a
run folder) and `run_control` (the controller behind the wire). `scorbot-drake station` and
`scorbot-drake control` call them; docs/hardware-interface.md says what they exchange.

The station's run folder is a simulated run's, measured on what went over the wire (wire/log.py):
log.npz holds the wire's samples under the signals' usual names (so the figures and the report
read it as any run) and the simulated arm's own truth under `sim.*` (`sim.t`, `sim.plant_state`,
`sim.lambda`, ...: what no real arm reports); metrics.json the figures of merit of the wire's
samples, the same as `import-lcm` computes from an LCM log of the run, beside `plant` (eps_s and
eps_lambda of the simulated arm's true state) and `link` (the round trip, the late and missing
commands, the deadline misses, the refused commands).
"""

from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path

import numpy as np

from ..common.checks import ScenarioError
from ..control.registry import check_controller_spec, effort_limits
from ..runs.checkpoint import atomic_savez, atomic_write_text
from ..runs.metrics import compute_metrics
from ..runs.out_dir import claimed
from ..runs.provenance import provenance
from ..runs.simulate import run_length, run_meta
from ..runs.stops import StopRequest, stopped_by
from ..scenario.schema import (
    Scenario,
    as_scenario,
    dump_scenario,
)
from .arm_loop import ArmStats, arm_loop
from .controller_loop import controller_loop
from .handshake import Peer, end_message, hello_message, say_end
from .link import Link, to_stderr, without_gc_pauses
from .log import WireSamples, wire_log
from .messages import LinkFailure, utime_of
from .sides import ArmSide, ControllerSide, period_count


def _scenario_and_length(scenario, duration) -> tuple[Scenario, float]:
    scenario = as_scenario(scenario)
    return scenario, run_length(scenario, duration)


def run_station(scenario, out_dir=None, realtime: bool = False, rate: float = 1.0, duration: float | None = None,
                lcm_url: str | None = None, say=None) -> dict:
    """The simulated arm behind the wire for the task (or its first `duration` s), in lockstep or
    in real time at `rate`; returns the metrics, and with out_dir writes the run folder."""
    scenario, t_end = _scenario_and_length(scenario, duration)
    if not (rate > 0 and np.isfinite(rate)):
        raise ScenarioError(f"rate = {rate!r} is out of range: allowed a number > 0 (1: real time)")
    with claimed(out_dir) as out_path:
        return _station(scenario, ArmSide(scenario), period_count(scenario, t_end), out_path, realtime, rate,
                        lcm_url or scenario.hardware.lcm_url, say)


def _station(scenario, arm: ArmSide, n: int, out_path, realtime, rate, url, say) -> dict:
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
                         stop=stop, peer=peer)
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
    """The metrics and the folder; end: (status, reason, the time it stopped, the planned duration)."""
    status, reason, t_stop, duration = end
    log = wire_log(samples, scenario)
    metrics = {"scenario": scenario.name, "controller": "over the wire", "status": status, "stopped_at": t_stop,
               "reason": reason, "duration": duration, "wall_time": wall,
               "real_time_factor": t_stop / wall if wall > 0 else float("nan"),
               "provenance": provenance(scenario, None)}
    if len(samples):
        metrics.update(compute_metrics(log, scenario))
    truth = arm.log()
    if len(truth["t"]):
        plant = compute_metrics(truth, scenario)
        metrics["plant"] = {key: plant[key] for key in ("eps_s", "eps_lambda") if key in plant}
    metrics["link"] = link_figures(stats, realtime, rate, arm.period)
    metrics["paper_figures_apply"] = False
    metrics["paper_figures_note"] = "a split run: measured on the wire's samples (docs/hardware-interface.md)"
    log.update({f"sim.{name}": value for name, value in truth.items() if name in _TRUTH})
    log.update(run_meta(scenario, arm.station, "over the wire"))
    if out_path is not None:
        write_run_folder(out_path, scenario, log, metrics)
    return metrics


_TRUTH = ("t", "plant_state", "lambda", "F_E", "wrench_D_W", "joint_friction", "friction_energy")


def write_run_folder(out_path: Path, scenario, log: dict, metrics: dict) -> None:
    """log.npz, metrics.json and scenario.yaml of a run measured on the wire."""
    atomic_write_text(out_path / "scenario.yaml", dump_scenario(scenario))
    atomic_savez(out_path / "log.npz", **log)
    atomic_write_text(out_path / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    metrics["out_dir"] = str(out_path)


def run_control(scenario, controller="neural", duration: float | None = None, lcm_url: str | None = None,
                station_timeout: float = 1.0, say=None, poll: bool = False) -> int:
    """The controller behind the wire for the task (or its first `duration` s); the samples it
    answered; poll: spin on the socket instead of sleeping on it (Link: for a core of its own).
    Says hello before its first answer, and its end of the run (handshake.py) however it ends, so
    that an arm that listens stops at once, naming why (a controller that fails to build too).
    Raises LinkFailure when the wire cannot be opened, the station goes, stops (naming its cause)
    or runs another task, or another controller is on the wire; KeyboardInterrupt on Ctrl-C or a
    stop signal."""
    scenario, t_end = _scenario_and_length(scenario, duration)
    if not (station_timeout > 0 and np.isfinite(station_timeout)):
        raise ScenarioError(f"station_timeout = {station_timeout!r} is out of range: allowed a number of seconds > 0")
    with Link(lcm_url or scenario.hardware.lcm_url, scenario.hardware.channel_suffix,  # opened first: a wrong
              reads=("status", "force_torque", "command", "hello", "end"), poll=poll) as link:  # URL says so at once
        say = say or to_stderr
        n = period_count(scenario, t_end)
        peer = Peer(link, hello_message(scenario, "controller", n), say, answers=True)
        stop, counts, end, side = StopRequest(), Counter(), ("failed", "error", ""), None
        try:
            if isinstance(controller, str):
                check_controller_spec(controller)
            side = ControllerSide(scenario, controller)
            peer.hello()
            stop.install()
            with without_gc_pauses():
                answered = controller_loop(side, link, n, station_timeout, say, stop=stop, counts=counts, peer=peer)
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
            if counts:  # a summary, on stdout: the lines of each refusal went to say
                print("  " + ", ".join(f"{what} {count}" for what, count in sorted(counts.items()))
                      + " (statuses refused, by reason; sent again: commands answering a status that came again)",
                      flush=True)


__all__ = ["KEPT_UP", "kept_up_line", "link_figures", "run_control", "run_station", "write_run_folder"]
