"""Range checks of configuration values, each naming its key and what is allowed.

Every config dataclass checks its own fields with these (its `check(key)` method), so that an
error reads e.g. `surface.radius = -0.1 is out of range: allowed a finite number > 0`."""

from __future__ import annotations

import dataclasses
import math
import typing


class ScenarioError(ValueError):
    """A scenario that cannot be run, with the key and the allowed range in the message, always
    one line (a YAML parser's several lines are joined)."""

    def __init__(self, message=""):
        super().__init__(" ".join(str(message).split()))


def require(cond: bool, key: str, allowed: str, value) -> None:
    if not cond:
        raise ScenarioError(f"{key} = {value!r} is out of range: allowed {allowed}")


def finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_finite(value, key) -> None:
    require(finite(value), key, "a finite number", value)


def positive(value, key) -> None:
    require(finite(value) and value > 0, key, "a finite number > 0", value)


def nonneg(value, key) -> None:
    require(finite(value) and value >= 0, key, "a finite number >= 0", value)


def between(value, key, lo, hi, unit: str = "") -> None:
    require(finite(value) and lo <= value <= hi, key, f"{lo} to {hi}{' ' + unit if unit else ''}", value)


def one_of(value, key, allowed) -> None:
    require(value in allowed, key, f"one of {tuple(allowed)}", value)


def vector(value, key, n, check=None) -> None:
    require(len(value) == n, key, f"a list of {n} numbers", value)
    for i, v in enumerate(value):
        (check or check_finite)(v, f"{key}[{i}]")


def nonzero_vector(value, key, n: int = 3) -> None:
    vector(value, key, n)
    require(math.hypot(*value) > 1e-9, key, f"a non-zero {n}-vector", value)


def integer(value, key, lo: int, hi: int | None = None) -> None:
    ok = isinstance(value, int) and not isinstance(value, bool) and value >= lo and (hi is None or value <= hi)
    require(ok, key, f"an integer {lo} to {hi}" if hi is not None else f"an integer >= {lo}", value)


def config(cls):
    """`dataclasses.dataclass`, with each field's type resolved from its annotation, so that a
    config class in a module with `from __future__ import annotations` still gives Drake's YAML
    loader (which reads `dataclasses.fields(cls)[i].type`) real types, not strings."""
    cls = dataclasses.dataclass(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        f.type = hints[f.name]
    return cls
