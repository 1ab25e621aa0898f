"""Flags that do what they say, on every command (scorbot_drake/cli/, scenario/schema.py).

Pinned: a repeated `--set` applies every value, on each command that takes it (the first of two
`--set`s, out of range, is refused in one line before any work: had it been dropped, the command
would have gone on); of a key given twice the later wins, with one line saying so. A flag that
would do nothing is refused in one line: `--rate` without `--realtime`, a `--duration` past the
task's end (naming the task's length).
"""

import warnings

import pytest

from scorbot_drake.cli import main, make_parser
from scorbot_drake.scenario.schema import load_scenario, with_overrides

COMMANDS = {
    "simulate": ["simulate", "--duration", "0.01"],
    "compare": ["compare", "--duration", "0.01"],
    "station": ["station", "--duration", "0.01"],
    "control": ["control", "--duration", "0.01"],
    "excite": ["excite", "--out", "{tmp}/excite"],
    "import-lcm": ["import-lcm", "{tmp}/none.lcm", "--out", "{tmp}/imported"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_repeated_set_applies_every_value_on_every_command(command, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path) for a in COMMANDS[command]]
    args = make_parser().parse_args(argv + ["--set", "sensor.seed=3", "--set", "sensor.force_noise_std=0.5", "task.laps=2"])
    assert args.set == ["sensor.seed=3", "sensor.force_noise_std=0.5", "task.laps=2"]
    code = main(argv + ["--set", "sensor.force_noise_std=-1", "--set", "sensor.seed=3"])
    err = capsys.readouterr().err
    assert code == 2 and "sensor.force_noise_std" in err and err.count("\n") == 1, err


def test_identify_takes_every_set_too():
    args = make_parser().parse_args(["identify", "a", "--out", "b", "--set", "hardware.torque_noise_std=0.1",
                                     "--set", "robot.mass_scale=1.1", "--validate", "c", "--validate", "d"])
    assert args.set == ["hardware.torque_noise_std=0.1", "robot.mass_scale=1.1"] and args.validate == ["c", "d"]


def test_of_a_key_given_twice_the_later_wins_with_a_line_saying_so():
    with pytest.warns(UserWarning, match=r"^--set sensor.seed is given twice \('3', then '4'\): the later wins$"):
        s = with_overrides(load_scenario("paper"), ["sensor.seed=3", "sensor.force_noise_std=0.5", "sensor.seed=4"])
    assert s.sensor.seed == 4 and s.sensor.force_noise_std == 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with_overrides(load_scenario("paper"), ["sensor.seed=3", "sensor.force_noise_std=0.5"])


def test_rate_without_realtime_is_refused_in_one_line(capsys):
    assert main(["station", "--rate", "0.5", "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err == "scorbot-drake: error: --rate is the pace of --realtime; lockstep keeps no pace (add --realtime)\n"


@pytest.mark.parametrize("command", ["simulate", "compare", "station", "control"])
def test_a_duration_past_the_tasks_end_is_refused_naming_its_length(command, capsys):
    assert main([command, "--scenario", "hardware", "--duration", "100"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "duration = 100.0 is out of range: allowed a number > 0 up to the task's " \
        "length, 21 s (scenario hardware)" in err, err


def test_the_help_names_every_command():
    import argparse

    import scorbot_drake.cli as cli

    sub = next(a for a in make_parser()._actions if isinstance(a, argparse._SubParsersAction))
    missing = [name for name in sub.choices if f"\n  {name} " not in cli.__doc__]
    assert missing == [], f"scorbot-drake --help's prose leaves out {missing}"


def test_a_station_with_no_controller_waits_as_long_as_its_flag_and_leaves_no_folder(tmp_path, capsys):
    out = tmp_path / "deep" / "station"
    code = main(["station", "--duration", "0.01", "--lcm", "memq://", "--controller-timeout", "0.3", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1 and err.strip() == ("scorbot-drake: station stopped: no controller answered on SCORBOT_COMMAND "
                                         "within 0.3 s (station --controller-timeout); the run never started: nothing "
                                         "recorded"), err
    assert not (tmp_path / "deep").exists()


def test_cheap_checks_come_first_excite_periods_0_and_a_file_that_is_no_lcm_log(tmp_path, capsys, monkeypatch):
    import scorbot_drake.ident.excite as excite

    def design(*args, **kwargs):
        raise AssertionError("the excitation designed (18 s here) before a check that costs nothing")

    monkeypatch.setattr(excite, "design_excitation", design)
    assert main(["excite", "--periods", "0", "--out", str(tmp_path / "excite")]) == 2
    assert capsys.readouterr().err == "scorbot-drake: error: periods = 0 is out of range: allowed an integer >= 1\n"
    (tmp_path / "notes.txt").write_text("not a log\n")
    (tmp_path / "empty.lcm").write_bytes(b"")
    for name, why in (("notes.txt", "it does not begin with an LCM event's sync word"), ("empty.lcm", "the file is empty")):
        assert main(["import-lcm", str(tmp_path / name), "--out", str(tmp_path / "imported")]) == 2
        assert capsys.readouterr().err == (f"scorbot-drake: error: LOGFILE '{tmp_path / name}': not an LCM log ({why}): "
                                           "give a file lcm-logger wrote\n")
    assert not (tmp_path / "excite").exists() and not (tmp_path / "imported").exists()


def test_a_new_surface_over_base_paper_is_refused_naming_the_path_that_put_the_point_there(tmp_path, capsys):
    (tmp_path / "ball.yaml").write_text("base: paper\nsurface: !Sphere {center: [0.4, 0.0, 0.1], radius: 0.08}\n")
    assert main(["simulate", "--scenario", str(tmp_path / "ball.yaml"), "--duration", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is off the sphere's upper half" in err, err
    assert "the path is task.path = !Circle {center: [0.35, 0.0], radius: 0.05}, read as (u, v) in the sphere's own " \
        "coordinates (surface: !Sphere)" in err, err
