"""Every scenario key with its type, default and meaning, read from the config classes themselves.

`reference_markdown()` writes docs/scenario.md (a test keeps the file equal to it, so it cannot go
stale); `scorbot-drake keys` prints the same. A tagged section (`surface: !Sphere {...}`) lists
each of the package's kinds with its own keys.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
import typing

from .schema import Scenario


def field_docs(cls) -> dict[str, str]:
    """The docstrings written under a dataclass's fields (and its bases'), by field name."""
    docs = {}
    for klass in reversed(cls.__mro__):
        try:
            body = ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body
        except (OSError, TypeError, IndexError, AttributeError):
            continue
        for node, after in zip(body, body[1:]):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and isinstance(after, ast.Expr)
                    and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
                docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def _kinds(union) -> list:
    """The package's own kinds of a tagged section (not those a user's file registered)."""
    return [m for m in typing.get_args(union) if m.__module__.split(".")[0] == "scorbot_drake"]


def _type_name(t) -> str:
    if typing.get_origin(t) is list:
        return f"list of {_type_name(typing.get_args(t)[0])}"
    return getattr(t, "__name__", str(t))


def _fields(cls):
    if dataclasses.is_dataclass(cls):
        return [(f.name, f.type) for f in dataclasses.fields(cls)]
    return [(f.name, f.type) for f in getattr(cls, "__fields__", ())]


def _is_section(t) -> bool:
    return isinstance(t, type) and (dataclasses.is_dataclass(t) or hasattr(t, "__fields__"))


def _rows(cls, prefix: str, default, out: list[str], sections: list) -> None:
    docs = field_docs(cls) if dataclasses.is_dataclass(cls) else {}
    for name, t in _fields(cls):
        key, value = f"{prefix}{name}", getattr(default, name)
        if typing.get_origin(t) is typing.Union:
            kinds = ", ".join(f"`!{m.__name__}`" for m in _kinds(t))
            out.append(f"| `{key}` | one of {kinds} | `!{type(value).__name__}` | {docs.get(name, '')} |")
            sections.append((key, t))
        elif _is_section(t):
            sections.append((key, t, value))
        elif typing.get_origin(t) is list and _is_section(typing.get_args(t)[0]):
            item = typing.get_args(t)[0]
            out.append(f"| `{key}` | list of `{key}[i]` | `[]` | {docs.get(name, '')} |")
            sections.append((f"{key}[i]", item, item()))
        else:
            out.append(f"| `{key}` | {_type_name(t)} | `{value!r}` | {docs.get(name, '')} |")


def _table(cls, key: str, default, heading: str | None = None) -> list[str]:
    doc = " ".join((inspect.getdoc(cls) or "").split())
    out, sections = [f"### `{heading or key}`", "", doc, "", "| key | type | default | meaning |", "|---|---|---|---|"], []
    _rows(cls, f"{key}.", default, out, sections)
    out.append("")
    for section in sections:
        out += _section(*section)
    return out


def _section(key, t, default=None) -> list[str]:
    if typing.get_origin(t) is typing.Union:
        out = []
        for member in _kinds(t):
            out += _table(member, key, member(), heading=f"{key}: !{member.__name__}")
        return out
    return _table(t, key, default)


def reference_markdown() -> str:
    """docs/scenario.md: the keys of a scenario file, section by section."""
    s = Scenario()
    head = ["# Scenario keys", "",
            "Every key a scenario file may set, with its type, default (the paper preset) and meaning, written from",
            "the config classes by `scorbot-drake keys` (scorbot_drake/scenario/keys.py). A key a file leaves out keeps its",
            "default, or the value of the scenario its `base:` names. A tagged section names its kind with a YAML",
            "tag, `surface: !Sphere {center: [0.35, 0.0, 0.08], radius: 0.08}`, and allows only that kind's keys.",
            "`plant` and `simulator` are Drake's own MultibodyPlantConfig and SimulatorConfig.", "",
            "A surface of one's own over `base: paper` sets its own path too: `task.path`'s centre is (u, v) in the",
            "surface's own coordinates (a sphere's: horizontal offsets from its centre), not the table's (x, y), so",
            "`base: paper` with only `surface: !Sphere {...}` keeps the paper's [0.35, 0.0] and is refused, the",
            "refusal naming `task.path`. scenarios/ball.yaml is a worked example: `surface: !Sphere`, `tip: !Ball`,",
            "`task.path: !FigureEight {center: [0.0, 0.0], amplitude: [0.03, 0.02]}`, `task.tool: fixed_pitch`.", "",
            "## Top level", "", "| key | type | default | meaning |", "|---|---|---|---|"]
    sections = []
    _rows(Scenario, "", s, head, sections)
    head.append("")
    head.append("## Sections")
    head.append("")
    for section in sections:
        head += _section(*section)
    return "\n".join(head).rstrip() + "\n"
