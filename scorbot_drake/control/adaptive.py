"""The model-based comparison controller (SPEC section 5): f_hat = Y a_hat, adapted by Gamma Y^T L s.

    qr_dot  = L theta1r_dot,   qr_ddot = L theta1r_ddot + Ldot theta1r_dot
    Y(q, qdot, qr_dot, qr_ddot) a = M(q) qr_ddot + C(q, qdot) qr_dot + G(q) + B qr_dot
    f_hat = Y a_hat + M_r qr_ddot,   a_hat_dot = Gamma Y^T L s,   a_hat(0) = initial_fraction a_true

Ldot is taken along the measured motion, theta1dot = qdot[theta1] (`ConstraintKinematics.Ldot_times`).
(Derivation and the layout's rationale: docs/adaptive.md.)

Parameters a (55), in this order (`parameter_names()`):

- 5 links x 10: turret, upper_arm, forearm, wrist_pitch_link, and the roll group. For each, in
  the body's own frame B and about its origin Bo:
  [m, m cx, m cy, m cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (c = p_BoBcm, I = I_BBo, the inertia
  tensor's entries, Ixy = -sum m x y): one SpatialInertia per link, without shifting.
- The roll group is the roll flange with the tool welded to it (the F/T sensor weld), lumped
  into the flange's frame: a_true there is M_flange + (M_tool shifted to the flange's origin and
  re-expressed in its frame), and the regressor's plant carries the group on the flange and a
  zero inertia on the tool.
- 5 viscous coefficients b (N m s/rad), the columns diag(qr_dot).

Known, not adapted: the reflected rotor inertia M_r = diag(gear_ratio^2 rotor_inertia) of each
joint (the URDF's actuators). With a_hat = a_true the model equals Drake's inverse dynamics of
the arm with its reflected inertia plus B qr_dot. Not modelled: the joints' dry friction (SPEC
section 5) and the disturbance. No projection or leakage in the adaptive law (the paper's gives
none).

Y by polarisation, C the Christoffel form (symmetric in its two velocity arguments), with
v1 = (qdot + qr_dot) / 2 and v2 = (qdot - qr_dot) / 2:

    ID(q, v1, qr_ddot; gravity) - ID(q, v2, 0) = M qr_ddot + C(q, qdot) qr_dot + G(q).

`Regressor.links` evaluates it by a compiled Newton-Euler regressor over the plant's own joint
axes and body frames (scorbot_drake/control/regressor.py); `Regressor.links_autodiff` is the same
Y from Drake's CalcInverseDynamics on an AutoDiffXd copy of the arm plant, the reference the
tests hold the compiled one to.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    ForceElementIndex,
    MultibodyForces_,
    SpatialInertia_,
    UnitInertia_,
)

from ..common.arm import JOINT_NAMES, NUM_JOINTS, TOOL_BODY
from ..common.checks import check_finite, config, nonneg
from ..model.inertial import (
    LINK_BODIES,
    N_PER_LINK,
    NUM_LINK_PARAMETERS,
    NUM_PARAMETERS,
    link_parameters,
    reflected_inertia,
)
from ..model.kinematics import ConstraintKinematics
from .compensator import Compensator, ControlSignals
from .law_kernel import THETA1
from .regressor import ChainRegressor, christoffel_regressor


@config
class AdaptiveConfig:
    """The model-based comparison: f_hat = Y(q, qdot, qr_dot, qr_ddot) a_hat (SPEC section 5)."""

    Gamma: float = 1.0
    """Adaptation gain, Gamma = Gamma I: a_hat_dot = Gamma Y^T L s. 0 switches adaptation off."""
    initial_fraction: float = 0.5
    """a_hat(0) = initial_fraction times the true parameters."""
    initial_urdf: str = ""
    """A URDF of the arm whose inertias start a_hat instead (an `identify` folder's identified.urdf),
    with joint_friction.viscous for b; initial_fraction is then not used. Empty: off."""

    def check(self, key: str = "controller.adaptive") -> None:
        nonneg(self.Gamma, f"{key}.Gamma")
        check_finite(self.initial_fraction, f"{key}.initial_fraction")
        from ..common.checks import require
        from ..common.resources import resolve

        require(not self.initial_urdf or resolve(self.initial_urdf).is_file(), f"{key}.initial_urdf",
                "empty, or a path to an existing URDF file (an identified.urdf)", self.initial_urdf)


# --- the regressor ---------------------------------------------------------------------------


class Regressor:
    """Y(q, qdot, qr_dot, qr_ddot) (5 x 55) of the arm plant, from Drake's inverse dynamics.

    `model_torque(a, ...)` = Y a + M_r qr_ddot is the full model; with a = `true_parameters(b)`
    it equals the plant's inverse dynamics with its reflected inertia plus B qr_dot.
    """

    def __init__(self, plant: MultibodyPlant):
        if plant.num_velocities() != NUM_JOINTS or plant.time_step() != 0.0:
            raise ValueError("Regressor needs the continuous 5-joint arm plant (world.make_arm_plant)")
        kinds = [type(plant.get_force_element(ForceElementIndex(i))).__name__ for i in range(plant.num_force_elements())]
        if kinds != ["UniformGravityFieldElement"]:
            raise ValueError(f"the arm plant may carry gravity as its only force element, found {kinds}")
        self._plant = plant
        self.a_links_true = link_parameters(plant)
        masses = self.a_links_true[::N_PER_LINK]
        if not np.all(masses > 0):
            raise ValueError(f"every link needs a mass > 0 in the plant, got {dict(zip(LINK_BODIES, masses))}")
        self.M_r = reflected_inertia(plant)
        self._ad = plant.ToAutoDiffXd()
        self._ctx = self._ad.CreateDefaultContext()
        # The link parameters as AutoDiff variables, seeds the identity. Their values (the truth
        # here) do not matter to Y, the inverse dynamics being linear in them.
        x = InitializeAutoDiff(self.a_links_true, NUM_LINK_PARAMETERS).reshape(-1)
        for k, name in enumerate(LINK_BODIES):
            phi = x[N_PER_LINK * k : N_PER_LINK * (k + 1)]
            m = phi[0]
            G = UnitInertia_[AutoDiffXd](*(phi[4:10] / m))
            M = SpatialInertia_[AutoDiffXd](m, phi[1:4] / m, G, skip_validity_check=True)
            self._ad.GetBodyByName(name).SetSpatialInertiaInBodyFrame(self._ctx, M)
        self._ad.GetBodyByName(TOOL_BODY).SetSpatialInertiaInBodyFrame(self._ctx, SpatialInertia_[AutoDiffXd].Zero())
        self._gravity = MultibodyForces_[AutoDiffXd](self._ad)
        self._no_forces = MultibodyForces_[AutoDiffXd](self._ad)
        self._zero = np.zeros(NUM_JOINTS)
        self._q = None
        self._chain = ChainRegressor(plant, JOINT_NAMES, LINK_BODIES)

    @property
    def plant(self) -> MultibodyPlant:
        return self._plant

    def true_parameters(self, viscous) -> np.ndarray:
        """a_true (55): the plant's link parameters and the viscous coefficients b."""
        return np.concatenate([self.a_links_true, np.asarray(viscous, float).reshape(NUM_JOINTS)])

    def _set_q(self, q: np.ndarray) -> None:
        if self._q is not None and np.array_equal(q, self._q):
            return
        self._ad.SetPositions(self._ctx, q)
        self._ad.CalcForceElementsContribution(self._ctx, self._gravity)  # gravity only, at q
        self._q = q.copy()

    def links(self, q, qdot, qr_dot, qr_ddot) -> np.ndarray:
        """Y_links (5 x 50): Y_links a_links = M qr_ddot + C(q, qdot) qr_dot + G(q), the reflected
        inertia left out; by the compiled Newton-Euler regressor (scorbot_drake/control/regressor.py)."""
        return self._chain.christoffel(q, qdot, qr_dot, qr_ddot)

    def links_autodiff(self, q, qdot, qr_dot, qr_ddot) -> np.ndarray:
        """The same Y_links from Drake's CalcInverseDynamics on the AutoDiff plant (the reference
        the compiled regressor is tested against)."""
        qdot, qr_dot = np.asarray(qdot, float), np.asarray(qr_dot, float)
        ad, ctx = self._ad, self._ctx
        self._set_q(np.asarray(q, float))
        ad.SetVelocities(ctx, 0.5 * (qdot + qr_dot))
        t1 = ad.CalcInverseDynamics(ctx, np.asarray(qr_ddot, float), self._gravity)
        ad.SetVelocities(ctx, 0.5 * (qdot - qr_dot))
        t2 = ad.CalcInverseDynamics(ctx, self._zero, self._no_forces)
        return ExtractGradient(t1) - ExtractGradient(t2)

    def compute(self, q, qdot, qr_dot, qr_ddot) -> np.ndarray:
        """Y (5 x 55): the link columns, then diag(qr_dot) for the viscous coefficients."""
        n = self._chain.n
        Y = np.zeros((n, 11 * n))
        Y[:, 10 * n:] = np.diag(np.asarray(qr_dot, float))
        return self._chain.christoffel_into(q, qdot, qr_dot, qr_ddot, Y)

    def known_torque(self, qr_ddot) -> np.ndarray:
        """M_r qr_ddot, the reflected rotor inertia's share (known, not adapted)."""
        return self.M_r * np.asarray(qr_ddot, float)

    def model_torque(self, a, q, qdot, qr_dot, qr_ddot) -> np.ndarray:
        """Y a + M_r qr_ddot."""
        return self.compute(q, qdot, qr_dot, qr_ddot) @ np.asarray(a, float) + self.known_torque(qr_ddot)


# --- the compensator ---------------------------------------------------------------------------


@njit(cache=True)
def _features(q, qdot, L, theta1r_dot, theta1r_ddot, Ldot_theta1r_dot, M_r, axes, points, R_B0, p_B0, gravity):
    """(Y (n x 11 n), M_r qr_ddot) with qr_dot = L theta1r_dot, qr_ddot = L theta1r_ddot + Ldot
    theta1r_dot: `AdaptiveCompensator.features` in one call (the regressor's link columns, then
    diag(qr_dot) for the viscous coefficients)."""
    n = q.shape[0]
    qr_dot = np.zeros(n)
    qr_ddot = Ldot_theta1r_dot.copy()
    for r in range(n):
        for c in range(L.shape[1]):
            qr_dot[r] += L[r, c] * theta1r_dot[c]
            qr_ddot[r] += L[r, c] * theta1r_ddot[c]
    Y = np.zeros((n, 11 * n))
    christoffel_regressor(q, qdot, qr_dot, qr_ddot, axes, points, R_B0, p_B0, gravity, Y)
    for j in range(n):
        Y[j, 10 * n + j] = qr_dot[j]
    return Y, M_r * qr_ddot


class AdaptiveCompensator(Compensator):
    """f_hat = Y a_hat + M_r qr_ddot, a_hat_dot = Gamma Y^T L s; state: a_hat (55, layout above)."""

    needs_Ldot = True

    def __init__(self, regressor: Regressor, config: AdaptiveConfig, viscous, k_lambda: float = 0.0,
                 initial=None):
        self.regressor = regressor
        self.Gamma = float(config.Gamma)
        self.k_lambda = float(k_lambda)
        self.initial_fraction = float(config.initial_fraction)
        self.a_true = regressor.true_parameters(viscous)
        self.initial = None if initial is None else np.asarray(initial, float).reshape(NUM_PARAMETERS)
        """a_hat(0) given (AdaptiveConfig.initial_urdf's), or None: initial_fraction a_true."""
        self.num_states = NUM_PARAMETERS

    def initial_state(self) -> np.ndarray:
        return self.initial.copy() if self.initial is not None else self.initial_fraction * self.a_true

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics):
        """(Y, M_r qr_ddot) of the signals: they do not depend on a_hat, so the controller computes
        them once per sample (its `signals` cache entry) and every state shares them. One
        compiled call (`_features`) after Ldot theta1r_dot, with qr_dot = L theta1r_dot and
        qr_ddot = L theta1r_ddot + Ldot theta1r_dot; `Regressor.compute` is the same Y (the
        tests hold the law to it)."""
        c = self.regressor._chain
        Ldot_w = kinematics.Ldot_times(sig.q, sig.qdot[THETA1], sig.theta1r_dot)
        return _features(sig.q, sig.qdot, sig.kin.L, sig.theta1r_dot, sig.theta1r_ddot, Ldot_w, self.regressor.M_r,
                         c.axes, c.points, c.R_B0, c.p_B0, c.gravity)

    def output(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat = Y a_hat + M_r qr_ddot."""
        Y, known = self._features(sig, kinematics)
        return Y @ state + known

    def derivative(self, state, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """a_hat_dot = Gamma Y^T r: r = L s, or with k_lambda the force-aware
        r = L s - k_lambda J_h^T lambda_err (ControlSignals.learning_signal)."""
        return self.Gamma * (self._features(sig, kinematics)[0].T @ sig.learning_signal(self.k_lambda)[0])

    def evaluate(self, state, sig: ControlSignals, kinematics: ConstraintKinematics):
        return self.output(state, sig, kinematics), self.derivative(state, sig, kinematics)

    def _features(self, sig: ControlSignals, kinematics: ConstraintKinematics):
        return sig.features if sig.features is not None else self.features(sig, kinematics)
