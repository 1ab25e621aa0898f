"""The arm's dynamics linear in its parameters, for identification: tau = Y(q, qdot, qddot) theta.

theta (65), in this order (`PARAMETER_NAMES`):
- 5 links x 10, as the adaptive compensator's (control/adaptive.py): turret, upper_arm,
  forearm, wrist_pitch_link and the roll group (the flange with the tool welded to it), each
  [m, m cx, m cy, m cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in the link's frame about its origin;
- Ir (5): each joint's reflected rotor inertia, gear_ratio^2 rotor_inertia [kg m^2];
- Fv (5): the viscous friction [N m s/rad], Fc (5): the Coulomb friction [N m], the plant's own
  law tau_f = Fv qdot + Fc tanh(qdot / v_s) (station/friction.py), v_s known.

The link columns are the compiled Newton-Euler regressor's (control/regressor.py) with the
reference motion the measured one (qr = q), which is the inverse dynamics M qddot + C qdot + G;
the others are diag(qddot), diag(qdot) and diag(tanh(qdot / v_s)).
"""

from __future__ import annotations

import numpy as np

from ..common.arm import JOINT_NAMES, NUM_JOINTS
from ..control.regressor import ChainRegressor
from ..model.inertial import (
    LINK_BODIES,
    LINK_PARAMETERS,
    NUM_LINK_PARAMETERS,
    link_parameters,
    reflected_inertia,
)
from ..model.world import make_arm_plant

LINK_NUMBER = {name: i + 1 for i, name in enumerate(LINK_BODIES)}
PARAMETER_NAMES = tuple(
    [f"{p}{i + 1}" for i in range(len(LINK_BODIES)) for p in LINK_PARAMETERS]
    + [f"{kind}{j + 1}" for kind in ("Ir", "Fv", "Fc") for j in range(NUM_JOINTS)])
"""'m1', 'mcx1', ..., 'Iyz5', 'Ir1', ..., 'Fv1', ..., 'Fc5': link i is LINK_BODIES[i - 1]."""
NUM_PARAMETERS = len(PARAMETER_NAMES)  # 65
ROTOR = slice(NUM_LINK_PARAMETERS, NUM_LINK_PARAMETERS + NUM_JOINTS)
VISCOUS = slice(ROTOR.stop, ROTOR.stop + NUM_JOINTS)
COULOMB = slice(VISCOUS.stop, VISCOUS.stop + NUM_JOINTS)


def plant_parameters(plant, friction) -> np.ndarray:
    """theta (65) of an arm plant (its default inertias and reflected inertia) and a
    JointFrictionConfig."""
    return np.concatenate([link_parameters(plant), reflected_inertia(plant),
                           np.asarray(friction.viscous, float), np.asarray(friction.coulomb, float)])


def prior_parameters(scenario) -> np.ndarray:
    """theta of the scenario's model of the arm: robot.urdf's inertias, joint_friction.*."""
    return plant_parameters(make_arm_plant(scenario), scenario.joint_friction)


class ArmRegressor:
    """Y(q, qdot, qddot) (5 x 65) of the scenario's arm (the module's docstring)."""

    def __init__(self, scenario):
        plant = make_arm_plant(scenario)
        self._chain = ChainRegressor(plant, JOINT_NAMES, LINK_BODIES)
        self.v_s = float(scenario.joint_friction.stribeck_velocity)

    def rows(self, q, qdot, qddot) -> np.ndarray:
        """Y at one state (5 x 65)."""
        q, qdot, qddot = (np.asarray(x, float) for x in (q, qdot, qddot))
        Y = np.zeros((NUM_JOINTS, NUM_PARAMETERS))
        self._chain.christoffel_into(q, qdot, qdot, qddot, Y)
        j = np.arange(NUM_JOINTS)
        Y[j, ROTOR.start + j] = qddot
        Y[j, VISCOUS.start + j] = qdot
        Y[j, COULOMB.start + j] = np.tanh(qdot / self.v_s)
        return Y

    def stack(self, q, qdot, qddot) -> np.ndarray:
        """Y of n states stacked (5 n x 65): rows 5 k to 5 k + 4 are state k's."""
        q, qdot, qddot = (np.asarray(x, float).reshape(-1, NUM_JOINTS) for x in (q, qdot, qddot))
        return np.vstack([self.rows(a, b, c) for a, b, c in zip(q, qdot, qddot)]) if len(q) else \
            np.zeros((0, NUM_PARAMETERS))


__all__ = ["COULOMB", "NUM_PARAMETERS", "PARAMETER_NAMES", "ROTOR", "VISCOUS", "ArmRegressor", "plant_parameters",
           "prior_parameters"]
