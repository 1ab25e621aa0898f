"""Range checks of configuration values, each naming its key and what is allowed.

Every config dataclass checks its own fields with these (its `check(key)` method), so that an
error reads e.g. `surface.radius = -0.1 is out of range: allowed a finite number > 0`."""

from __future__ import annotations

import dataclasses
import math
import typing
import warnings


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


def learning_gain(value, key, stable_max: float, where: str) -> None:
    """A force-aware learning gain k_lambda: refused below 0, and above stable_max, the largest
    value found stable (on the paper preset; the tuned one's holds less, `where` in docs/), a
    warning."""
    nonneg(value, key)
    if value > stable_max:
        warnings.warn(f"{key} = {value:g} is above {stable_max:g}, the largest found stable on the paper preset "
                      f"(less on the tuned one: {where}): the learning may diverge", UserWarning, stacklevel=3)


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


def built(key: str, config_object, make):
    """make(), its refusal of the arguments (a ValueError) raised again as a ScenarioError named
    by the scenario key and the config's YAML tag: `task.path.radius = -1 is out of range ...
    (!Circle)` when the message starts with a field of the config, else `task.path !Polyline: ...`."""
    try:
        return make()
    except ValueError as e:
        message, tag = str(e), type(config_object).__name__
        field_name = message.split(" ", 1)[0].split("[", 1)[0]
        if field_name in config_object.__dataclass_fields__:
            raise ScenarioError(f"{key}.{message} (!{tag})") from None
        raise ScenarioError(f"{key} !{tag}: {message}") from None


def config(cls):
    """`dataclasses.dataclass`, with each field's type resolved from its annotation, so that a
    config class in a module with `from __future__ import annotations` still gives Drake's YAML
    loader (which reads `dataclasses.fields(cls)[i].type`) real types, not strings; and a field
    it does not have cannot be set (`scenario.task.radius = 0.1` would do nothing)."""
    cls = dataclasses.dataclass(cls)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        f.type = hints[f.name]
    cls.__setattr__ = _set_field
    return cls


def _set_field(self, name, value):
    if name not in self.__dataclass_fields__ and not name.startswith("_"):
        fields = ", ".join(self.__dataclass_fields__) or "none"
        raise AttributeError(f"{type(self).__name__} has no field '{name}' (its fields: {fields})")
    object.__setattr__(self, name, value)


# --- a YAML mapping against a schema, before Drake's loader: errors that name the dotted key ----

_TYPE_NAMES = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}


def _is_schema(t) -> bool:
    """A Python dataclass, or one of Drake's bound config structs (they carry __fields__)."""
    return isinstance(t, type) and (dataclasses.is_dataclass(t) or hasattr(t, "__fields__"))


def _fields(schema) -> dict:
    if dataclasses.is_dataclass(schema):
        return {f.name: f.type for f in dataclasses.fields(schema)}
    return {f.name: f.type for f in schema.__fields__}


def _union_member(value, members, path: str):
    """The member of a Union that a YAML value's !Tag names (none: the first)."""
    names = {m.__name__: m for m in members}
    tag = value.get("_tag") if isinstance(value, dict) else None
    if tag is None:
        return members[0]
    if tag[1:] not in names:
        raise ScenarioError(f"{path}: unknown tag {tag}: allowed {', '.join('!' + n for n in names)}")
    return names[tag[1:]]


def check_yaml(value, t, path: str) -> None:
    """Refuses keys unknown to the schema t and values of the wrong type, naming the dotted key
    and what is allowed (Drake's loader names neither)."""
    def refuse(allowed):
        raise ScenarioError(f"{path} = {value!r} is of the wrong type: allowed {allowed}")

    if typing.get_origin(t) is typing.Union:
        members = [m for m in typing.get_args(t) if m is not type(None)]
        if not isinstance(value, dict):
            refuse(f"a mapping, tagged with one of {', '.join('!' + m.__name__ for m in members)}")
        check_yaml(value, _union_member(value, members, path), path)
    elif _is_schema(t):
        if not isinstance(value, dict):
            refuse(f"a mapping of the keys of {t.__name__}")
        hints = _fields(t)
        for key, v in value.items():
            if str(key).startswith("_"):  # "_tag" of a !Tag, or a private anchor
                continue
            sub = f"{path}.{key}" if path else str(key)
            if key not in hints:
                raise ScenarioError(f"unknown key '{sub}': allowed keys here are {list(hints)}")
            check_yaml(v, hints[key], sub)
    elif typing.get_origin(t) is list:
        if not isinstance(value, list):
            refuse("a list")
        (item,) = typing.get_args(t)
        for i, v in enumerate(value):
            check_yaml(v, item, f"{path}[{i}]")
    elif t is float and (isinstance(value, bool) or not isinstance(value, (int, float))):
        refuse("a number")
    elif t is int and (isinstance(value, bool) or not isinstance(value, int)):
        refuse("an integer")
    elif t in (bool, str) and not isinstance(value, t):
        refuse(_TYPE_NAMES[t])


def tag_as_defaults(data: dict, schema, defaults) -> None:
    """Tags, in place, each untagged mapping of a tagged section with the kind its defaults have
    (a file's `tip: {relaxation_time: 0.1}` over a base whose tip is `!Ball` sets the ball's key,
    as a file sets only what differs), through nested sections too."""
    if not (isinstance(data, dict) and _is_schema(schema)):
        return
    for name, t in _fields(schema).items():
        value, default = data.get(name), getattr(defaults, name, None)
        if typing.get_origin(t) is typing.Union and isinstance(value, dict) and "_tag" not in value:
            value["_tag"] = "!" + type(default).__name__
        elif _is_schema(t) and isinstance(value, dict):
            tag_as_defaults(value, t, default)
