"""The hybrid position/force law (P-17), written once for every controller of the project.

    e = theta1d - theta1,   s = edot + Lambda e,   lambda_err = lambda_d - lambda     (P-11..P-14)
    theta1r_dot = theta1d_dot + Lambda e,   theta1r_ddot = theta1d_ddot + Lambda edot
    u = f_hat + K_D L s - J_h^T (lambda_d + K_F lambda_err [+ K_I int lambda_err]) + nu   (P-17)
    (ours: the integral term clamped at +-K_I_limit, with no integration while clamped)
    nu = -J_b^T F_E                                                                    (P-24)

`HybridForceController` is a LeafSystem that evaluates this law around a *compensator* that
supplies f_hat and owns a continuous state with its time derivative: the neural networks
(scorbot_drake/neural.py), the rbf and two-layer networks (compensators.py), a regressor with
its parameter estimate (adaptive.py), or nothing (hybrid PD).
The law itself is compiled (`_law_signals`, `_law_step`); scorbot_drake/law.py writes it out in
plain numpy to be read, and tests/test_law.py pins the kernels to it. Beside the controller:
`_InputGuard` (inputs that are not finite, the sensor-fault hold), `_integral_term` (the force
integral's clamp) and the declarations of the step's outputs.

Inputs, three ports, each packed by one layout that everything else reads too:
    plant_state     [q; qdot] (10)
    sensor_reading  the F/T sensor's reading (sensors.READING: lambda, F_E, wrench_D_W)
    reference       the reference's sample (reference.REFERENCE: theta1d, theta1d_dot,
                    theta1d_ddot, lambda_d, q_d, qdot_d, qddot_d)

Conventions, where the paper is silent:
- L, J_h and J_b are evaluated at the measured q (on the surface to within the contact's sink,
  docs/world.md), not at (theta1, Omega(theta1)): it is what a controller on the real arm can do.
- The optional force integral K_I int lambda_err (ours, off in the paper preset) is one more
  continuous state after the compensator's.
- u is clamped at the actuators' effort limits when `saturate` is set; the `saturated` output
  flags each joint that was clamped.
- A non-finite value on any input raises a RuntimeError naming the port, the signal and the
  time; with `sensor_fault: hold`, a non-finite sensor reading instead makes the law use the
  last finite one (a discrete state kept at every step) and freezes the adaptation and the
  force integral until the sensor is back; the `sensor_fault` output flags those samples.

The work of a control step is split by what it depends on (why: docs/performance.md): the
`signals` cache entry (SIGNALS: e, s, L s, nu, u_PD, the force term, and the compensator's
`features`, e.g. the networks' hidden outputs) depends on the input ports only; the step
(f_hat, u and the rest of DIAGNOSTICS, the packed `diagnostics` output that the actuation
slices) on `signals` and the continuous state; the time derivatives on `signals` and the
state. Nothing depends on time directly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem, ValueProducer

from ..model.kinematics import ConstraintKinematics
from ..common.arm import THETA1_INDEX
from ..model.constraint_eval import ConstraintEval
from ..common.layout import Layout
from ..common.profiling import CallStats
from ..common.ports import DIAGNOSTICS, READING, REFERENCE
from ..common.arm import NUM_JOINTS

THETA1 = np.array(THETA1_INDEX)
"""Positions of theta1 = (q1, q3, q4, q5) in q (kinematics.THETA1_INDEX)."""
N1 = len(THETA1_INDEX)

INPUTS = Layout(("plant_state", 2 * NUM_JOINTS), ("sensor_reading", READING.size), ("reference", REFERENCE.size))
"""The input ports, by name and size."""


SIGNALS = Layout(
    ("e", N1),
    ("edot", N1),
    ("theta1d", N1),
    ("theta1d_dot", N1),
    ("theta1d_ddot", N1),
    ("s", N1),
    ("theta1r_dot", N1),
    ("theta1r_ddot", N1),
    ("L_s", NUM_JOINTS),
    ("L_s_norm", 1),
    ("lambda_err", 1),
    ("force", 1),
    ("u_PD", NUM_JOINTS),
    ("nu", NUM_JOINTS),
    ("u_known", NUM_JOINTS),
)
"""The packed signals of a sample; its first five fields are x of (P-16)."""
SIGNALS_SIZE = SIGNALS.size
X = slice(SIGNALS.start("e"), SIGNALS["theta1d_ddot"].stop)
"""x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (P-16) within SIGNALS."""
# Where each signal lies in SIGNALS (module constants: compiled into the kernels).
_E = SIGNALS.start("e")
_ED = SIGNALS.start("edot")
_TD = SIGNALS.start("theta1d")
_TDD = SIGNALS.start("theta1d_dot")
_TDDD = SIGNALS.start("theta1d_ddot")
_S = SIGNALS.start("s")
_R = SIGNALS.start("theta1r_dot")
_RR = SIGNALS.start("theta1r_ddot")
_LS = SIGNALS.start("L_s")
_NORM = SIGNALS.start("L_s_norm")
_ERR = SIGNALS.start("lambda_err")
_FORCE = SIGNALS.start("force")
_UPD = SIGNALS.start("u_PD")
_NU = SIGNALS.start("nu")
_UK = SIGNALS.start("u_known")
_N_E = SIGNALS.size_of("e")  # the theta1 entries
# Where the law reads its inputs, from their layouts (an argument of the kernel, not a constant
# compiled into it, so that the kernel's cache can never hold an old layout).
_INPUT_OFFSETS = np.array([REFERENCE.start("theta1d"), REFERENCE.start("theta1d_dot"), REFERENCE.start("theta1d_ddot"),
                           REFERENCE.start("lambda_d"), READING.start("lambda"), READING.start("F_E")])
_SENSED_LAYOUT = READING.subset("lambda", "F_E")  # what the law reads of the sensor, where it lies:
_SENSED = slice(READING.start("lambda"), READING.start("lambda") + _SENSED_LAYOUT.size)
_F_E = READING["F_E"]
_LAMBDA_D = REFERENCE.start("lambda_d")
_Q_D, _QDOT_D = REFERENCE["q_d"], REFERENCE["qdot_d"]
_EMPTY = np.zeros(0)


@njit(cache=True)
def _first_not_finite(x, reading, reference, sensed_start, sensed_stop):
    """0 if every input the law reads is finite, else 1, 2 or 3: the first port that is not
    (plant_state, the sensed entries of sensor_reading, reference)."""
    for v in x:
        if not np.isfinite(v):
            return 1
    for k in range(sensed_start, sensed_stop):
        if not np.isfinite(reading[k]):
            return 2
    for v in reference:
        if not np.isfinite(v):
            return 3
    return 0


@njit(cache=True)
def _law_signals(x, reading, reference, at, theta1, L, J_h, J_b, Lambda, K_D, K_F, p):
    """The inputs-only part of the law into p (SIGNALS), from the plant state x = [q; qdot], the
    sensor's reading and the reference's sample (read at the offsets `at`, _INPUT_OFFSETS):
    e = theta1d - theta1 (P-11), s = edot + Lambda e (P-12), theta1r_dot = theta1d_dot + Lambda e,
    theta1r_ddot = theta1d_ddot + Lambda edot, L s and ||L s||, lambda_err = lambda_d - lambda
    (P-14), the force term lambda_d + K_F lambda_err of (P-17), u_PD = K_D L s, nu = -J_b^T F_E
    (P-24), and u_known = u_PD - J_h^T force + nu (all of u but f_hat and the force integral)."""
    n = x.shape[0] // 2
    for i in range(theta1.shape[0]):
        j = theta1[i]
        td, td_dot, td_ddot = reference[at[0] + i], reference[at[1] + i], reference[at[2] + i]
        e = td - x[j]
        edot = td_dot - x[n + j]
        p[_E + i], p[_ED + i] = e, edot
        p[_TD + i], p[_TDD + i], p[_TDDD + i] = td, td_dot, td_ddot
        p[_S + i] = edot + Lambda[i] * e
        p[_R + i] = td_dot + Lambda[i] * e
        p[_RR + i] = td_ddot + Lambda[i] * edot
    norm2 = 0.0
    for r in range(n):
        L_s = 0.0
        for c in range(theta1.shape[0]):
            L_s += L[r, c] * p[_S + c]
        p[_LS + r] = L_s
        norm2 += L_s * L_s
    p[_NORM] = np.sqrt(norm2)
    lambda_d = reference[at[3]]
    lambda_err = lambda_d - reading[at[4]]
    force = lambda_d + K_F * lambda_err
    p[_ERR], p[_FORCE] = lambda_err, force
    for r in range(n):
        nu = 0.0
        for k in range(6):
            nu -= reading[at[5] + k] * J_b[k, r]
        u_PD = K_D[r] * p[_LS + r]
        p[_UPD + r], p[_NU + r] = u_PD, nu
        p[_UK + r] = u_PD - J_h[r] * force + nu


class ControlSignals:
    """What the law computes before f_hat, handed to the compensator: the time, q, qdot, the
    kinematics at q, F_E and lambda_d, and the packed signals (SIGNALS) with one read-only view
    per name (e, edot, s, L_s, theta1r_dot, ...; L_s_norm and lambda_err as numbers)."""

    __slots__ = ("t", "q", "qdot", "kin", "F_E", "lambda_d", "packed", "features", "sensor_fault")

    def __init__(self, t, q, qdot, kin: ConstraintEval, F_E, lambda_d: float, packed: np.ndarray,
                 features=None, sensor_fault: bool = False):
        self.t, self.q, self.qdot, self.kin, self.F_E, self.lambda_d = t, q, qdot, kin, F_E, lambda_d
        self.packed = packed
        self.features = features  # what the compensator computed from these alone (Compensator.features)
        self.sensor_fault = sensor_fault  # the reading not finite: the last finite one stands in ("hold")

    @classmethod
    def compute(cls, t: float, plant_state: np.ndarray, sensor_reading: np.ndarray, reference: np.ndarray,
                kin: ConstraintEval, Lambda, K_D, K_F: float, sensor_fault: bool = False) -> "ControlSignals":
        """The signals of the three inputs (INPUTS) with the kinematics at q = plant_state[:5]."""
        p = np.empty(SIGNALS_SIZE)
        _law_signals(plant_state, sensor_reading, reference, _INPUT_OFFSETS, THETA1, kin.L, kin.J_h[0], kin.J_b,
                     Lambda, K_D, float(K_F), p)
        return cls(t, plant_state[:NUM_JOINTS], plant_state[NUM_JOINTS:], kin, sensor_reading[_F_E],
                   float(reference[_LAMBDA_D]), p, None, sensor_fault)

    @property
    def x(self) -> np.ndarray:
        """x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (P-16), 20 entries."""
        return self.packed[X]

    @property
    def L_s_norm(self) -> float:
        return float(self.packed[_NORM])

    @property
    def lambda_err(self) -> float:
        return float(self.packed[_ERR])

    def learning_signal(self, k_lambda: float = 0.0) -> tuple[np.ndarray, float]:
        """(r, ||r||): what a compensator learns from. k_lambda = 0: r = L s, (P-23)'s; else
        r = L s - k_lambda J_h^T lambda_err (ours), which also carries the force error along
        J_h^T, the direction L s cannot see (J_h L = 0): docs/neural.md."""
        if not k_lambda:
            return self.L_s, self.L_s_norm
        r = self.L_s - k_lambda * self.kin.J_h[0] * self.lambda_err
        return r, math.sqrt(r @ r)

    @property
    def force(self) -> float:
        """lambda_d + K_F lambda_err: the force term of (P-17) without the integral."""
        return float(self.packed[_FORCE])

    def view(self, name: str) -> np.ndarray:
        """The packed signal `name` of SIGNALS, as an array (1 entry for the scalars)."""
        return self.packed[SIGNALS[name]]


def _signal_view(name):
    entries = SIGNALS[name]
    return property(lambda self: self.packed[entries], doc=f"{name} ({SIGNALS.size_of(name)}), a view.")


for _name in ("e", "edot", "theta1d", "theta1d_dot", "theta1d_ddot", "s", "theta1r_dot", "theta1r_ddot", "L_s",
              "u_PD", "nu", "u_known"):
    setattr(ControlSignals, _name, _signal_view(_name))


class Compensator:
    """f_hat and its adaptation. Subclasses set num_states and implement output() (f_hat) and
    derivative() (the state's time derivative), or evaluate() (both at once); the other side is
    derived. The controller asks for f_hat and for the derivative apart, at different states
    (after and before the integrator's step), so output() and derivative() are what it calls.
    Those whose work splits into a part of the signals alone and a part of the state put the
    first in features(), computed once per sample and handed on as sig.features. `state` is a
    read-only view of the context's continuous state, valid during the call: copy it to keep it."""

    num_states: int = 0
    needs_Ldot: bool = False

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.num_states)

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics):
        """The state-independent part of output() and derivative() (default: none)."""
        return None

    def evaluate(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics):
        """Returns (f_hat (5), state_dot (num_states)): output() and derivative()."""
        if not (_overrides(self, "output") and _overrides(self, "derivative")):
            self._not_implemented()
        return self.output(state, sig, kinematics), self.derivative(state, sig, kinematics)

    def output(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat (5); by default evaluate()'s."""
        if not _overrides(self, "evaluate"):
            self._not_implemented()
        return self.evaluate(state, sig, kinematics)[0]

    def derivative(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """The time derivative of the state (num_states); by default evaluate()'s."""
        if not _overrides(self, "evaluate"):
            self._not_implemented()
        return self.evaluate(state, sig, kinematics)[1]

    def _not_implemented(self):
        raise NotImplementedError(f"{type(self).__name__} is a Compensator: implement output(state, sig, kinematics) "
                                  f"(f_hat) and derivative(state, sig, kinematics) (the state's time derivative), "
                                  f"or evaluate(state, sig, kinematics) returning both")


def _overrides(compensator: Compensator, name: str) -> bool:
    """Whether the compensator's class implements the method `name` of Compensator itself."""
    return getattr(type(compensator), name) is not getattr(Compensator, name)


class NoCompensator(Compensator):
    """f_hat = 0: the hybrid PD baseline with force feedback."""

    def evaluate(self, state, sig, kinematics):
        return np.zeros(NUM_JOINTS), np.zeros(0)


# Where each signal lies in DIAGNOSTICS (module constants: compiled into _law_step).
_U = DIAGNOSTICS.start("actuation")
_DE = DIAGNOSTICS.start("e")
_DS = DIAGNOSTICS.start("s")
_DLS = DIAGNOSTICS.start("L_s")
_DNORM = DIAGNOSTICS.start("L_s_norm")
_FHAT = DIAGNOSTICS.start("f_hat")
_DUPD = DIAGNOSTICS.start("u_PD")
_UF = DIAGNOSTICS.start("u_F")
_DNU = DIAGNOSTICS.start("nu")
_DERR = DIAGNOSTICS.start("lambda_err")
_SAT = DIAGNOSTICS.start("saturated")
_FAULT = DIAGNOSTICS.start("sensor_fault")


@njit(cache=True)
def _law_step(p, f_hat, J_h, integral, effort_limits, saturate, sensor_fault, out):
    """One evaluation of (P-17) into out (DIAGNOSTICS), from the signals p (SIGNALS), f_hat and
    K_I int lambda_err (0 without the integral): u = f_hat + u_known - J_h^T integral, clamped
    at the effort limits if `saturate`; u_F = J_h^T (lambda_d + K_F lambda_err + integral)."""
    n, n1 = f_hat.shape[0], _N_E  # joints, theta1 entries
    force = p[_FORCE] + integral
    for i in range(n1):
        out[_DE + i], out[_DS + i] = p[_E + i], p[_S + i]
    for r in range(n):
        u = f_hat[r] + p[_UK + r]
        if integral != 0.0:
            u = u - J_h[r] * integral
        clamped = u
        if saturate and u == u:  # a NaN passes, for the plant's checks to name it
            clamped = min(max(u, -effort_limits[r]), effort_limits[r])
        out[_U + r] = clamped
        out[_SAT + r] = 1.0 if saturate and clamped != u else 0.0
        out[_DLS + r], out[_FHAT + r] = p[_LS + r], f_hat[r]
        out[_DUPD + r], out[_DNU + r] = p[_UPD + r], p[_NU + r]
        out[_UF + r] = J_h[r] * force
    out[_DNORM], out[_DERR] = p[_NORM], p[_ERR]
    out[_FAULT] = 1.0 if sensor_fault else 0.0


def _integral_term(K_I: float, K_I_limit: float, integral_state: float, lambda_err: float,
                   sensor_fault: bool) -> tuple[float, bool]:
    """(K_I int lambda_err, clamped at +-K_I_limit; whether the integral runs at this sample).
    Anti-windup: while the term is clamped it stops growing; nothing runs on a stale reading."""
    integral = K_I * integral_state
    integrate = not sensor_fault
    if K_I_limit > 0 and abs(integral) >= K_I_limit:
        integral = math.copysign(K_I_limit, integral)
        integrate = integrate and (lambda_err * integral < 0)
    return integral, integrate


class _InputGuard:
    """What the law does with an input that is not finite: raise a RuntimeError naming the port,
    the signal and the time; or, for the sensor with sensor_fault "hold", use the last finite
    reading, a discrete state of `system` kept at every step (`tickets`: what it adds to the
    prerequisites of the signals)."""

    def __init__(self, system: LeafSystem, sensor_reading, policy: str):
        if policy not in ("stop", "hold"):
            raise ValueError(f"sensor_fault = {policy!r}: allowed 'stop' or 'hold'")
        self.policy = policy
        self._sensor_reading = sensor_reading
        self.held_index = None
        self.tickets = set()
        if policy == "hold":  # the last finite sensor reading, kept at every step
            self.held_index = system.DeclareDiscreteState(READING.size)
            system.DeclarePerStepDiscreteUpdateEvent(self.hold_reading)
            self.tickets.add(system.discrete_state_ticket(self.held_index))

    def hold_reading(self, context, discrete_state):
        reading = self._sensor_reading.Eval(context)
        if np.isfinite(reading[_SENSED]).all():
            discrete_state.get_mutable_vector(self.held_index).SetFromVector(reading)

    def not_finite(self, context, bad: int, x, reading, reference):
        """An input the law reads is not finite (`bad`, from _first_not_finite): with the sensor
        at fault and sensor_fault "hold", (the last finite reading, True); else raises, naming
        the port and the signal."""
        fault = False
        if bad == 2 and self.policy == "hold":
            reading = context.get_discrete_state(self.held_index).value()
            fault = True
            bad = _first_not_finite(x, reading, reference, _SENSED.start, _SENSED.stop)
        if bad:
            port, layout, value = (("plant_state", None, x), ("sensor_reading", _SENSED_LAYOUT, reading[_SENSED]),
                                   ("reference", REFERENCE, reference))[bad - 1]
            self.raise_not_finite(context, port, layout, value)
        return reading, fault

    @staticmethod
    def raise_not_finite(context, port, layout, value):
        """Names the port, and within it the first signal of `layout` that is not finite."""
        parts = layout.split(value) if layout is not None else {port: value}
        bad = [name for name, v in parts.items() if not np.isfinite(v).all()]
        name = bad[0] if bad else port
        where = f"'{port}'" if name == port else f"'{port}' ({name})"
        raise RuntimeError(f"controller input {where} is not finite at t = {context.get_time():.4f} s: "
                           f"{np.array2string(np.asarray(parts.get(name, value)), precision=4)}")


def _declare_step_outputs(system: LeafSystem, calc_step, timed, tickets) -> object:
    """The control step (P-17) is the packed `diagnostics` output itself (every signal of
    DIAGNOSTICS, one kernel, `calc_step`): an output port is a cache entry of its own, and the
    actuation and the named signals, declared first in DIAGNOSTICS' order, are slices of it.
    Returns the `diagnostics` port."""
    diagnostics = []  # the packed port, declared last: the slices read it when they are evaluated

    def slice_of_step(name, entries):
        def calc(context, output: BasicVector):
            output.SetFromVector(diagnostics[0].Eval(context)[entries])

        if name == "actuation":
            calc = timed(name, calc)
        return system.DeclareVectorOutputPort(name=name, size=entries.stop - entries.start, calc=calc,
                                              prerequisites_of_calc=tickets)

    for name, _ in DIAGNOSTICS:
        slice_of_step(name, DIAGNOSTICS[name])
    diagnostics.append(system.DeclareVectorOutputPort(name="diagnostics", size=DIAGNOSTICS.size,
                                                      calc=timed("step", calc_step), prerequisites_of_calc=tickets))
    return diagnostics[0]


def _declare_compensator_state(system: LeafSystem, num_compensator_states: int, num_states: int, calc) -> None:
    """The `compensator_state` output: the continuous state itself when it is all the
    compensator's (read by Drake, no callback); else `calc`, its first num_compensator_states."""
    if num_states and num_states == num_compensator_states:
        system.DeclareStateOutputPort("compensator_state", ContinuousStateIndex(0))
    else:
        ticket = system.xc_ticket() if num_states else system.nothing_ticket()
        system.DeclareVectorOutputPort(name="compensator_state", size=num_compensator_states, calc=calc,
                                       prerequisites_of_calc={ticket})


def free_space_signals(p: np.ndarray, x, reference, Lambda_free) -> None:
    """Off the surface (phases.py) there is no constraint and no force: in the packed signals p,
    the compensator's error L s becomes the joint-space error of the free-space law,
    s = (qdot_d - qdot) + Lambda_free (q_d - q) over all five joints, and there is no force error
    to integrate or learn from."""
    s = (reference[_QDOT_D] - x[NUM_JOINTS:]) + Lambda_free * (reference[_Q_D] - x[:NUM_JOINTS])
    p[_LS : _LS + NUM_JOINTS], p[_NORM] = s, math.sqrt(s @ s)
    p[_ERR], p[_FORCE] = 0.0, reference[_LAMBDA_D]


class HybridForceController(LeafSystem):
    """The hybrid position/force law (P-17) around a compensator.

    Inputs:  plant_state [q; qdot] (10); sensor_reading (READING: lambda, F_E in the tool-tip
             frame [moment; force], ...); reference (REFERENCE: theta1d, theta1d_dot,
             theta1d_ddot, lambda_d, ...).
    Outputs: actuation u (5); diagnostics, every signal of DIAGNOSTICS packed (for a logger that
             records them in one callback), and each of them alone: e, s (4), L_s (5), L_s_norm
             (1), f_hat, u_PD, u_F, nu (5), lambda_err (1), saturated (5: 1 where u was clamped),
             sensor_fault (1: the last finite reading stood in, adaptation and force integral
             stopped); compensator_state (its continuous state, e.g. the weights W).
    State:   the compensator's, then int lambda_err if K_I > 0; with sensor_fault "hold",
             a discrete state: the last finite sensor reading.
    profile: time the callbacks into `stats` (profiling.CallStats); off, nothing is timed.
    """

    DIAGNOSTICS = DIAGNOSTICS

    def __init__(
        self,
        kinematics: ConstraintKinematics,
        config,
        compensator: Compensator,
        effort_limits: np.ndarray,
        profile: bool = False,
    ):
        super().__init__()
        self.stats = CallStats()
        self.profile = bool(profile)
        self.kinematics = kinematics
        self.compensator = compensator
        self.Lambda = np.asarray(config.Lambda, float)
        self.K_D = np.asarray(config.K_D, float)
        self.K_F = float(config.K_F)
        self.K_I = float(config.K_I)
        self.K_I_limit = float(config.K_I_limit)
        self.saturate = bool(config.saturate)
        self.Lambda_free = np.asarray(getattr(getattr(config, "free_space", None), "Lambda", [20.0] * NUM_JOINTS))
        self.effort_limits = np.asarray(effort_limits, float)
        self._nc = compensator.num_states
        self._has_integral = self.K_I > 0
        n = self._nc + (1 if self._has_integral else 0)
        self._num_states = n

        self._plant_state = self.DeclareVectorInputPort(name="plant_state", size=INPUTS.size_of("plant_state"))
        self._sensor_reading = self.DeclareVectorInputPort(name="sensor_reading", size=INPUTS.size_of("sensor_reading"))
        self._reference = self.DeclareVectorInputPort(name="reference", size=INPUTS.size_of("reference"))
        self._mode = self.DeclareVectorInputPort(name="mode", size=1)  # a phased task's (phases.py); open: contact
        self.phased = False  # set when the station wires `mode` (diagram.py): the port is read only then
        if n:  # the default context starts the compensator where the scenario says (e.g. a_hat(0))
            self.DeclareContinuousState(BasicVector(self.initial_state()))
        self._inputs = _InputGuard(self, self._sensor_reading, config.sensor_fault)
        self.sensor_fault_policy = self._inputs.policy
        self._held_index = self._inputs.held_index
        signal_tickets = {p.ticket() for p in (self._plant_state, self._sensor_reading, self._reference, self._mode)}
        self._signals = self.DeclareCacheEntry(
            description="signals of the law (P-11..P-14, P-24) and the compensator's features",
            value_producer=ValueProducer(allocate=AbstractValue.Make(object()).Clone,
                                         calc=self._timed("signals", self._CalcSignals)),
            prerequisites_of_calc=signal_tickets | self._inputs.tickets,
        )
        tickets = {self._signals.ticket()} | ({self.xc_ticket()} if n else set())
        if self.profile:  # timed into `stats`; otherwise DoCalcTimeDerivatives does the work itself
            self.DoCalcTimeDerivatives = self._timed("derivatives", self._CalcDerivatives)
        self._diagnostics = _declare_step_outputs(self, self._CalcStep, self._timed, tickets)
        _declare_compensator_state(self, self._nc, n, self._CalcCompensatorState)

    # -- state --------------------------------------------------------------------------------
    @property
    def num_states(self) -> int:
        return self._num_states

    def initial_state(self) -> np.ndarray:
        x0 = self.compensator.initial_state()
        return np.concatenate([x0, [0.0]]) if self._has_integral else x0

    def SetInitialState(self, context) -> None:
        if self._num_states:
            context.get_mutable_continuous_state_vector().SetFromVector(self.initial_state())

    def _CalcCompensatorState(self, context, output: BasicVector):
        output.SetFromVector(self._split_state(context)[0])

    def _split_state(self, context) -> tuple[np.ndarray, float]:
        """(the compensator's state, int lambda_err or 0): a read-only view of the context's."""
        if not self._num_states:
            return _EMPTY, 0.0
        state = context.get_continuous_state_vector().value()
        if self._has_integral:
            return state[: self._nc], float(state[-1])
        return state, 0.0

    # -- the law ------------------------------------------------------------------------------
    def signals(self, context) -> ControlSignals:
        """The inputs-only signals of the law at this sample (P-11..P-14, P-24)."""
        x = self._plant_state.Eval(context)
        reading = self._sensor_reading.Eval(context)
        reference = self._reference.Eval(context)
        fault = False
        bad = _first_not_finite(x, reading, reference, _SENSED.start, _SENSED.stop)
        if bad:  # the hold, or the error
            reading, fault = self._inputs.not_finite(context, bad, x, reading, reference)
        kin = self.kinematics.evaluate(x[:NUM_JOINTS])
        sig = ControlSignals.compute(context.get_time(), x, reading, reference, kin, self.Lambda, self.K_D, self.K_F,
                                     fault)
        if self.phased and self._mode.Eval(context)[0] == 0.0:
            free_space_signals(sig.packed, x, reference, self.Lambda_free)
        return sig

    def _CalcSignals(self, context, abstract_value):
        sig = self.signals(context)
        sig.features = self.compensator.features(sig, self.kinematics)
        sig.packed.setflags(write=False)  # shared by the step, the derivatives, the compensator
        abstract_value.set_value(sig)

    def _CalcStep(self, context, output: BasicVector):
        sig = self._signals.Eval(context)
        comp_state, integral_state = self._split_state(context)
        f_hat = self.compensator.output(comp_state, sig, self.kinematics)
        integral = self._integral(integral_state, sig)[0] if self._has_integral else 0.0
        _law_step(sig.packed, np.asarray(f_hat, float), sig.kin.J_h[0], integral, self.effort_limits, self.saturate,
                  sig.sensor_fault, output.get_mutable_value())

    def DoCalcTimeDerivatives(self, context, derivatives):
        """The compensator's adaptation (e.g. P-23) and d/dt int lambda_err = lambda_err; both
        zero on a stale reading (sensor_fault "hold"), the integral's also while clamped."""
        self._CalcDerivatives(context, derivatives)

    def _CalcDerivatives(self, context, derivatives):
        if not self._num_states:
            return
        sig = self._signals.Eval(context)
        comp_state, integral_state = self._split_state(context)
        if sig.sensor_fault:  # a stale reading: adapt nothing
            comp_dot = np.zeros(self._nc)
        else:
            comp_dot = self.compensator.derivative(comp_state, sig, self.kinematics)
        if self._has_integral:
            integrate = self._integral(integral_state, sig)[1]
            comp_dot = np.append(comp_dot, sig.lambda_err if integrate else 0.0)
        derivatives.SetFromVector(comp_dot)

    def _integral(self, integral_state: float, sig: ControlSignals) -> tuple[float, bool]:
        return _integral_term(self.K_I, self.K_I_limit, integral_state, sig.lambda_err, sig.sensor_fault)

    def _timed(self, name: str, fn):
        """fn, timed into `stats` under `name` when profiling; fn itself otherwise."""
        return self.stats.timed(name, fn) if self.profile else fn
