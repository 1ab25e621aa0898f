"""The hybrid position/force law (P-17), written once for every controller of the project.

    e = theta1d - theta1,   s = edot + Lambda e,   lambda_err = lambda_d - lambda     (P-11..P-14)
    theta1r_dot = theta1d_dot + Lambda e,   theta1r_ddot = theta1d_ddot + Lambda edot
    u = f_hat + K_D L s - J_h^T (lambda_d + K_F lambda_err [+ K_I int lambda_err]) + nu   (P-17)
    (ours: the integral term clamped at +-K_I_limit, with no integration while clamped)
    nu = -J_b^T F_E                                                                    (P-24)

`HybridForceController` is a LeafSystem that evaluates this law around a *compensator* that
supplies f_hat and owns a continuous state with its time derivative: the neural networks
(scorbot_drake/neural.py), a regressor with its parameter estimate, or nothing (hybrid PD).

Conventions, where the paper is silent:
- L, J_h and J_b are evaluated at the measured q (on the table to within the contact's sink of
  some 60 um), not at (theta1, Omega(theta1)): it is what a controller on the real arm can do.
- The optional force integral K_I int lambda_err (ours, off in the paper preset) is one more
  continuous state after the compensator's.
- u is clamped at the actuators' effort limits when `saturate` is set; the `saturated` output
  flags each joint that was clamped.
- A non-finite value on any input raises a RuntimeError naming the port and the time; with
  `sensor_fault: hold`, a non-finite lambda or F_E instead makes the law use the last finite
  reading (a discrete state kept at every step) and freezes the adaptation and the force
  integral until the sensor is back; the `sensor_fault` output flags those samples.

The work of a control step is split by what it depends on, so that nothing is done twice.
The `signals` cache entry (e, s, L s, J_h, J_b, nu, u_PD, the force term without the integral,
and the compensator's `features`, e.g. the networks' hidden outputs sigma) depends on the input
ports only; the `step` cache entry (f_hat, u) on `signals` and the continuous state; the time
derivatives on `signals` and the state, computed apart from `step`. The plant's state, the
sensor's outputs and the reference are all sampled at the plant step, so the inputs stay fixed
over an integrator step. With the simulator's explicit Euler at the plant step, a step then
costs one `signals` (at the new plant state), one derivative (with the weights before the
step) and one `step` (with the weights after it: what the loggers and the next plant update
read). Nothing depends on time directly, and the diagram sees no algebraic loop. The
inputs-only arithmetic is one compiled kernel (`_law_signals`, numba) writing the packed
SIGNALS; inside the loop, where the contact solve between two steps leaves the caches cold,
two dozen numpy operations on 4- and 5-vectors cost more than the kernel by some 15 us a step.
"""

from __future__ import annotations

import math
from operator import attrgetter
from time import perf_counter

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem, ValueProducer

from .kinematics import ConstraintEval, ConstraintKinematics
from .scenario import NUM_JOINTS, ControllerConfig

THETA1 = np.array([0, 2, 3, 4])  # (q1, q3, q4, q5) in q
N1 = 4
INPUTS = (
    ("plant_state", 2 * NUM_JOINTS),
    ("lambda", 1),
    ("F_E", 6),
    ("theta1d", N1),
    ("theta1d_dot", N1),
    ("theta1d_ddot", N1),
    ("lambda_d", 1),
)
"""The input ports, in the order of the stacked input vector (30)."""
_STOPS = np.cumsum([size for _, size in INPUTS])
_STARTS = _STOPS - [size for _, size in INPUTS]
if tuple(_STARTS) != (0, 10, 11, 17, 21, 25, 29):  # the offsets _law_signals reads v at
    raise ImportError(f"INPUTS changed ({tuple(_STARTS)}): update _law_signals' offsets")
DIAGNOSTICS = (
    ("actuation", NUM_JOINTS),
    ("e", N1),
    ("s", N1),
    ("L_s", NUM_JOINTS),
    ("L_s_norm", 1),
    ("f_hat", NUM_JOINTS),
    ("u_PD", NUM_JOINTS),
    ("u_F", NUM_JOINTS),
    ("nu", NUM_JOINTS),
    ("lambda_err", 1),
    ("saturated", NUM_JOINTS),
    ("sensor_fault", 1),
)
"""The signals of the packed `diagnostics` output, in order (46)."""
DIAGNOSTICS_SIZE = sum(size for _, size in DIAGNOSTICS)
_EMPTY = np.zeros(0)
_ZEROS5 = np.zeros(NUM_JOINTS)
_ZERO1, _ONE = np.zeros(1), np.ones(1)


SIGNALS = (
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
"""The packed signals of a sample, in order (55); the first 20 entries are x (P-16)."""
_SIG = {}
_start = 0
for _name, _size in SIGNALS:
    _SIG[_name] = slice(_start, _start + _size)
    _start += _size
SIGNALS_SIZE = _start
_X = slice(0, 5 * N1)
_S, _R, _RR, _LS = (_SIG[n].start for n in ("s", "theta1r_dot", "theta1r_ddot", "L_s"))
_NORM, _ERR, _FORCE, _UPD, _NU, _UK = (_SIG[n].start for n in ("L_s_norm", "lambda_err", "force", "u_PD", "nu", "u_known"))


@njit(cache=True)
def _law_signals(v, L, J_h, J_b, Lambda, K_D, K_F, p):
    """The inputs-only part of the law, from the stacked inputs v (INPUTS) into p (SIGNALS):
    e = theta1d - theta1 (P-11), s = edot + Lambda e (P-12), theta1r_dot = theta1d_dot + Lambda e,
    theta1r_ddot = theta1d_ddot + Lambda edot, L s and ||L s||, lambda_err = lambda_d - lambda
    (P-14), the force term lambda_d + K_F lambda_err of (P-17), u_PD = K_D L s, nu = -J_b^T F_E
    (P-24), and u_known = u_PD - J_h^T force + nu (all of u but f_hat and the force integral)."""
    for i in range(4):
        j = THETA1[i]  # theta1 = (q1, q3, q4, q5)
        e = v[17 + i] - v[j]
        edot = v[21 + i] - v[5 + j]
        p[i], p[4 + i] = e, edot
        p[8 + i], p[12 + i], p[16 + i] = v[17 + i], v[21 + i], v[25 + i]
        p[_S + i] = edot + Lambda[i] * e
        p[_R + i] = v[21 + i] + Lambda[i] * e
        p[_RR + i] = v[25 + i] + Lambda[i] * edot
    norm2 = 0.0
    for r in range(5):
        L_s = 0.0
        for c in range(4):
            L_s += L[r, c] * p[_S + c]
        p[_LS + r] = L_s
        norm2 += L_s * L_s
    p[_NORM] = np.sqrt(norm2)
    lambda_err = v[29] - v[10]
    force = v[29] + K_F * lambda_err
    p[_ERR], p[_FORCE] = lambda_err, force
    for r in range(5):
        nu = 0.0
        for k in range(6):
            nu -= v[11 + k] * J_b[k, r]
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
        self.sensor_fault = sensor_fault  # lambda or F_E not finite: the last finite reading stands in ("hold")

    @classmethod
    def compute(cls, t: float, v: np.ndarray, kin: ConstraintEval, Lambda, K_D, K_F: float,
                sensor_fault: bool = False) -> "ControlSignals":
        """The signals of the stacked inputs v (INPUTS, 30) with the kinematics at q = v[:5]."""
        p = np.empty(SIGNALS_SIZE)
        _law_signals(v, kin.L, kin.J_h[0], kin.J_b, Lambda, K_D, float(K_F), p)
        return cls(t, v[0:5], v[5:10], kin, v[11:17], float(v[29]), p, None, sensor_fault)

    @property
    def x(self) -> np.ndarray:
        """x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (P-16), 20 entries."""
        return self.packed[_X]

    @property
    def L_s_norm(self) -> float:
        return float(self.packed[_NORM])

    @property
    def lambda_err(self) -> float:
        return float(self.packed[_ERR])

    @property
    def force(self) -> float:
        """lambda_d + K_F lambda_err: the force term of (P-17) without the integral."""
        return float(self.packed[_FORCE])

    def view(self, name: str) -> np.ndarray:
        """The packed signal `name` of SIGNALS, as an array (1 entry for the scalars)."""
        return self.packed[_SIG[name]]


def _signal_view(name):
    return property(lambda self: self.packed[_SIG[name]], doc=f"{name} ({_SIG[name].stop - _SIG[name].start}), a view.")


for _name in ("e", "edot", "theta1d", "theta1d_dot", "theta1d_ddot", "s", "theta1r_dot", "theta1r_ddot", "L_s",
              "u_PD", "nu", "u_known"):
    setattr(ControlSignals, _name, _signal_view(_name))


class Compensator:
    """f_hat and its adaptation. Subclasses set num_states and implement evaluate(); those whose
    work splits into a part of the signals alone and a part of the state put the first in
    features(), computed once per sample and handed on as sig.features. The controller asks for
    f_hat (output()) and for the state's derivative (derivative()) apart, at different states
    (after and before the integrator's step); both default to evaluate(), and a compensator may
    override them to compute only what is asked."""

    num_states: int = 0
    needs_Ldot: bool = False

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.num_states)

    def features(self, sig: ControlSignals, kinematics: ConstraintKinematics):
        """The state-independent part of evaluate() (default: none)."""
        return None

    def evaluate(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics):
        """Returns (f_hat (5), state_dot (num_states))."""
        raise NotImplementedError

    def output(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """f_hat (5)."""
        return self.evaluate(state, sig, kinematics)[0]

    def derivative(self, state: np.ndarray, sig: ControlSignals, kinematics: ConstraintKinematics) -> np.ndarray:
        """The time derivative of the state (num_states)."""
        return self.evaluate(state, sig, kinematics)[1]


class NoCompensator(Compensator):
    """f_hat = 0: the hybrid PD baseline with force feedback."""

    def evaluate(self, state, sig, kinematics):
        return np.zeros(NUM_JOINTS), np.zeros(0)


class ControlStep:
    """One evaluation of the law: every signal the outputs need (the 1-element arrays L_s_norm,
    lambda_err and sensor_fault are ready for their output ports)."""

    __slots__ = ("e", "s", "L_s", "L_s_norm", "f_hat", "u_PD", "u_F", "nu", "lambda_err", "u", "saturated",
                 "sensor_fault")

    def __init__(self):
        z4, z5 = np.zeros(N1), np.zeros(NUM_JOINTS)
        self.e = self.s = z4
        self.L_s = self.f_hat = self.u_PD = self.u_F = self.nu = self.u = self.saturated = z5
        self.L_s_norm = self.lambda_err = self.sensor_fault = np.zeros(1)

    @property
    def actuation(self) -> np.ndarray:
        return self.u


class HybridForceController(LeafSystem):
    """The hybrid position/force law (P-17) around a compensator.

    `diagnostics` packs actuation and the diagnostics in the order of DIAGNOSTICS (46), for
    a logger that records them all in one callback.

    Inputs:  plant_state [q; qdot] (10), lambda (1), F_E (6, tool-tip frame, [moment; force]),
             theta1d, theta1d_dot, theta1d_ddot (4 each), lambda_d (1).
    Outputs: actuation u (5); diagnostics e, s (4), L_s (5), L_s_norm (1), f_hat, u_PD, u_F,
             nu (5), lambda_err (1), saturated (5: 1 where u was clamped), sensor_fault (1: the
             last finite reading stood in, adaptation and force integral stopped), and
             compensator_state (its continuous state, e.g. the weights W).
    State:   the compensator's, then int lambda_err if K_I > 0; with sensor_fault "hold",
             a discrete state: the last finite [lambda; F_E].
    """

    DIAGNOSTICS = DIAGNOSTICS

    def __init__(
        self,
        kinematics: ConstraintKinematics,
        config: ControllerConfig,
        compensator: Compensator,
        effort_limits: np.ndarray,
    ):
        super().__init__()
        self.stats = CallStats()
        self.kinematics = kinematics
        self.compensator = compensator
        self.Lambda = np.asarray(config.Lambda, float)
        self.K_D = np.asarray(config.K_D, float)
        self.K_F = float(config.K_F)
        self.K_I = float(config.K_I)
        self.K_I_limit = float(config.K_I_limit)
        self.saturate = bool(config.saturate)
        self.effort_limits = np.asarray(effort_limits, float)
        self._nc = compensator.num_states
        self._has_integral = self.K_I > 0
        n = self._nc + (1 if self._has_integral else 0)
        self._num_states = n

        self._inputs = {name: self.DeclareVectorInputPort(name=name, size=size) for name, size in INPUTS}
        self._input_ports = list(self._inputs.values())
        if n:  # the default context starts the compensator where the scenario says (e.g. a_hat(0))
            self.DeclareContinuousState(BasicVector(self.initial_state()))
        signal_tickets = {p.ticket() for p in self._inputs.values()}
        self.sensor_fault_policy = config.sensor_fault
        if self.sensor_fault_policy not in ("stop", "hold"):
            raise ValueError(f"sensor_fault = {config.sensor_fault!r}: allowed 'stop' or 'hold'")
        if self.sensor_fault_policy == "hold":
            # The last finite reading [lambda; F_E], kept at every step.
            self._held_index = self.DeclareDiscreteState(7)
            self.DeclarePerStepDiscreteUpdateEvent(self._HoldReading)
            signal_tickets.add(self.discrete_state_ticket(self._held_index))
        self._signals = self.DeclareCacheEntry(
            description="signals of the law (P-11..P-14, P-24) and the compensator's features",
            value_producer=ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._timed("signals", self._CalcSignals)),
            prerequisites_of_calc=signal_tickets,
        )
        tickets = {self._signals.ticket()}
        if n:
            tickets.add(self.xc_ticket())
        self._step = self.DeclareCacheEntry(
            description="control step (P-17)",
            value_producer=ValueProducer(allocate=AbstractValue.Make(ControlStep()).Clone, calc=self._timed("step", self._CalcStep)),
            prerequisites_of_calc=tickets,
        )
        step_ticket = {self._step.ticket()}

        def vector_output(name, size, getter):
            def calc(context, output: BasicVector):
                output.SetFromVector(getter(self._step.Eval(context)))

            if name in ("actuation", "diagnostics"):
                calc = self._timed(name, calc)

            return self.DeclareVectorOutputPort(name=name, size=size, calc=calc, prerequisites_of_calc=step_ticket)

        vector_output("actuation", NUM_JOINTS, lambda k: k.u)
        vector_output("e", N1, lambda k: k.e)
        vector_output("s", N1, lambda k: k.s)
        vector_output("L_s", NUM_JOINTS, lambda k: k.L_s)
        vector_output("L_s_norm", 1, lambda k: k.L_s_norm)
        vector_output("f_hat", NUM_JOINTS, lambda k: k.f_hat)
        vector_output("u_PD", NUM_JOINTS, lambda k: k.u_PD)
        vector_output("u_F", NUM_JOINTS, lambda k: k.u_F)
        vector_output("nu", NUM_JOINTS, lambda k: k.nu)
        vector_output("lambda_err", 1, lambda k: k.lambda_err)
        vector_output("saturated", NUM_JOINTS, lambda k: k.saturated)
        vector_output("sensor_fault", 1, lambda k: k.sensor_fault)
        diagnostics = attrgetter(*(name for name, _ in self.DIAGNOSTICS))
        vector_output("diagnostics", DIAGNOSTICS_SIZE, lambda k: np.concatenate(diagnostics(k)))
        if n and not self._has_integral:  # the state is the compensator's: read by Drake, no callback
            self.DeclareStateOutputPort("compensator_state", ContinuousStateIndex(0))
        else:
            self.DeclareVectorOutputPort(
                name="compensator_state",
                size=self._nc,
                calc=self._CalcCompensatorState,
                prerequisites_of_calc={self.xc_ticket()} if n else {self.nothing_ticket()},
            )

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

    def _state(self, context) -> np.ndarray:
        if not self._num_states:
            return np.zeros(0)
        return context.get_continuous_state_vector().CopyToVector()

    def _CalcCompensatorState(self, context, output: BasicVector):
        output.SetFromVector(self._state(context)[: self._nc])

    # -- the law ------------------------------------------------------------------------------
    def _HoldReading(self, context, discrete_state):
        reading = np.concatenate([self._inputs["lambda"].Eval(context), self._inputs["F_E"].Eval(context)])
        if np.isfinite(reading).all():
            discrete_state.get_mutable_vector(self._held_index).SetFromVector(reading)

    def _read_inputs(self, context) -> tuple[np.ndarray, bool]:
        """Every input, stacked in the order of INPUTS (30), checked finite; and whether the
        sensor's reading (lambda, F_E) was replaced by the last finite one (policy "hold")."""
        v = np.concatenate([port.Eval(context) for port in self._input_ports])
        fault = False
        if self.sensor_fault_policy == "hold" and not np.isfinite(v[10:17]).all():
            v[10:17] = context.get_discrete_state(self._held_index).value()
            fault = True
        if not np.isfinite(v).all():
            for (name, _), start, stop in zip(INPUTS, _STARTS, _STOPS):
                if not np.isfinite(v[start:stop]).all():
                    raise RuntimeError(
                        f"controller input '{name}' is not finite at t = {context.get_time():.4f} s: "
                        f"{np.array2string(v[start:stop], precision=4)}"
                    )
        return v, fault

    def signals(self, context) -> ControlSignals:
        """The inputs-only signals of the law at this sample (P-11..P-14, P-24)."""
        v, fault = self._read_inputs(context)
        kin = self.kinematics.evaluate(v[0:5])
        return ControlSignals.compute(context.get_time(), v, kin, self.Lambda, self.K_D, self.K_F, fault)

    def _CalcSignals(self, context, abstract_value):
        sig = self.signals(context)
        sig.features = self.compensator.features(sig, self.kinematics)
        sig.packed.flags.writeable = False  # shared by the step, the derivatives, the compensator
        abstract_value.set_value(sig)

    def _split_state(self, context) -> tuple[np.ndarray, float]:
        """(the compensator's state, int lambda_err or 0)."""
        if not self._num_states:
            return _EMPTY, 0.0
        state = context.get_continuous_state_vector().CopyToVector()
        if self._has_integral:
            return state[: self._nc], float(state[-1])
        return state, 0.0

    def _integral_term(self, integral_state: float, sig: ControlSignals) -> tuple[float, bool]:
        """(K_I int lambda_err, clamped at +-K_I_limit; whether the integral runs at this sample).
        Anti-windup: while the term is clamped it stops growing; nothing runs on a stale reading."""
        integral = self.K_I * integral_state
        integrate = not sig.sensor_fault
        if self.K_I_limit > 0 and abs(integral) >= self.K_I_limit:
            integral = math.copysign(self.K_I_limit, integral)
            integrate = integrate and (sig.lambda_err * integral < 0)
        return integral, integrate

    def _CalcStep(self, context, abstract_value):
        sig = self._signals.Eval(context)
        comp_state, integral_state = self._split_state(context)
        f_hat = self.compensator.output(comp_state, sig, self.kinematics)
        J_h = sig.kin.J_h[0]
        u = f_hat + sig.u_known
        force = sig.force
        if self._has_integral:
            integral = self._integral_term(integral_state, sig)[0]
            force = force + integral
            u = u - J_h * integral
        k = ControlStep.__new__(ControlStep)
        k.e, k.s, k.L_s = sig.e, sig.s, sig.L_s
        k.L_s_norm, k.lambda_err = sig.view("L_s_norm"), sig.view("lambda_err")
        k.f_hat = f_hat
        k.u_PD, k.nu = sig.u_PD, sig.nu
        k.u_F = J_h * force  # [J_h^T (lambda_d + K_F lambda_err (+ K_I int))]
        if self.saturate:
            k.u = np.minimum(np.maximum(u, -self.effort_limits), self.effort_limits)
            k.saturated = (k.u != u).astype(float)
        else:
            k.u = u
            k.saturated = _ZEROS5
        k.sensor_fault = _ONE if sig.sensor_fault else _ZERO1
        abstract_value.set_value(k)

    def DoCalcTimeDerivatives(self, context, derivatives):
        """The compensator's adaptation (e.g. P-23) and d/dt int lambda_err = lambda_err; both
        zero on a stale reading (sensor_fault "hold"), the integral's also while clamped."""
        if derivatives.size() == 0:
            return
        t0 = perf_counter()
        sig = self._signals.Eval(context)
        comp_state, integral_state = self._split_state(context)
        if sig.sensor_fault:  # a stale reading: adapt nothing
            comp_dot = np.zeros(self._nc)
        else:
            comp_dot = self.compensator.derivative(comp_state, sig, self.kinematics)
        if self._has_integral:
            integrate = self._integral_term(integral_state, sig)[1]
            comp_dot = np.append(comp_dot, sig.lambda_err if integrate else 0.0)
        derivatives.get_mutable_vector().SetFromVector(comp_dot)
        self.stats.add("derivatives", perf_counter() - t0)

    # -- profiling ----------------------------------------------------------------------------
    def _timed(self, name: str, fn):
        stats = self.stats

        def timed(*args):
            t0 = perf_counter()
            fn(*args)
            stats.add(name, perf_counter() - t0)

        return timed


class CallStats:
    """Calls and wall time of the controller's callbacks, always on (a few tenths of a
    microsecond per call): `signals` (the inputs-only work, inclusive of what its input ports
    pull upstream), `step` (the state-dependent part), `actuation` (the output the plant reads),
    `diagnostics` (the packed output the logger reads) and `derivatives`, the last three
    inclusive of the first two when they trigger them."""

    def __init__(self):
        self.calls: dict[str, int] = {}
        self.seconds: dict[str, float] = {}

    def add(self, name: str, seconds: float) -> None:
        self.calls[name] = self.calls.get(name, 0) + 1
        self.seconds[name] = self.seconds.get(name, 0.0) + seconds

    def reset(self) -> None:
        self.calls.clear()
        self.seconds.clear()

    def summary(self, steps: int | None = None) -> dict[str, dict[str, float]]:
        """Per callback: calls, microseconds per call, and calls per plant step if steps is given."""
        out = {}
        for name, n in self.calls.items():
            row = {"calls": n, "us_per_call": 1e6 * self.seconds[name] / n}
            if steps:
                row["calls_per_step"] = n / steps
            out[name] = row
        return out
