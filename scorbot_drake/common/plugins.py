"""Components of one's own (a surface, path, force profile or controller defined outside the
package and registered at run time), and where they are defined.

`compare` and `sweep` run each job in a fresh process: there the package is imported anew, and
what a user's module registered is not. Each registration remembers the module that defines it
(its name and file), the jobs carry the list, and the worker imports those modules
(`load_modules`) before it reads its scenario, so that their registrations run there too: by
name where that finds the same file (a module of an installed package, relative imports and all),
else from the file. A run records the list too, so that its report can be drawn later. What is
defined where no file holds it (a REPL, a notebook, `python -c`) cannot be carried: it runs in
`simulate`, and a worker reports it as unknown.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import sys
from pathlib import Path

_MODULES: dict[str, str] = {}
"""file -> module name, of the modules that registered something."""


def remember(obj) -> None:
    """Notes the module that defines obj (a class or function) unless it is the package's own or
    has no file."""
    module = sys.modules.get(getattr(obj, "__module__", ""), None)
    if module is None or module.__name__.split(".")[0] == "scorbot_drake":
        return
    try:
        path = Path(inspect.getfile(obj)).resolve()
    except TypeError:
        return
    if path.is_file():
        _MODULES[str(path)] = module.__name__


def files() -> list[str]:
    """The modules' files (with their names, `modules()`) that a worker process needs."""
    return list(_MODULES)


def modules() -> list[tuple[str, str]]:
    """(module name, file) of each module that registered something."""
    return [(name, path) for path, name in _MODULES.items()]


def _same_file(module, path: Path) -> bool:
    return bool(getattr(module, "__file__", None)) and Path(module.__file__).resolve() == path


def load_file(path, name: str | None = None):
    """The module at path: already imported, imported by name if that finds this very file, or
    run from the file; returns it."""
    path = Path(path).resolve()
    for module in list(sys.modules.values()):
        if _same_file(module, path):
            return module
    if name and name != "__main__":
        try:
            module = importlib.import_module(name)
            if _same_file(module, path):
                return module
        except ImportError:
            pass
    name = f"_scorbot_plugin_{path.stem}_{abs(hash(str(path))) % 10**8}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]  # a module that failed is not kept as if it had loaded
        raise
    return module


def load_files(entries) -> None:
    """Loads each module (a worker's first step), so that what it registers is known here too;
    entries are files, or (name, file) pairs."""
    for entry in entries or ():
        name, path = entry if isinstance(entry, (tuple, list)) else (None, entry)
        load_file(path, name)
