"""The paper's comparison (its Section 5): the controllers on the same task, one table.

`compare(scenario, out_dir)` runs the controllers (by default the neural one, for `seeds` draws
of its random input weights D, the adaptive model-based controller (SPEC section 5, dry friction
not modelled) and the hybrid PD baseline; any of registry.CONTROLLERS, those with random
parts once per seed) on the same scenario, with the same gains where they share them, each in
its own process (as many at once as `workers`, by default the machine's cores). It writes

    out_dir/runs/LABEL/log.npz, metrics.json   every run, as `simulate` writes them
    out_dir/compare.json                       per controller: each run's figures, and their
                                               mean, spread, min and max over the seeds
    out_dir/compare.md                         the table, the paper's numbers beside ours

and views/studies.py draws out_dir/compare.png from them (||L s|| and lambda_err over time,
overlaid; the command line draws it after the runs).

A run that fails (the plain PD may, with some gains) is reported with the time and the reason it
stopped; the others still finish. An interrupted comparison (Ctrl-C) writes the table of what it
had, the rest marked interrupted.
"""

from __future__ import annotations

import copy
import json
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..common import plugins
from ..common.checks import ScenarioError
from ..common.paper import PAPER
from ..control.registry import (
    CONTROLLERS,
    check_controller_spec,
    default_controllers,
    short_name,
)
from ..scenario.schema import Scenario, dump_scenario, load_scenario, scenario_from_text
from .locks import FolderLock
from .out_dir import check_out_dir
from .paper_task import paper_figures_note
from .provenance import claim_folder, fingerprint, provenance
from .simulate import run_length

FIGURES = ("eps_s", "eps_lambda", "max_abs_lambda_err_after_ramp", "mean_lambda_err_after_ramp", "wall_time")
"""The per-run figures compare.json keeps and summarises."""

DEFAULT_CONTROLLERS = default_controllers("compare")
OUTPUTS = ("compare.json", "compare.md", "compare.png", "report.html", "runs")
"""What a comparison writes in its folder (what --fresh clears)."""


@dataclass
class Job:
    label: str
    controller: str
    seed: int | None
    scenario_text: str
    out_dir: str
    duration: float | None
    trials: int = 1
    """Trials of the task, each from the last one's learned state (trials.py); 1: one cold run."""
    plugin_files: list = field(default_factory=plugins.modules)
    """(name, file) of the modules that registered components outside the package (common/plugins.py),
    loaded first."""


def run_job(job: Job) -> dict:
    """One simulation, in a worker process: the scenario travels as YAML text."""
    from .simulate import simulate

    try:
        plugins.load_files(job.plugin_files)
        scenario = scenario_from_text(job.scenario_text)
        if job.trials > 1:
            m = _run_trials(job, scenario)
        else:
            m = simulate(scenario, controller=job.controller, out_dir=job.out_dir, duration=job.duration)
    except KeyboardInterrupt:
        m = {"status": "interrupted", "stopped_at": float("nan"), "reason": "interrupted by the user (Ctrl-C)"}
    except Exception as e:  # anything before the simulation proper: keep the others going
        m = {"status": "failed", "stopped_at": 0.0, "reason": f"{type(e).__name__}: {e}"}
    m.update(label=job.label, controller=job.controller, seed=job.seed)
    return m


def _run_trials(job: Job, scenario: Scenario) -> dict:
    """A job of several trials: trial 1's metrics (the cold start, the paper's protocol), each later
    trial's eps_s and eps_lambda as eps_s_trialK, eps_lambda_trialK, and every trial's row."""
    from .trials import run_trials

    results = run_trials(scenario, job.controller, job.trials, out_dir=job.out_dir, duration=job.duration)
    m = dict(results[0])
    m["trials"] = [{key: r.get(key) for key in ("trial", "start", "status", "stopped_at", "reason", "eps_s",
                                                "eps_lambda", "eps_s_after_landing", "eps_lambda_after_landing",
                                                "laps")} for r in results]
    for r in results[1:]:
        if r["status"] == "completed":
            m[f"eps_s_trial{r['trial']}"], m[f"eps_lambda_trial{r['trial']}"] = r["eps_s"], r["eps_lambda"]
    m["out_dir"] = str(Path(job.out_dir) / "trial-1")
    return m


def trial_figures(trials: int) -> tuple[str, ...]:
    """The later trials' figures a comparison of `trials` trials summarises."""
    return tuple(f"{name}_trial{k}" for k in range(2, trials + 1) for name in ("eps_s", "eps_lambda"))


SEEDED_CONTROLLERS = tuple(e.name for e in CONTROLLERS.values() if e.seed_section)
"""The built-in controllers with random parts (the networks' D, two_layer's V(0)), run once per seed."""


def make_jobs(scenario: Scenario, out_dir: Path, controllers, seeds: int, duration, trials: int = 1) -> list[Job]:
    """The runs of a comparison: each controller with random parts once per seed (its section's
    seed, +1, ...: controller.neural.seed for the paper's networks, controller.two_layer.seed),
    the others once."""
    jobs = []
    for name in controllers:
        seed_section = CONTROLLERS[name].seed_section if name in CONTROLLERS else None
        if seed_section:
            for k in range(seeds):
                s = copy.deepcopy(scenario)
                section = getattr(s.controller, seed_section)
                section.seed = getattr(scenario.controller, seed_section).seed + k
                label = f"{name}_seed{section.seed}"
                jobs.append(Job(label, name, section.seed, dump_scenario(s), str(out_dir / "runs" / label), duration,
                                trials))
        else:
            label = name if name in CONTROLLERS else short_name(name)
            jobs.append(Job(label, name, None, dump_scenario(scenario), str(out_dir / "runs" / label), duration,
                            trials))
    return jobs


def _absolute(spec: str) -> str:
    where, _, func = spec.partition(":")
    return f"{Path(where).resolve()}:{func}" if where.endswith(".py") else spec


def summarise(runs: list[dict], extra=()) -> dict:
    """Mean, spread (sample standard deviation), min and max of each figure (FIGURES and extra)
    over the completed runs."""
    done = [r for r in runs if r.get("status") == "completed"]
    out = {"runs": len(runs), "completed": len(done)}
    for key in (*FIGURES, *extra):
        x = np.array([r[key] for r in done if key in r], float)
        x = x[np.isfinite(x)]
        if x.size:
            out[key] = {
                "mean": float(x.mean()),
                "std": float(x.std(ddof=1)) if x.size > 1 else 0.0,
                "min": float(x.min()),
                "max": float(x.max()),
            }
    return out


def _fmt(stat: dict | None, digits: int = 4) -> str:
    if not stat:
        return "-"
    if stat["min"] == stat["max"]:
        return f"{stat['mean']:.{digits}f}"
    return f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f} ({stat['min']:.{digits}f} to {stat['max']:.{digits}f})"


def table_markdown(result: dict) -> str:
    """compare.md: one row per controller, ours beside the paper's."""
    lines = [
        f"# Comparison on scenario `{result['scenario']}` ({result['duration']:g} s simulated)",
        "",
        "eps_s = RMS ||L s|| [rad/s], eps_lambda = RMS lambda_err [N] (SPEC section 7); with several "
        "seeds of a controller's random parts (the networks' D, two_layer's V(0)): mean ± sample std "
        "(min to max).",
        "",
        "| controller | runs | eps_s | paper eps_s | eps_lambda | paper eps_lambda | max abs lambda_err after ramp | "
        "mean lambda_err after ramp | wall [s] | status |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    if result.get("paper_figures_note"):
        lines[2] += f" The paper's figures are not shown: {result['paper_figures_note']}."
    trials = result.get("trials", 1)
    if trials > 1:  # the paper's protocol (trial 1, cold) in the columns above; the last trial's beside
        lines[2] += (f" Trial 1 starts cold, the paper's protocol; trial {trials} from what trial {trials - 1} "
                     "learned (`--trials`), the arm and the task reset.")
        lines[4] = lines[4].replace("| status |", f"| eps_s, trial {trials} | eps_lambda, trial {trials} | status |")
        lines[5] += "---|---|"
    for name, c in result["controllers"].items():
        st = c["summary"]
        paper = (result.get("paper") or {}).get(name, {})
        statuses = [r["status"] if r["status"] == "completed" else f"{r['status']} at t = {r['stopped_at']:.3f} s: {r['reason']}"
                    for r in c["runs"]]
        status = "completed" if all(s == "completed" for s in statuses) else "; ".join(statuses)
        later = (f"{_fmt(st.get(f'eps_s_trial{trials}'))} | {_fmt(st.get(f'eps_lambda_trial{trials}'))} | "
                 if trials > 1 else "")
        lines.append(
            f"| {name} | {st['runs']} | {_fmt(st.get('eps_s'))} | {paper.get('eps_s', '-')} | {_fmt(st.get('eps_lambda'))} | "
            f"{paper.get('eps_lambda', '-')} | {_fmt(st.get('max_abs_lambda_err_after_ramp'), 3)} | "
            f"{_fmt(st.get('mean_lambda_err_after_ramp'), 3)} | {_fmt(st.get('wall_time'), 1)} | {later}{status} |"
        )
    return "\n".join(lines) + "\n"


def compare(
    scenario: Scenario | str,
    out_dir: str | Path,
    controllers=DEFAULT_CONTROLLERS,
    seeds: int = 1,
    duration: float | None = None,
    workers: int | None = None,
    progress=None,
    trials: int = 1,
    fresh: bool = False,
) -> dict:
    """Runs the comparison and writes its files; returns what compare.json holds.

    progress: a callable taking each finished run's metrics, or None. trials: each run repeated,
    each trial from the last one's learned state (trials.py); the table gives trial 1 (cold, the
    paper's protocol) and the last trial. A folder that holds another comparison is refused
    (provenance.claim_folder) unless fresh, which clears it first; one comparison writes a
    folder at a time (locks.py).
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    controllers, workers = _checked_arguments(controllers, seeds, workers)
    if duration is not None:
        run_length(scenario, duration)  # > 0 and within the task, or refused before any run
    from ..task.validation import validate_reference

    validate_reference(scenario)  # refuse a bad task once, before any process starts
    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    if not (isinstance(trials, int) and trials >= 1):
        raise ScenarioError(f"trials = {trials!r} is out of range: allowed an integer >= 1")
    controllers = list(dict.fromkeys(controllers))
    with FolderLock(out_dir, "comparison"):
        study = claim_folder(out_dir, {"kind": "compare", "scenario": scenario.name,
                                       "scenario_fingerprint": fingerprint(scenario), "controllers": controllers,
                                       "seeds": seeds, "duration": duration, "trials": trials}, OUTPUTS, fresh)
        jobs = make_jobs(scenario, out_dir, controllers, seeds, duration, trials)
        results, interrupted = _run_jobs(jobs, workers, progress)
        result = _result(scenario, jobs, results, seeds, duration, trials)
        result["provenance"] = dict(provenance(), study_fingerprint=study["study_fingerprint"],
                                    scenario_fingerprint=study["scenario_fingerprint"])
        _write_files(result, out_dir)
    if interrupted:
        raise KeyboardInterrupt
    return result


def _checked_arguments(controllers, seeds, workers) -> tuple[list[str], int]:
    """The controllers (a FILE.py of one's own made absolute) and workers, each checked."""
    if not controllers:
        raise ScenarioError(f"controllers = []: give one or more of {', '.join(CONTROLLERS)}")
    for c in controllers:
        check_controller_spec(c)
    controllers = [_absolute(c) for c in controllers]  # a FILE.py of one's own, found from any process
    if not (isinstance(seeds, int) and seeds >= 1):
        raise ScenarioError(f"seeds = {seeds!r} is out of range: allowed an integer >= 1")
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise ScenarioError(f"workers = {workers!r} is out of range: allowed an integer >= 1")
    return controllers, workers


def _run_jobs(jobs: list[Job], workers: int, progress) -> tuple[dict[str, dict], bool]:
    """Each job's metrics by label, run in processes, and whether Ctrl-C cut the runs short."""
    results: dict[str, dict] = {}
    interrupted = False
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(run_job, job): job for job in jobs}
        for fut in as_completed(futures):
            job = futures[fut]
            m = _outcome(fut, job)
            results[job.label] = m
            if progress:
                progress(m)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        pool.shutdown(wait=not interrupted, cancel_futures=True)
    for job in jobs:
        results.setdefault(job.label, {"status": "interrupted", "stopped_at": float("nan"),
                                       "reason": "interrupted before it finished", "label": job.label,
                                       "controller": job.controller, "seed": job.seed})
    return results, interrupted


def _outcome(fut, job: Job) -> dict:
    """A finished job's metrics, or a failed run when its worker process died."""
    try:
        return fut.result()
    except Exception as e:  # the worker process died
        return {"status": "failed", "stopped_at": float("nan"), "reason": f"worker: {type(e).__name__}: {e}",
                "label": job.label, "controller": job.controller, "seed": job.seed}


def _result(scenario: Scenario, jobs: list[Job], results: dict[str, dict], seeds: int, duration,
            trials: int = 1) -> dict:
    """What compare.json holds: per controller, its runs' figures and their summary."""
    from ..task.reference import run_duration

    whole = run_duration(scenario) if duration is None else float(duration)
    note = paper_figures_note(scenario, whole)
    result = {
        "scenario": scenario.name,
        "duration": whole,
        "seeds": seeds,
        "trials": trials,
        "paper": PAPER if note is None else None,  # only beside the paper's task run whole (paper_task.py)
        "controllers": {},
    }
    if note:
        result["paper_figures_note"] = note
    for name in dict.fromkeys(j.controller for j in jobs):
        runs = [_compact(results[j.label]) for j in jobs if j.controller == name]
        key = name if name in CONTROLLERS else short_name(name)
        result["controllers"][key] = {"summary": summarise(runs, trial_figures(trials)), "runs": runs}
    return result


def _write_files(result: dict, out_dir: Path) -> None:
    """Writes compare.json and compare.md (views/studies.py draws compare.png from them)."""
    (out_dir / "compare.json").write_text(json.dumps(result, indent=2, allow_nan=True) + "\n")
    (out_dir / "compare.md").write_text(table_markdown(result))


def _compact(m: dict) -> dict:
    keep = ("label", "controller", "seed", "status", "stopped_at", "reason", "out_dir", "real_time_factor", "max_W_fro",
            "mean_T_over_lambda_sliding", "laps", "eps_s_after_landing", "eps_lambda_after_landing", "trials",
            *FIGURES)
    return {k: m[k] for k in m if k in keep or "_trial" in k}


def print_progress(m: dict, stream=sys.stdout) -> None:
    if m["status"] == "completed":
        later = "".join(f"; trial {r['trial']}: {r['eps_s']:.4f}, {r['eps_lambda']:.4f}" if r["status"] == "completed"
                        else f"; trial {r['trial']} {r['status']}" for r in m.get("trials", [])[1:])
        stream.write(f"  {m['label']:18s} eps_s {m['eps_s']:.4f} rad/s, eps_lambda {m['eps_lambda']:.4f} N, "
                     f"wall {m['wall_time']:.1f} s{later}\n")
    else:
        stream.write(f"  {m['label']:18s} {m['status']} at t = {m['stopped_at']:.3f} s: {m['reason']}\n")
    stream.flush()
