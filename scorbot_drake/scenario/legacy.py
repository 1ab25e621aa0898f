"""Scenario files in the flat form of earlier versions, read into the tagged form with a warning.

Before, `surface:` and `tip:` named their kind by a string (`kind: sphere`, `shape: ball`) beside
every kind's keys, and `task:` held every path's and force profile's keys side by side
(`path: circle`, `radius`, `force_profile: steps`, `force_levels`, ...). Now each is a tagged
config with only its own keys (`surface: !Sphere {center: ..., radius: ...}`, `task.path:
!Circle {center: ..., radius: ...}`, `task.force_profile: !Steps {levels: ..., times: ...}`).
`convert` rewrites a file's mapping from the old form to the new, keeping the values, and
returns a note of what it rewrote, which the loader shows as a warning naming the new form.
"""

from __future__ import annotations

_SURFACE = {"table": ("Table", {}), "plane": ("Plane", {}), "sphere": ("Sphere", {"point": "center"}),
            "cylinder": ("Cylinder", {})}
_TIP = {"pad": "Pad", "ball": "Ball"}
_PATH = {"circle": ("Circle", {"center_xy": "center", "radius": "radius"}),
         "figure_eight": ("FigureEight", {"center_xy": "center", "amplitude": "amplitude"}),
         "oscillation": ("Oscillation", {"center_xy": "center", "direction": "direction", "amplitude": "amplitude"}),
         "polyline": ("Polyline", {"waypoints": "waypoints", "blend_radius": "blend_radius", "speed": "speed"})}
_FORCE = {"ramp_hold": ("RampHold", {"force": "force", "force_ramp_time": "ramp_time"}),
          "steps": ("Steps", {"force_levels": "levels", "force_times": "times", "force_ramp_time": "ramp_time"}),
          "sinusoid": ("Sinusoid", {"force": "mean", "force_amplitude": "amplitude", "force_frequency": "frequency",
                                    "force_ramp_time": "ramp_time"})}
_PATH_KEYS = {"path", "center_xy", "radius", "amplitude", "direction", "waypoints", "blend_radius", "speed"}
_FORCE_KEYS = {"force_profile", "force", "force_ramp_time", "force_levels", "force_times", "force_amplitude",
               "force_frequency"}
FORMER_TASK_KEYS = {k: "a key of task.path" for k in _PATH_KEYS - {"path"}} | {
    k: "a key of task.force_profile" for k in _FORCE_KEYS - {"force_profile"}}
"""The task's flat keys of earlier versions and where they live now."""


def new_key(key: str, scenario) -> str | None:
    """The tagged form's dotted key for a flat key of earlier versions (`task.radius` ->
    `task.path.radius`, `surface.point` of a sphere -> `surface.center`), for the scenario's
    kinds; None if key is not one."""
    section, _, name = key.partition(".")
    if section == "task" and name in _PATH_KEYS - {"path"}:
        renames = _PATH.get(_kind_by_tag(_PATH, _tag_of(scenario.task.path)), (None, {}))[1]
        return f"task.path.{renames[name]}" if name in renames else None
    if section == "task" and name in _FORCE_KEYS - {"force_profile"}:
        renames = _FORCE.get(_kind_by_tag(_FORCE, _tag_of(scenario.task.force_profile)), (None, {}))[1]
        return f"task.force_profile.{renames[name]}" if name in renames else None
    if section == "surface" and name == "point" and _tag_of(scenario.surface) == "Sphere":
        return "surface.center"
    return None


def _tag_of(obj) -> str:
    return type(obj).__name__


def _kind_by_tag(table: dict, tag: str) -> str | None:
    return next((k for k, v in table.items() if (v[0] if isinstance(v, tuple) else v) == tag), None)


def _tagged(tag: str, old: dict, renames: dict, allowed, flat_keys, old_defaults: dict) -> dict:
    """The tagged mapping of a flat one: its keys renamed; the flat form's keys that this kind
    has no use for dropped (the flat form allowed every kind's keys); any other key kept, so that
    the checks refuse it (a typo); then old_defaults, the flat form's defaults that this kind's
    differ from, for the keys the file leaves out (what the file ran with before)."""
    new = {"_tag": "!" + tag}
    for key, value in old.items():
        name = renames.get(key, key)
        if name in allowed or key not in flat_keys:
            new[name] = value
    for key, value in old_defaults.items():
        new.setdefault(renames.get(key, key), value)
    return new


_SURFACE_KEYS = {"kind", "point", "normal", "axis_u", "axis", "radius", "length", "size", "center_uv", "thickness",
                 "hydroelastic_modulus", "resolution_hint", "mu", "hunt_crossley_dissipation", "relaxation_time"}
_SURFACE_DEFAULTS = {"point": [0.35, 0.0, 0.0], "radius": 0.1, "length": 0.4}
"""The flat form's defaults that differ from the tagged kinds' (sphere and cylinder)."""
_TIP_KEYS = {"shape", "radius", "compliant", "hydroelastic_modulus", "resolution_hint", "hunt_crossley_dissipation",
             "relaxation_time"}


def _surface(old: dict, default) -> dict:
    from ..model.surfaces import SURFACES

    kind = old.get("kind") or _kind_by_tag(_SURFACE, _tag_of(default)) or "table"
    if kind not in _SURFACE:
        raise_unknown("surface.kind", kind, _SURFACE)
    tag, renames = _SURFACE[kind]
    cls = next(c for c in SURFACES if c.__name__ == tag)
    fields = set(cls.__dataclass_fields__)
    fill = {k: v for k, v in _SURFACE_DEFAULTS.items() if renames.get(k, k) in fields} if tag != _tag_of(default) else {}
    return _tagged(tag, old, renames, fields, _SURFACE_KEYS, fill)


def _tip(old: dict, default) -> dict:
    from ..model.world import TIPS

    shape = old.get("shape") or default.shape
    if shape not in _TIP:
        raise_unknown("tip.shape", shape, _TIP)
    cls = next(c for c in TIPS if c.__name__ == _TIP[shape])
    return _tagged(cls.__name__, old, {}, set(cls.__dataclass_fields__), _TIP_KEYS, {})


def _part(old: dict, selector: str, table: dict, default, keys: set) -> dict | None:
    """The task's path or force profile from its flat keys (None when the file gives none)."""
    given = {k: v for k, v in old.items() if k in keys}
    if not given:
        return None
    kind = given.get(selector) or _kind_by_tag(table, _tag_of(default))
    if kind not in table:
        raise_unknown(f"task.{selector}", kind, table)
    tag, renames = table[kind]
    new = {"_tag": "!" + tag}
    for key, value in given.items():
        if key in renames:
            new[renames[key]] = value[0] if (tag, key) == ("Oscillation", "amplitude") else value
    if kind != _kind_by_tag(table, _tag_of(default)) and "center" in renames.values() and "center" not in new:
        if hasattr(default, "center"):  # a new kind of path keeps the centre the earlier one had
            new["center"] = list(default.center)
    return new


def raise_unknown(key, value, table):
    from ..common.checks import ScenarioError

    raise ScenarioError(f"{key} = {value!r} is out of range: allowed one of {tuple(table)}")


def convert(data: dict, defaults) -> list[str]:
    """Rewrites data (a scenario file's mapping) from the flat form in place; returns the keys
    rewritten, each with its new form, for the warning."""
    notes = []
    surface = data.get("surface")
    if isinstance(surface, dict) and "_tag" not in surface and (
            "kind" in surface or ("point" in surface and _tag_of(defaults.surface) == "Sphere")):
        data["surface"] = _surface(surface, defaults.surface)
        notes.append(("surface", data["surface"]))
    tip = data.get("tip")
    if isinstance(tip, dict) and "_tag" not in tip and "shape" in tip:
        data["tip"] = _tip(tip, defaults.tip)
        notes.append(("tip", data["tip"]))
    task = data.get("task")
    if isinstance(task, dict) and (isinstance(task.get("path"), str) or isinstance(task.get("force_profile"), str)
                                   or ((_PATH_KEYS | _FORCE_KEYS) - {"path", "force_profile"}) & set(task)):
        path = _part(task, "path", _PATH, defaults.task.path, _PATH_KEYS)
        force = _part(task, "force_profile", _FORCE, defaults.task.force_profile, _FORCE_KEYS)
        for key in _PATH_KEYS | _FORCE_KEYS:
            task.pop(key, None)
        for key, part in (("path", path), ("force_profile", force)):
            if part is not None:
                task[key] = part
                notes.append((f"task.{key}", part))
    return [f"{key}: {_as_yaml(value)}" for key, value in notes]


def _as_yaml(tagged: dict) -> str:
    body = ", ".join(f"{k}: {v}" for k, v in tagged.items() if k != "_tag")
    return f"{tagged.get('_tag', '')} {{{body}}}".strip()
