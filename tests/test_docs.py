"""The documentation that is written from the code stays equal to it.

Pinned: docs/scenario.md is what `scorbot-drake keys` prints (every key of every config class,
tagged kinds included); every key of the shipped scenarios appears in it; the controllers' list
names every registered controller."""

from pathlib import Path

from pydrake.common.yaml import yaml_load_data

from scorbot_drake.cli import main
from scorbot_drake.common.resources import scenario_dir
from scorbot_drake.control.registry import BUILTIN
from scorbot_drake.scenario.keys import reference_markdown

ROOT = Path(__file__).resolve().parent.parent


def test_the_scenario_reference_is_up_to_date():
    assert (ROOT / "docs" / "scenario.md").read_text() == reference_markdown(), (
        "docs/scenario.md is stale: write it anew with `scorbot-drake keys > docs/scenario.md`")


def _keys(tree, prefix=""):
    for k, v in tree.items():
        if k == "_tag":
            continue
        yield f"{prefix}{k}"
        if isinstance(v, dict):
            yield from _keys(v, f"{prefix}{k}.")


def test_every_key_of_the_shipped_scenarios_is_documented():
    text = reference_markdown()
    for path in sorted(scenario_dir().glob("*.yaml")):
        for key in _keys(yaml_load_data(path.read_text()) or {}):
            assert f"`{key}`" in text, f"{path.name}: {key} is not in docs/scenario.md"


def test_the_cli_lists_keys_and_controllers(capsys):
    assert main(["keys"]) == 0
    assert capsys.readouterr().out == reference_markdown()
    assert main(["controllers"]) == 0
    out = capsys.readouterr().out
    for e in BUILTIN:
        assert e.name in out and e.summary in out


def test_readme_stays_short_with_the_two_commands_and_the_quick_start_first():
    """README is the front door: under 250 lines, `make demo` and `make test` first, the quick
    start within its first 30 lines, and every link into docs/ resolves to a file."""
    import re

    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) < 250, len(lines)
    head = "\n".join(lines[:30])
    assert "make demo" in head and "make test" in head and "Quick start" in head
    assert head.index("make demo") < head.index("Quick start")
    for target in re.findall(r"\]\((docs/[^)#]+)", "\n".join(lines)):
        assert (ROOT / target).is_file(), target
