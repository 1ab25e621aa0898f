"""The shape of the code: imports point one way, and no unit grows past what a reader holds.

Pinned: no import circle among the package's modules nor among the benchmarks (imports inside
functions count too); in scorbot_drake/ no class over 150 lines, no function over 60, and
scenario.py under 300 lines."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _imports(path: Path, package: str | None, siblings: set[str]) -> set[str]:
    """The sibling modules a file imports, anywhere in it (top level or inside functions)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1 and package:
                found.update([node.module.split(".")[0]] if node.module else [a.name for a in node.names])
            elif node.level == 0 and node.module:
                parts = node.module.split(".")
                found.add(parts[1] if package and parts[0] == package and len(parts) > 1 else parts[0])
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                found.add(parts[1] if package and parts[0] == package and len(parts) > 1 else parts[0])
    return (found & siblings) - {path.stem, "__init__"}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    found, state = [], {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for dep in sorted(graph[node]):
            if state.get(dep) == "open":
                found.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep, stack)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    return found


@pytest.mark.parametrize("folder, package", [("scorbot_drake", "scorbot_drake"), ("benchmarks", None)])
def test_no_import_circle(folder, package):
    files = sorted((ROOT / folder).glob("*.py"))
    siblings = {f.stem for f in files}
    graph = {f.stem: _imports(f, package, siblings) for f in files}
    assert _cycles(graph) == []


def test_the_circle_check_finds_a_circle(tmp_path):
    (tmp_path / "a.py").write_text("from . import b\n")
    (tmp_path / "b.py").write_text("def f():\n    from .a import g\n")
    graph = {p.stem: _imports(p, "pkg", {"a", "b"}) for p in tmp_path.glob("*.py")}
    assert _cycles(graph) in ([["a", "b", "a"]], [["b", "a", "b"]])


def test_no_class_over_150_lines_no_function_over_60_and_a_short_scenario():
    too_long = []
    for path in sorted((ROOT / "scorbot_drake").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                limit = 150 if isinstance(node, ast.ClassDef) else 60
                if node.end_lineno - node.lineno + 1 > limit:
                    too_long.append(f"{path.name}:{node.lineno} {node.name} {node.end_lineno - node.lineno + 1}")
    assert too_long == []
    assert len((ROOT / "scorbot_drake" / "scenario.py").read_text().splitlines()) < 300
