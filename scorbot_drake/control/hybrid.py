"""The hybrid position/force law (P-17), written once for every controller of the project.

    e = theta1d - theta1,   s = edot + Lambda e,   lambda_err = lambda_d - lambda     (P-11..P-14)
    theta1r_dot = theta1d_dot + Lambda e,   theta1r_ddot = theta1d_ddot + Lambda edot
    u = f_hat + K_D L s - J_h^T (lambda_d + K_F lambda_err [+ K_I int lambda_err]) + nu   (P-17)
    (ours: the integral term clamped at +-K_I_limit, with no integration while clamped)
    nu = -J_b^T F_E                                                                    (P-24)

`HybridForceController` is a LeafSystem that evaluates this law around a *compensator*
(compensator.py) that supplies f_hat and owns a continuous state with its time derivative: the
neural networks (neural.py), the rbf and two-layer networks (compensators.py), a regressor with
its parameter estimate (adaptive.py), or nothing (hybrid PD). The registry (registry.py) builds
each named controller as this law around its compensator.
The law itself is compiled (law_kernel.py: `law_signals`, `law_step`); law.py writes it out in
plain numpy to be read, and tests/test_law.py pins the kernels to it. Beside the controller:
`_InputGuard` (inputs that are not finite, the sensor-fault hold) and the declarations of the
step's outputs.

Inputs, three ports, each packed by one layout that everything else reads too:
    plant_state     [q; qdot] (10)
    sensor_reading  the F/T sensor's reading (sensors.READING: lambda, F_E, wrench_D_W)
    reference       the reference's sample (reference.REFERENCE: theta1d, theta1d_dot,
                    theta1d_ddot, lambda_d, q_d, qdot_d, qddot_d)
and, in a phased task (mode_switch.py), `mode` (0 off the surface), read only by a controller
built with phased=True.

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

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    ContinuousStateIndex,
    LeafSystem,
    ValueProducer,
)

from ..common.arm import NUM_JOINTS
from ..common.ports import DIAGNOSTICS, READING, REFERENCE
from ..common.profiling import CallStats
from ..model.kinematics import ConstraintKinematics
from .compensator import Compensator, ControlSignals
from .law_kernel import (
    INPUTS,
    SENSED,
    SENSED_LAYOUT,
    first_not_finite,
    free_space_signals,
    integral_term,
    law_step,
)

_EMPTY = np.zeros(0)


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
        if np.isfinite(reading[SENSED]).all():
            discrete_state.get_mutable_vector(self.held_index).SetFromVector(reading)

    def not_finite(self, context, bad: int, x, reading, reference):
        """An input the law reads is not finite (`bad`, from first_not_finite): with the sensor
        at fault and sensor_fault "hold", (the last finite reading, True); else raises, naming
        the port and the signal."""
        fault = False
        if bad == 2 and self.policy == "hold":
            # a writable copy: the state's own view is read-only, which numba's kernels would
            # take as a new type and load anew (10 ms) at the first fault
            reading = np.array(context.get_discrete_state(self.held_index).value())
            fault = True
            bad = first_not_finite(x, reading, reference, SENSED.start, SENSED.stop)
        if bad:
            port, layout, value = (("plant_state", None, x), ("sensor_reading", SENSED_LAYOUT, reading[SENSED]),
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
    phased:  the station wires `mode` (a phased task, mode_switch.py): the law reads it.
    """

    DIAGNOSTICS = DIAGNOSTICS

    def __init__(
        self,
        kinematics: ConstraintKinematics,
        config,
        compensator: Compensator,
        effort_limits: np.ndarray,
        profile: bool = False,
        phased: bool = False,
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
        self._mode = self.DeclareVectorInputPort(name="mode", size=1)  # a phased task's (mode_switch.py)
        self.phased = bool(phased)  # the port is read only then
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
        self._derivatives = self._timed("derivatives", self._CalcDerivatives)  # what DoCalcTimeDerivatives calls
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
        bad = first_not_finite(x, reading, reference, SENSED.start, SENSED.stop)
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
        law_step(sig.packed, np.asarray(f_hat, float), sig.kin.J_h[0], integral, self.effort_limits, self.saturate,
                  sig.sensor_fault, output.get_mutable_value())

    def DoCalcTimeDerivatives(self, context, derivatives):
        """The compensator's adaptation (e.g. P-23) and d/dt int lambda_err = lambda_err; both
        zero on a stale reading (sensor_fault "hold"), the integral's also while clamped."""
        self._derivatives(context, derivatives)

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
        return integral_term(self.K_I, self.K_I_limit, integral_state, sig.lambda_err, sig.sensor_fault)

    def _timed(self, name: str, fn):
        """fn, timed into `stats` under `name` when profiling; fn itself otherwise."""
        return self.stats.timed(name, fn) if self.profile else fn
