"""The shape of the code: folders by layer, imports pointing one way, units a reader can hold.

Pinned, on the AST of every module (imports inside functions count too):
- every module of scorbot_drake/ sits in a layer folder, but for __init__.py, __main__.py and the
  command line (cli/);
- a module imports only its own folder and the folders before it in LAYERS, and no import goes
  round a circle, among the package's modules nor among the benchmarks;
- no module over 400 lines, no class over 150, no function over 60.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "scorbot_drake"
LAYERS = ["common", "model", "task", "control", "station", "scenario", "runs", "wire", "ident", "views", "cli"]
"""The folders from the bottom up: each imports only those before it (docs/architecture.md)."""
TOP = {"__init__", "__main__"}


def module_name(path: Path, package_dir: Path = PACKAGE) -> str:
    """'task.paths' for scorbot_drake/task/paths.py, 'task' for scorbot_drake/task/__init__.py."""
    parts = list(path.relative_to(package_dir).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts) or "__init__"


def imports(path: Path, package_dir: Path = PACKAGE, package: str = "scorbot_drake") -> set[str]:
    """The package's modules a file imports, anywhere in it, as dotted names below the package."""
    here = module_name(path, package_dir).split(".")
    base = here if path.name == "__init__.py" else here[:-1]
    if here == ["__init__"]:
        base = []
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[: len(base) - (node.level - 1)]
                target = parent + (node.module.split(".") if node.module else [])
                if node.module:
                    found.add(".".join(target))
                for alias in node.names:  # `from . import x` or `from .folder import module`
                    found.add(".".join(target + [alias.name]))
            elif node.module and node.module.split(".")[0] == package:
                target = node.module.split(".")[1:]
                found.add(".".join(target))
                found.update(".".join(target + [a.name]) for a in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == package and len(parts) > 1:
                    found.add(".".join(parts[1:]))
    modules = {module_name(p, package_dir) for p in package_dir.rglob("*.py")}
    return {m for m in found if m in modules} - {module_name(path, package_dir)}


def layer_of(module: str) -> str:
    return module.split(".")[0]


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    found, state = [], {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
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


def package_files(package_dir: Path = PACKAGE) -> list[Path]:
    return sorted(p for p in package_dir.rglob("*.py") if "__pycache__" not in p.parts)


def upward_edges(package_dir: Path = PACKAGE) -> list[str]:
    """Each import of a later layer's module, as 'importer -> imported'."""
    bad = []
    for path in package_files(package_dir):
        here = module_name(path, package_dir)
        if here in TOP:
            continue
        for dep in imports(path, package_dir):
            if dep in TOP or layer_of(dep) not in LAYERS:
                continue
            if LAYERS.index(layer_of(dep)) > LAYERS.index(layer_of(here)):
                bad.append(f"{here} -> {dep}")
    return bad


def test_every_module_sits_in_a_layer_folder():
    loose = [module_name(p) for p in package_files()
             if module_name(p) not in TOP and layer_of(module_name(p)) not in LAYERS]
    assert loose == []
    assert sorted(p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()) == \
        sorted(LAYERS)


def test_no_import_from_a_later_layer():
    assert upward_edges() == []


def test_no_import_circle_in_the_package():
    graph = {module_name(p): imports(p) for p in package_files()}
    # A folder's __init__ is its face: importing a module below it runs it first, so an edge
    # into a folder's own modules from its __init__ is not a circle with them.
    assert cycles({m: {d for d in deps if not (m in LAYERS and layer_of(d) == m)} for m, deps in graph.items()
                   if m not in TOP}) == []


def test_no_import_circle_among_the_benchmarks():
    files = sorted((ROOT / "benchmarks").glob("*.py"))
    names = {f.stem for f in files}
    graph = {}
    for f in files:
        deps = set()
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps.add(node.module.split(".")[0])
            elif isinstance(node, ast.Import):
                deps.update(a.name.split(".")[0] for a in node.names)
        graph[f.stem] = (deps & names) - {f.stem}
    assert cycles(graph) == []


def test_the_checks_find_an_upward_edge_and_a_circle(tmp_path):
    pkg = tmp_path / "pkg"
    for folder in ("common", "model"):
        (pkg / folder).mkdir(parents=True)
        (pkg / folder / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "common" / "a.py").write_text("def f():\n    from ..model.b import g\n")  # up, inside a function
    (pkg / "model" / "b.py").write_text("from ..common import a\n")
    assert upward_edges(pkg) == ["common.a -> model.b"]
    graph = {module_name(p, pkg): imports(p, pkg) for p in package_files(pkg)}
    assert cycles({m: graph[m] for m in ("common.a", "model.b")}) in (
        [["common.a", "model.b", "common.a"]], [["model.b", "common.a", "model.b"]])


def test_no_module_over_400_lines_no_class_over_150_no_function_over_60():
    too_long = []
    for path in package_files():
        lines = len(path.read_text().splitlines())
        if lines > 400:
            too_long.append(f"{module_name(path)} {lines} lines")
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                limit = 150 if isinstance(node, ast.ClassDef) else 60
                if node.end_lineno - node.lineno + 1 > limit:
                    too_long.append(f"{module_name(path)}:{node.lineno} {node.name} {node.end_lineno - node.lineno + 1}")
    assert too_long == []
