"""Components of one's own (a surface, path, force profile or controller defined outside the
package and registered at run time), and the files that define them.

`compare` and `sweep` run each job in a fresh process: there the package is imported anew, and
what a user's file registered is not. Each registration remembers the file of its definition,
the jobs carry the list, and the worker loads those files (`load_files`) before it reads its
scenario, so that their registrations run there too.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
from pathlib import Path

_FILES: dict[str, None] = {}


def remember(obj) -> None:
    """Notes the file that defines obj (a class or function) unless it is the package's own."""
    module = sys.modules.get(getattr(obj, "__module__", ""), None)
    if module is None or module.__name__.split(".")[0] == "scorbot_drake":
        return
    try:
        path = inspect.getfile(obj)
    except TypeError:  # defined interactively: no file to load elsewhere
        return
    _FILES[str(Path(path).resolve())] = None


def files() -> list[str]:
    """The files whose registrations a worker process needs."""
    return list(_FILES)


def load_file(path):
    """Imports the Python file at path as a module (once per file) and returns it."""
    path = Path(path).resolve()
    for module in list(sys.modules.values()):
        if getattr(module, "__file__", None) and Path(module.__file__).resolve() == path:
            return module
    name = f"_scorbot_plugin_{path.stem}_{abs(hash(str(path))) % 10**8}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def load_files(paths) -> None:
    """Loads each file (a worker's first step), so that what it registers is known here too."""
    for path in paths or ():
        load_file(path)
