"""Where the package's data lives, installed or not: the arm's model and the scenario files.

The repository keeps them at its top level (models/, scenarios/); a wheel carries the same
folders inside the package (scorbot_drake/models, scorbot_drake/scenarios: pyproject.toml maps
them there). `data_root()` is whichever of the two holds them, and Drake's PackageMap names it
`scorbot_drake`, so the URDF is `package://scorbot_drake/models/scorbot.urdf` wherever the
package is installed. The URDF names its mesh by a path relative to itself, so Drake's own tools
(a plain `Parser(plant).AddModels(path)`, `python -m pydrake.visualization.model_visualizer`)
load it with no package map at all.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE = "scorbot_drake"
MODEL_URL = f"package://{PACKAGE}/models/scorbot.urdf"
_HERE = Path(__file__).resolve().parent.parent
"""The package's folder (this module lives in its common/)."""


def data_root() -> Path:
    """The folder that holds models/ and scenarios/: the installed package's own, or the
    repository's (an editable install or a checkout)."""
    if (_HERE / "models" / "scorbot.urdf").is_file():
        return _HERE
    return _HERE.parent


def model_dir() -> Path:
    return data_root() / "models"


def scenario_dir() -> Path:
    return data_root() / "scenarios"


def add_package(package_map) -> None:
    """Names data_root() `scorbot_drake` in a Drake PackageMap (a Parser's package_map())."""
    if not package_map.Contains(PACKAGE):
        package_map.Add(PACKAGE, str(data_root()))


def resolve(path_or_url: str) -> Path:
    """A file path from a package://scorbot_drake/... URL, a path relative to data_root() (as
    scenario files written before the URLs say, e.g. models/scorbot.urdf), or any other path."""
    s = str(path_or_url)
    prefix = f"package://{PACKAGE}/"
    if s.startswith(prefix):
        return data_root() / s[len(prefix):]
    p = Path(s).expanduser()
    if p.is_absolute():
        return p
    inside = data_root() / p
    return inside if inside.exists() else p.resolve()
