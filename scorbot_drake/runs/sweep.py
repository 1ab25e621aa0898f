"""Uncertainty studies: many scenarios drawn around one, each run by the neural and the adaptive
controllers, one table row per run, and a summary.

    sweep(scenario, varies=["table.mu=0.1:0.4", "robot.mass_scale=0.8:1.2"], samples=20, out_dir=DIR)

Each `KEY=LOW:HIGH` names a field of the scenario by its dotted path; sample i draws every key
uniformly in [LOW, HIGH] (seeded: the same `seed` gives the same draws). A number field is set to
the draw, an integer field (a seed) to its rounding, and a list field (e.g. the friction
coefficients `joint_friction.coulomb`) is scaled by it. `robot.mass_scale` scales every link's
mass and inertia of the simulated arm while the controllers keep the nominal model.

Writes DIR/rows.csv (one row per run, appended and synced as each finishes: a sweep that is
interrupted or killed keeps the rows it finished, and run again with the same arguments it does
only the missing ones, each (sample, controller) exactly once; a run whose worker died is not a
row and runs again; a Dask worker that dies has its runs moved to the others),
DIR/summary.json (per controller: completed runs and the distribution of eps_s and eps_lambda;
how often the neural controller has the lower eps_s on the same sample) and DIR/summary.png.

The runs go to the local cores (one process each, `workers` at once), or with `address` to a
Dask distributed scheduler (`tcp://host:8786`): Dask because it is a pip install with no
daemon of its own to run, a `LocalCluster` stands up in a test, and its client hands plain
Python functions to remote workers, which is all a run needs (Ray would do the same with a
heavier runtime).
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import json
import math
import multiprocessing
import os
import typing
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.checks import ScenarioError
from ..control.registry import check_controller_spec, default_controllers
from ..scenario.schema import (
    Scenario,
    dump_scenario,
    former_key,
    load_scenario,
    validate,
)
from .compare import Job, run_job
from .locks import FolderLock
from .out_dir import check_out_dir
from .provenance import claim_folder, fingerprint, provenance

FIGURES = ("eps_s", "eps_lambda", "max_abs_lambda_err_after_ramp", "wall_time")
COLUMNS_END = ("status", "stopped_at", *FIGURES, "reason")
OUTPUTS = ("rows.csv", "summary.json", "summary.png")
"""What a sweep writes in its folder (what --fresh clears)."""
HEAD_TO_HEAD = default_controllers("sweep")[:2]
"""The two controllers set against each other sample by sample, the sweep's own two (the paper's
controller and the model-based one, registry.default_controllers): the first's wins, a scatter."""


@dataclass(frozen=True)
class Vary:
    key: str
    low: float
    high: float


def parse_vary(text: str, scenario: Scenario | None = None) -> Vary:
    """'KEY=LOW:HIGH' -> Vary, the key checked against the scenario's fields."""
    key, sep, rng = text.partition("=")
    low, sep2, high = rng.partition(":")
    try:
        if not (sep and sep2 and key):
            raise ValueError
        v = Vary(key.strip(), float(low), float(high))
    except ValueError:
        raise ScenarioError(f"--vary '{text}': write KEY=LOW:HIGH, e.g. table.mu=0.1:0.4") from None
    if not (math.isfinite(v.low) and math.isfinite(v.high) and v.low <= v.high):
        raise ScenarioError(f"--vary '{text}': LOW and HIGH must be finite numbers with LOW <= HIGH")
    _field(scenario or Scenario(), v.key)  # raises when the key is not a field
    return v


def _field(scenario: Scenario, key: str):
    """(the object holding the field, its name, its current value) of a dotted key."""
    obj = scenario
    parts = key.split(".")
    for i, part in enumerate(parts):
        names = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) else []
        if part not in names:
            where = ".".join(parts[:i]) or "the scenario"
            new = former_key(key, scenario)
            now = f"; the key of earlier versions is now {new}" if new else ""
            raise ScenarioError(f"--vary key '{key}': '{part}' is not a field of {where} (fields: {', '.join(names)}){now}")
        if i == len(parts) - 1:
            value = getattr(obj, part)
            if not isinstance(value, (int, float, list)) or isinstance(value, bool):
                raise ScenarioError(f"--vary key '{key}' is not a number or a list of numbers")
            return obj, part, value
        obj = getattr(obj, part)


def apply(scenario: Scenario, key: str, value: float) -> None:
    """Sets (a number), rounds (an integer) or scales (a list) the field of key."""
    obj, name, current = _field(scenario, key)
    if isinstance(current, list):
        setattr(obj, name, [float(x) * value for x in current])
    elif isinstance(current, int):
        setattr(obj, name, int(round(value)))
    else:
        setattr(obj, name, float(value))


def draw(scenario: Scenario, varies: list[Vary], samples: int, seed: int = 0) -> list[tuple[int, dict, Scenario]]:
    """[(sample, {key: value}, scenario)] for samples 0 .. samples-1, each checked."""
    rng = np.random.default_rng(seed)
    values = rng.uniform([v.low for v in varies], [v.high for v in varies], size=(samples, len(varies)))
    out = []
    for i, row in enumerate(values):
        s = copy.deepcopy(scenario)
        drawn = {}
        for v, x in zip(varies, row):
            apply(s, v.key, float(x))
            drawn[v.key] = float(x)
        s.name = f"{scenario.name}_sample{i}"
        try:
            validate(s)
        except ScenarioError as e:
            raise ScenarioError(f"sample {i} ({drawn}): {e}") from None
        out.append((i, drawn, s))
    return out


def _read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def sweep(
    scenario: Scenario | str,
    varies: list[str | Vary],
    samples: int,
    out_dir,
    controllers=default_controllers("sweep"),
    duration: float | None = None,
    address: str | None = None,
    workers: int | None = None,
    seed: int = 0,
    progress: typing.Callable[[dict], None] | None = None,
    fresh: bool = False,
) -> dict:
    """Runs the sweep (or what of it is missing in out_dir/rows.csv); returns the summary.

    It resumes only its own study: a folder that holds another sweep (another scenario,
    controllers, varied keys and ranges, seed or duration; more samples extend it) is refused
    naming the difference, unless fresh, which clears it first (provenance.claim_folder); every
    row carries the study's fingerprint. One sweep writes a folder at a time (locks.py)."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    varies = _checked_arguments(scenario, varies, samples, controllers, duration)
    out_dir = Path(out_dir)
    check_out_dir(out_dir)
    from ..task.validation import validate_reference

    validate_reference(scenario)  # the base task, once, before any process starts (each run checks its own)
    drawn = draw(scenario, varies, samples, seed)
    with FolderLock(out_dir, "sweep"):
        study = claim_folder(out_dir, {"kind": "sweep", "scenario": scenario.name,
                                       "scenario_fingerprint": fingerprint(scenario), "controllers": list(controllers),
                                       "varies": [[v.key, v.low, v.high] for v in varies], "seed": seed,
                                       "duration": duration}, OUTPUTS, fresh)
        return _sweep(scenario, varies, samples, out_dir, list(controllers), duration, address, workers, drawn,
                      study, progress)


def _sweep(scenario, varies, samples, out_dir, controllers, duration, address, workers, drawn, study, progress):
    """sweep's runs and files, its folder locked and claimed."""
    keys = [v.key for v in varies]
    table = _RowsFile(out_dir / "rows.csv", ["sample", "controller", *keys, *COLUMNS_END, "study"], progress,
                      study["study_fingerprint"])
    jobs = [
        (i, values, Job(f"sample{i}_{c}", c, None, dump_scenario(s), None, duration))
        for i, values, s in drawn
        for c in controllers
        if (i, c) not in table.done
    ]
    table.start(jobs)
    if jobs:
        if address:
            _run_on_dask(address, [job for _, _, job in jobs], table.record)
        else:
            _run_locally([job for _, _, job in jobs], workers, table.record)
    rows = [r for r in table.rows if int(r["sample"]) < samples]  # this call's samples (more rows: an earlier, longer call)
    summary = summarise(rows, keys, controllers, scenario.name, samples)
    summary["provenance"] = dict(provenance(), study_fingerprint=study["study_fingerprint"],
                                 scenario_fingerprint=study["scenario_fingerprint"])
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_summary(rows, controllers, out_dir / "summary.png")
    return summary


def _checked_arguments(scenario: Scenario, varies, samples, controllers, duration) -> list[Vary]:
    """The varies parsed against the scenario, after checking them, samples, controllers, duration."""
    varies = [v if isinstance(v, Vary) else parse_vary(v, scenario) for v in varies]
    if not varies:
        raise ScenarioError("give at least one --vary KEY=LOW:HIGH")
    if not (isinstance(samples, int) and samples >= 1):
        raise ScenarioError(f"samples = {samples!r} is out of range: allowed an integer >= 1")
    for c in controllers:
        check_controller_spec(c)
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise ScenarioError(f"duration = {duration!r} is out of range: allowed a number > 0")
    return varies


class _RowsFile:
    """rows.csv: the finished runs kept from before, and each run's row appended as it ends."""

    def __init__(self, path: Path, columns: list[str], progress=None, study: str = ""):
        self.path, self.columns, self.progress, self.study = path, columns, progress, study
        rows = _read_rows(path)
        if rows and list(rows[0].keys()) != columns:
            raise ScenarioError(f"{path} holds another sweep (columns {list(rows[0].keys())}): give --fresh to start "
                                "over, or another --out")
        rows = [r for r in rows if r.get("study") == study]  # never summarised with another study's
        self.rows, self.done = self._kept(rows)
        self.by_label = {}

    @staticmethod
    def _kept(rows: list[dict]) -> tuple[list[dict], set]:
        """Each finished (sample, controller) once: a row cut short by a kill (its status missing)
        or written twice is dropped, and what is missing runs again."""
        kept, done = [], set()
        for r in rows:
            try:
                key = (int(r["sample"]), r["controller"])
            except (TypeError, ValueError):
                continue
            if r.get("status") in ("completed", "failed") and r.get("reason") is not None and key not in done:
                done.add(key)
                kept.append(r)
        return kept, done

    def start(self, jobs: list[tuple[int, dict, Job]]) -> None:
        """Rewrites the kept rows (atomically) and expects the rows of jobs, (sample, values, job)."""
        tmp = self.path.with_name(self.path.name + ".tmp")
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns)
            writer.writeheader()
            writer.writerows(self.rows)
        os.replace(tmp, self.path)
        self.by_label = {job.label: (i, values, job) for i, values, job in jobs}

    def record(self, m: dict) -> None:
        """Appends a finished run's row, on disk before the next; an interrupted run is no row."""
        i, values, job = self.by_label[m["label"]]
        row = {"sample": i, "controller": job.controller, **values, **{k: m.get(k, "") for k in COLUMNS_END},
               "study": self.study}
        row["reason"] = str(row["reason"]).replace("\n", " ")
        if row["status"] == "interrupted":
            return  # not kept: it runs again next time
        with self.path.open("a", newline="") as f:  # one whole line, on disk before the next
            csv.DictWriter(f, fieldnames=self.columns).writerow(row)
            f.flush()
            os.fsync(f.fileno())
        self.rows.append({k: str(v) for k, v in row.items()})
        if self.progress:
            self.progress(row)


def _lost(job: Job, e: Exception) -> dict:
    """A run whose worker died: not a row (it runs again when the sweep is run again)."""
    return {"label": job.label, "status": "interrupted", "stopped_at": float("nan"),
            "reason": f"its worker was lost: {type(e).__name__}: {e}"}


def _run_locally(jobs: list[Job], workers: int | None, record) -> None:
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_job, job): job for job in jobs}
        for fut in as_completed(futures):
            try:
                m = fut.result()
            except Exception as e:  # a worker process that died takes the pool with it
                m = _lost(futures[fut], e)
            record(m)


def _run_on_dask(address: str, jobs: list[Job], record) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise ScenarioError("--address needs Dask: pip install 'dask[distributed]'") from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as e:
        raise ScenarioError(f"no Dask scheduler at '{address}': {e}") from None
    try:
        # A worker that dies has its runs rescheduled on the others (Dask's allowed-failures);
        # one that fails for good is reported and left for the next call.
        futures = client.map(run_job, jobs, pure=False)
        by_key = {f.key: job for f, job in zip(futures, jobs)}
        for fut in dask_completed(futures):
            try:
                m = fut.result()
            except Exception as e:
                m = _lost(by_key[fut.key], e)
            record(m)
    finally:
        client.close()


def _stats(x: np.ndarray) -> dict:
    return {
        "n": int(x.size),
        "min": float(x.min()),
        "p25": float(np.percentile(x, 25)),
        "median": float(np.median(x)),
        "p75": float(np.percentile(x, 75)),
        "max": float(x.max()),
    }


def summarise(rows: list[dict], keys: list[str], controllers: list[str], name: str, samples: int) -> dict:
    out = {"scenario": name, "samples": samples, "varied": keys, "controllers": {}}
    figures = {}
    for c in controllers:
        mine = [r for r in rows if r["controller"] == c]
        ok = [r for r in mine if r["status"] == "completed"]
        entry = {"runs": len(mine), "completed": len(ok), "failed": len(mine) - len(ok)}
        for key in ("eps_s", "eps_lambda", "max_abs_lambda_err_after_ramp"):
            x = np.array([float(r[key]) for r in ok if r[key] not in ("", "nan")])
            if x.size:
                entry[key] = _stats(x)
        out["controllers"][c] = entry
        figures[c] = {int(r["sample"]): float(r["eps_s"]) for r in ok}
    ours, theirs = HEAD_TO_HEAD
    if ours in figures and theirs in figures:
        both = sorted(set(figures[ours]) & set(figures[theirs]))
        wins = sum(figures[ours][i] < figures[theirs][i] for i in both)
        out[f"{ours}_wins_eps_s"] = {"samples_with_both": len(both), f"{ours}_lower": wins,
                                     "fraction": wins / len(both) if both else float("nan")}
    return out


def plot_summary(rows: list[dict], controllers: list[str], png) -> Path:
    """eps_s and eps_lambda per controller (box plots), and HEAD_TO_HEAD's two per sample."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    a, b, c = fig.subplots(1, 3)
    data = {k: {ctl: [float(r[k]) for r in rows if r["controller"] == ctl and r["status"] == "completed"]
                for ctl in controllers} for k in ("eps_s", "eps_lambda")}
    for ax, key, unit in ((a, "eps_s", "rad/s"), (b, "eps_lambda", "N")):
        present = [ctl for ctl in controllers if data[key][ctl]]
        if present:
            ax.boxplot([data[key][ctl] for ctl in present])
            ax.set_xticks(range(1, len(present) + 1), present)
        ax.set_ylabel(f"{key} [{unit}]")
        ax.set_title(f"{key} over the samples", loc="left", fontsize="medium")
        ax.grid(True, alpha=0.3)
    by = {ctl: {int(r["sample"]): float(r["eps_s"]) for r in rows if r["controller"] == ctl and r["status"] == "completed"}
          for ctl in controllers}
    ours, theirs = HEAD_TO_HEAD
    if ours in by and theirs in by:
        both = sorted(set(by[ours]) & set(by[theirs]))
        x = [by[theirs][i] for i in both]
        y = [by[ours][i] for i in both]
        c.scatter(x, y, s=18)
        if both:
            hi = max(max(x), max(y)) * 1.05
            c.plot([0, hi], [0, hi], "k--", lw=0.8, label="equal")
            c.legend(loc="upper left", fontsize="small")
        c.set_xlabel(f"{theirs} eps_s [rad/s]")
        c.set_ylabel(f"{ours} eps_s [rad/s]")
        c.set_title(f"per sample (below the line: {ours} better)", loc="left", fontsize="medium")
        c.grid(True, alpha=0.3)
    png = Path(png)
    fig.savefig(png, dpi=110)
    return png
