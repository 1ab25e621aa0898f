"""JointFriction alone: fixed plant state and time in, closed-form torques out (SPEC section 1)."""

import numpy as np
from numpy.testing import assert_allclose

from scorbot_drake.station.friction import (
    DisturbanceConfig,
    DisturbanceTerm,
    JointFriction,
    JointFrictionConfig,
)

B = np.array([0.6, 0.8, 0.6, 0.15, 0.1])
FC = np.array([0.4, 0.6, 0.4, 0.12, 0.08])


def eval_ports(system, qdot, t=0.0):
    ctx = system.CreateDefaultContext()
    ctx.SetTime(t)
    system.GetInputPort("plant_state").FixValue(ctx, np.concatenate([np.ones(5), qdot]))
    return system.GetOutputPort("generalized_force").Eval(ctx), system.GetOutputPort("friction").Eval(ctx)


def test_viscous_plus_smooth_coulomb():
    qdot = np.array([0.3, -0.02, 0.005, -1.0, 0.0])
    gf, tau_f = eval_ports(JointFriction(JointFrictionConfig()), qdot)
    expected = B * qdot + FC * np.tanh(qdot / 0.01)
    assert_allclose(tau_f, expected, rtol=1e-14)
    assert_allclose(gf, -expected, rtol=1e-14)
    # Friction opposes motion, and at rest it is zero.
    assert np.all(gf[:4] * qdot[:4] < 0) and gf[4] == 0.0


def test_coulomb_saturates_and_is_linear_near_zero():
    _, fast = eval_ports(JointFriction(JointFrictionConfig(viscous=[0.0] * 5)), np.full(5, 1.0))
    assert_allclose(fast, FC, rtol=1e-12)
    _, slow = eval_ports(JointFriction(JointFrictionConfig(viscous=[0.0] * 5)), np.full(5, 1e-5))
    assert_allclose(slow, FC * 1e-5 / 0.01, rtol=1e-6)


def test_disturbance_sum_of_sinusoids():
    dist = DisturbanceConfig(
        sinusoids=[DisturbanceTerm(joint=1, amplitude=0.5, frequency=2.0, phase=0.3), DisturbanceTerm(joint=1, amplitude=0.2, frequency=5.0),
                   DisturbanceTerm(joint=3, amplitude=0.1, frequency=1.0)]
    )
    t = 0.37
    gf, _ = eval_ports(JointFriction(JointFrictionConfig(), dist), np.zeros(5), t)
    expected = np.zeros(5)
    expected[1] = 0.5 * np.sin(2 * np.pi * 2 * t + 0.3) + 0.2 * np.sin(2 * np.pi * 5 * t)
    expected[3] = 0.1 * np.sin(2 * np.pi * t)
    assert_allclose(gf, expected, atol=1e-15)


def test_no_time_dependence_without_disturbance():
    system = JointFriction(JointFrictionConfig())
    a, _ = eval_ports(system, np.full(5, 0.1), t=0.0)
    b, _ = eval_ports(system, np.full(5, 0.1), t=3.3)
    assert_allclose(a, b)
    # Feedthrough only from the state input.
    assert system.HasDirectFeedthrough(0, 0)


def test_dissipated_energy_state():
    """E_f_dot = tau_f . qdot, closed form, and the output reads the state back."""
    system = JointFriction(JointFrictionConfig())
    ctx = system.CreateDefaultContext()
    qdot = np.array([0.3, -0.02, 0.005, -1.0, 0.0])
    system.GetInputPort("plant_state").FixValue(ctx, np.concatenate([np.ones(5), qdot]))
    assert ctx.num_continuous_states() == 1
    tau_f = B * qdot + FC * np.tanh(qdot / 0.01)
    E_f_dot = system.EvalTimeDerivatives(ctx).CopyToVector()
    assert_allclose(E_f_dot, [tau_f @ qdot], rtol=1e-14)
    assert E_f_dot[0] > 0
    ctx.SetContinuousState([2.5])
    assert_allclose(system.GetOutputPort("friction_energy").Eval(ctx), [2.5])
