"""A seeded fuzz of scenario files: every mutant ends in a normal run or in one clear line that
names what is wrong, never a traceback.

240 mutants of four scenario files (the paper's, the tuned preset, the incline, the ball), each
of one kind: a wrong type, a missing key, an unknown or misspelt key, an out-of-range number, a
non-finite number, a list of the wrong length, broken YAML, a base that loops. Each is loaded and
its reference and gains checked as `simulate` would before running (the reference at 0.1 s);
anything but a ScenarioError (a ValueError) is a failure, and the error is one line that names a
key, the YAML, the base, or the time and point of the task. Every twentieth mutant that loads also
runs 0.05 s through the command line, which must end with exit 0 (completed), 1 (a run that
stops and says why) or 2 (one line naming the key), with no traceback.
"""

import copy
import math
import os
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest
from pydrake.common.yaml import yaml_dump, yaml_load_data

from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.common.resources import scenario_dir
from scorbot_drake.runs.checkpoint import check_loop_stability
from scorbot_drake.scenario.schema import load_scenario
from scorbot_drake.task.validation import validate_reference

SEED = 2026
BASES = ["paper", "tuned", "incline", "ball"]
KINDS = ["wrong_type", "missing_key", "unknown_key", "out_of_range", "non_finite", "list_length", "broken_yaml",
         "base_loop"]
N = 240
NAMES_SOMETHING = re.compile(r"[A-Za-z_]+(\[\d+\])?\.[A-Za-z_]|YAML|base|top level|not found|reference at t|"
                             r"unknown key|out of range|wrong type|cannot be stable|does not exist")


def _paths(tree, prefix=()):
    """Every (path, value) of a nested YAML tree, dicts and lists alike."""
    out = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            if k == "_tag":  # a section's kind (!Sphere): the tag itself is not mutated
                continue
            out.append((prefix + (k,), v))
            out += _paths(v, prefix + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            out.append((prefix + (i,), v))
            out += _paths(v, prefix + (i,))
    return out


def _set(tree, path, value):
    for p in path[:-1]:
        tree = tree[p]
    tree[path[-1]] = value


def _parent(tree, path):
    for p in path[:-1]:
        tree = tree[p]
    return tree


def _full_tree(name: str) -> dict:
    """The scenario file's keys, its base's merged below them (so that the mutants reach every
    section, not only the keys the file sets)."""
    tree = yaml_load_data((scenario_dir() / f"{name}.yaml").read_text()) or {}
    base = tree.pop("base", None)
    if base:
        merged = _full_tree(base)
        for k, v in tree.items():
            if isinstance(v, dict) and isinstance(merged.get(k), dict):
                merged[k].update(v)
            else:
                merged[k] = v
        return merged
    return tree


def mutate(rng: random.Random, kind: str, tree: dict, tmp: Path, i: int) -> Path:
    path = tmp / f"mutant{i:03d}.yaml"
    tree = copy.deepcopy(tree)
    leaves = [(p, v) for p, v in _paths(tree) if not isinstance(v, (dict, list))]
    numbers = [(p, v) for p, v in leaves if isinstance(v, (int, float)) and not isinstance(v, bool)]
    lists = [(p, v) for p, v in _paths(tree) if isinstance(v, list) and v]
    if kind == "wrong_type":
        p, _ = rng.choice(leaves)
        _set(tree, p, rng.choice(["abc", [1, 2], {"a": 1}, True, None, "1e3x"]))
    elif kind == "missing_key":
        p, _ = rng.choice(_paths(tree))
        parent = _parent(tree, p)
        if isinstance(parent, dict):
            del parent[p[-1]]
        else:
            parent.pop(p[-1])
    elif kind == "unknown_key":
        dicts = [(p, v) for p, v in _paths(tree) if isinstance(v, dict)] + [((), tree)]
        p, d = rng.choice(dicts)
        if d and rng.random() < 0.5:
            k = rng.choice(list(d))
            d[str(k) + rng.choice(["x", "_", "s"])] = d.pop(k)  # a typo
        else:
            d["bogus_key"] = 1.0
    elif kind == "out_of_range":
        p, v = rng.choice(numbers)
        _set(tree, p, rng.choice([-1.0, 0, -abs(v) - 1.0, 1e9, -1e9, 1e-12, 4 * (v or 1)]))
    elif kind == "non_finite":
        p, _ = rng.choice(numbers)
        _set(tree, p, rng.choice([math.nan, math.inf, -math.inf]))
    elif kind == "list_length":
        p, v = rng.choice(lists)
        _set(tree, p, v[:-1] if rng.random() < 0.5 else v + [v[-1]])
    if kind == "broken_yaml":
        text = yaml_dump(tree)
        cut = rng.randrange(1, len(text))
        text = rng.choice([text[:cut] + "{", text[:cut] + "\n  - : [", text.replace(":", "", 1),
                           text[:cut] + "\t\"unclosed", "[" + text])
        path.write_text(text)
    elif kind == "base_loop":
        other = tmp / f"mutant{i:03d}_other.yaml"
        if rng.random() < 0.5:
            tree["base"] = str(path)  # itself
        else:
            tree["base"] = str(other)
            other.write_text(yaml_dump({"base": str(path), "name": "other"}))
        path.write_text(yaml_dump(tree))
    else:
        path.write_text(yaml_dump(tree))
    return path


@pytest.fixture(scope="module")
def mutants(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    rng = random.Random(SEED)
    trees = {b: _full_tree(b) for b in BASES}
    return [(KINDS[i % len(KINDS)], mutate(rng, KINDS[i % len(KINDS)], trees[BASES[i % len(BASES)]], tmp, i))
            for i in range(N)]


def _check(path: Path) -> str | None:
    """None if the scenario would run; else its one-line error. Anything else propagates."""
    try:
        s = load_scenario(path)
        validate_reference(s, dt=0.1)
        check_loop_stability(s)
    except ScenarioError as e:
        return str(e)
    return None


def test_every_mutant_runs_or_ends_in_one_line_naming_the_problem(mutants):
    outcomes = {}
    loadable = []
    for kind, path in mutants:
        message = _check(path)  # a traceback here fails the test
        if message is None:
            loadable.append(path)
            outcomes.setdefault(kind, []).append("runs")
            continue
        assert "\n" not in message, f"{path.name} ({kind}): not one line:\n{message}"
        assert NAMES_SOMETHING.search(message), f"{path.name} ({kind}): names nothing: {message}"
        outcomes.setdefault(kind, []).append("refused")
    assert len({path.read_text() for _, path in mutants}) >= 0.6 * N  # mostly different files (176 of 240 here)
    for kind in ("wrong_type", "unknown_key", "non_finite", "broken_yaml", "base_loop"):
        assert outcomes[kind].count("refused") >= 0.8 * len(outcomes[kind]), (kind, outcomes[kind])
    assert 10 <= len(loadable) < len(mutants)  # some mutants are fine (a missing key keeps its default)
    env = dict(os.environ, MPLBACKEND="Agg")
    for path in loadable[::20]:
        r = subprocess.run([sys.executable, "-m", "scorbot_drake.cli", "simulate", "--scenario", str(path),
                            "--duration", "0.05", "--quiet"], env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode in (0, 1, 2), (path.name, r.stderr[-2000:])
        assert "Traceback" not in r.stderr, (path.name, r.stderr[-3000:])
        if r.returncode == 2:
            assert len(r.stderr.strip().splitlines()) == 1, r.stderr
