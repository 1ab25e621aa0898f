"""Identification's model (scorbot_drake/ident/model.py, base.py).

Pinned: tau = Y theta equals Drake's inverse dynamics (with the reflected rotor inertia) plus the
plant's joint friction to 1e-9 on random states; the base parameters reproduce Y theta exactly
on other states, their regressor is well conditioned there (no combination left that the torques
cannot tell apart), and a parameter the torques never see (the base's turret inertia about x) is
in none of them.
"""

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces

from scorbot_drake import load_scenario
from scorbot_drake.ident.base import arm_base_parameters, random_states
from scorbot_drake.ident.model import NUM_PARAMETERS, PARAMETER_NAMES, ArmRegressor, prior_parameters
from scorbot_drake.model.world import make_arm_plant


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper")


def test_the_regressor_times_the_parameters_is_drakes_inverse_dynamics_plus_the_friction(scenario):
    plant = make_arm_plant(scenario)
    context = plant.CreateDefaultContext()
    regressor, theta = ArmRegressor(scenario), prior_parameters(scenario)
    f = scenario.joint_friction
    q, v, a = random_states(scenario, 20, seed=3)
    assert theta.shape == (NUM_PARAMETERS,) and len(PARAMETER_NAMES) == NUM_PARAMETERS
    for qk, vk, ak in zip(q, v, a):
        plant.SetPositions(context, qk)
        plant.SetVelocities(context, vk)
        gravity = MultibodyForces(plant)
        plant.CalcForceElementsContribution(context, gravity)
        tau = plant.CalcInverseDynamics(context, ak, gravity)
        tau += np.asarray(f.viscous) * vk + np.asarray(f.coulomb) * np.tanh(vk / f.stribeck_velocity)
        assert np.max(np.abs(regressor.rows(qk, vk, ak) @ theta - tau)) < 1e-9
    assert np.max(np.abs(tau)) > 1.0  # gravity and inertia at work: not a zero test


def test_the_base_parameters_reproduce_the_torques_and_are_well_conditioned(scenario):
    base = arm_base_parameters(scenario)
    W = ArmRegressor(scenario).stack(*random_states(scenario, 100, seed=11))
    theta = prior_parameters(scenario)
    assert 30 <= base.count < NUM_PARAMETERS
    assert np.max(np.abs(W @ theta - base.columns(W) @ base.of(theta))) < 1e-9
    other = prior_parameters(scenario) * np.random.default_rng(5).uniform(0.5, 1.5, NUM_PARAMETERS)
    assert np.max(np.abs(W @ other - base.columns(W) @ base.of(other))) < 1e-9  # any theta, not only the prior
    Wb = base.columns(W)
    assert np.linalg.cond(Wb / np.linalg.norm(Wb, axis=0)) < 100
    ixx1 = PARAMETER_NAMES.index("Ixx1")
    assert np.all(base.P[:, ixx1] == 0)
    texts = base.expressions()
    assert texts[0].startswith("Izz1 + ") and "Ir1" in texts[0]  # the base's axis carries what turns about it
    assert all("Fv" in t or "Fc" in t for t in texts[-10:])  # the friction is identifiable joint by joint
