"""What made a result: the versions, the code's commit, the host, the scenario's fingerprint.

Every metrics.json, compare.json and sweep summary carries `provenance(...)`:

    package, drake, numpy, python   the versions that ran it
    commit, dirty                   the package's git commit and whether its checkout had changes
                                    (absent when the package does not run from a git checkout)
    platform                        the host's platform string
    scenario_fingerprint            sha256 of the fully resolved scenario as YAML (its `base` chain
                                    expanded, every --set or --vary override applied): any change
                                    to any key changes it
    controller                      the controller's spec; for FILE.py:FUNCTION also the sha256 of
                                    that file (controller_file_sha256)

so that a figure in a table can be traced to what made it. `fingerprint(scenario)` is the
scenario's alone; a study's fingerprint (`study_fingerprint`) also covers its controllers, varied
keys and duration, and is what a resumed sweep or comparison is matched on.
"""

from __future__ import annotations

import functools
import hashlib
import json
import platform
import subprocess
import sys
from pathlib import Path


def fingerprint(scenario) -> str:
    """sha256 of the resolved scenario's YAML (dump_scenario: every section, tagged)."""
    from ..scenario.schema import dump_scenario

    return hashlib.sha256(dump_scenario(scenario).encode()).hexdigest()


def study_fingerprint(**parts) -> str:
    """sha256 of a study's defining parts (JSON, keys sorted): its scenario's fingerprint, its
    controllers, varied keys, samples, seeds, duration, trials."""
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


@functools.lru_cache(maxsize=1)
def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    def of(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {"package": of("scorbot-drake"), "drake": of("drake"), "numpy": of("numpy"),
            "python": platform.python_version(), "platform": platform.platform()}


@functools.lru_cache(maxsize=1)
def _git() -> dict:
    """The package's commit and dirty flag, when it runs from a git checkout; else {}."""
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=10)
        if commit.returncode != 0:
            return {}
        status = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"commit": commit.stdout.strip(), "dirty": bool(status.stdout.strip())}


def file_sha256(path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def controller_spec(controller) -> dict:
    """The controller as a result names it: its name or FILE.py:FUNCTION (with the file's hash),
    or for a LeafSystem handed in from code its class."""
    if not isinstance(controller, str):
        cls = type(controller)
        source = sys.modules.get(cls.__module__)
        spec = {"controller": f"{cls.__module__}.{cls.__qualname__}"}
        where = getattr(source, "__file__", None)
        if where:
            spec["controller_file_sha256"] = file_sha256(where)
        return spec
    spec = {"controller": controller}
    where = controller.partition(":")[0]
    if where.endswith(".py"):
        spec["controller_file_sha256"] = file_sha256(where)
    return spec


def provenance(scenario=None, controller=None) -> dict:
    """The provenance record (see the module's docstring)."""
    record = dict(_versions())
    record.update(_git())
    if scenario is not None:
        record["scenario_fingerprint"] = fingerprint(scenario)
    if controller is not None:
        record.update(controller_spec(controller))
    return record


STUDY_FILE = "study.json"


def claim_folder(out_dir, study: dict, outputs, fresh: bool = False) -> dict:
    """Makes out_dir the folder of study (a dict of what defines it: scenario fingerprint,
    controllers, ...) and returns the study with its fingerprint. A folder that holds another
    study (its study.json differs, or it holds outputs with no study.json) is refused naming the
    first difference, unless fresh: then its outputs (names in out_dir) are removed first."""
    import shutil

    from ..common.checks import ScenarioError

    out_dir = Path(out_dir)
    study = dict(study, study_fingerprint=study_fingerprint(**study))
    path = out_dir / STUDY_FILE
    present = [name for name in outputs if (out_dir / name).exists()]
    if not fresh and path.is_file():
        old = json.loads(path.read_text())
        for key in sorted(set(study) | set(old)):
            if key != "study_fingerprint" and old.get(key) != study.get(key):
                raise ScenarioError(f"'{out_dir}' holds another study: {key} is {old.get(key)!r} there and "
                                    f"{study.get(key)!r} here; give --fresh to start it over, or another --out")
    elif not fresh and present:
        raise ScenarioError(f"'{out_dir}' holds results ({', '.join(present)}) of a study that did not record what "
                            "it was (an older version): give --fresh to start over, or another --out")
    if fresh:
        for name in present:
            target = out_dir / name
            shutil.rmtree(target) if target.is_dir() else target.unlink()
    path.write_text(json.dumps(study, indent=2, sort_keys=True) + "\n")
    return study
