"""The hardware mode: the encoder sampler alone against closed forms, and the sampled closed loop
(inputs held over a control period, the controller's work done once per sample)."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pydrake.systems.analysis import Simulator

from scorbot_drake import load_scenario, simulate
from scorbot_drake.common.checks import ScenarioError
from scorbot_drake.control.registry import make_controller
from scorbot_drake.runs.simulate import prepare
from scorbot_drake.station import sampling as hardware
from scorbot_drake.station.sampling import (
    EncoderSampler,
    HardwareConfig,
    count_sizes,
    quantise,
)


def test_count_sizes_are_the_specs_encoders():
    step = count_sizes(HardwareConfig())
    assert_allclose(step, np.radians(1.0) / np.array([141.89, 113.51, 113.51, 27.90, 27.90]), rtol=1e-14)
    off = count_sizes(HardwareConfig(counts_per_degree=[0.0, 113.51, 0.0, 27.9, 27.9]))
    assert off[0] == 0.0 and off[2] == 0.0
    q = np.array([0.1234567, -1.0, 2.5, 0.3, -0.2])
    qq = quantise(q, off)
    assert qq[0] == q[0] and qq[2] == q[2]
    counts = qq[[1, 3, 4]] / off[[1, 3, 4]]
    assert_allclose(counts, np.round(counts), atol=1e-9)
    assert np.all(np.abs(qq - q) <= off / 2 + 1e-15)


def test_encoder_sampler_holds_counts_and_differences_them():
    T = 0.005
    config = HardwareConfig(control_period=T)
    step = count_sizes(config)
    q0 = np.array([0.0, 0.5, -0.5, 0.2, 0.0])
    enc = EncoderSampler(config, q0, T)
    sim = Simulator(enc)
    ctx = sim.get_mutable_context()
    assert_allclose(enc.get_output_port().Eval(ctx), np.concatenate([quantise(q0, step), np.zeros(5)]))
    q1 = q0 + np.array([0.01, -0.002, 0.0005, 0.03, -0.004])
    enc.get_input_port().FixValue(ctx, np.concatenate([q1, np.zeros(5)]))
    sim.AdvanceTo(0.5 * T)  # the sample at t = 0
    x = enc.get_output_port().Eval(ctx).copy()
    assert_allclose(x[:5], quantise(q1, step), atol=0)
    assert_allclose(x[5:], (quantise(q1, step) - quantise(q0, step)) / T, rtol=1e-12)
    enc.get_input_port().FixValue(ctx, np.concatenate([q1 + 0.1, np.zeros(5)]))
    sim.AdvanceTo(0.99 * T)  # no sample in between: held
    assert_allclose(enc.get_output_port().Eval(ctx), x, atol=0)
    sim.AdvanceTo(1.5 * T)
    assert_allclose(enc.get_output_port().Eval(ctx)[5:], (quantise(q1 + 0.1, step) - quantise(q1, step)) / T, rtol=1e-12)


def test_velocity_low_pass_is_first_order():
    T = 0.001
    config = HardwareConfig(control_period=T, counts_per_degree=[0.0] * 5, velocity_cutoff=30.0)
    enc = EncoderSampler(config, np.zeros(5), T)
    sim = Simulator(enc)
    ctx = sim.get_mutable_context()
    enc.get_input_port().FixValue(ctx, np.concatenate([np.full(5, 1e-3), np.zeros(5)]))
    sim.AdvanceTo(0.5 * T)
    alpha = math.exp(-2 * math.pi * 30.0 * T)
    assert_allclose(enc.get_output_port().Eval(ctx)[5:], (1 - alpha) * 1e-3 / T, rtol=1e-12)


def test_hardware_period_must_be_a_multiple_of_the_plant_step(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("hardware: {control_period: 0.0015}\n")
    with pytest.raises(ScenarioError, match=r"hardware\.control_period"):
        load_scenario(p)


@pytest.mark.parametrize("period", [0.001, 0.005])
def test_sampled_loop_computes_once_per_sample(period):
    """The controller's inputs-only work runs once per control period, its torque reaches the
    plant through the hold, and the encoder reading it gets is whole counts."""
    s = load_scenario("hardware")
    s.hardware.control_period = period
    station, context, simulator = prepare(s, make_controller(s, "neural", profile=True))
    simulator.Initialize()
    station.controller.stats.reset()
    simulator.AdvanceTo(0.5)
    calls = station.controller.stats.calls["signals"]
    assert calls == pytest.approx(0.5 / period, abs=1)
    x = station.controller.GetInputPort("plant_state").Eval(station.controller.GetMyContextFromRoot(context))
    step = count_sizes(s.hardware)
    assert_allclose(x[:5] / step, np.round(x[:5] / step), atol=1e-6)


def test_hardware_loop_at_1kHz_tracks_close_to_the_ideal():
    """At 1 kHz, with encoders, sensor noise and one sample of delay, the paper preset stays
    within 50% of the ideal loop's eps_s over 3 s and its force error does not grow."""
    ideal = simulate("paper", controller="neural", duration=3.0)
    hw = simulate("hardware", controller="neural", duration=3.0)
    assert hw["status"] == "completed", hw["reason"]
    assert hw["eps_s"] < 1.5 * ideal["eps_s"], (hw["eps_s"], ideal["eps_s"])
    assert hw["max_abs_lambda_err_after_ramp"] < 1.2 * ideal["max_abs_lambda_err_after_ramp"]
    assert hw["max_W_fro"] < 2.0


def test_hardware_module_imports_nothing_of_the_builder():
    """hardware.py holds the systems and the pure functions; the builder (diagram.py) wires them,
    so the import points one way (no import inside a function either)."""
    tree = ast.parse(Path(hardware.__file__).read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    imported |= {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    assert not {name for name in imported if name and name.split(".")[-1] in ("diagram", "simulate")}, imported
