"""The task's reference as a Drake source system (SPEC section 6): `ReferenceSource`, its samples
on output ports, looked up in a table computed once per run.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.ports import REFERENCE
from .reference import ReferenceSample, TaskReference


def pack(sample: ReferenceSample) -> np.ndarray:
    """One sample as the packed vector of REFERENCE."""
    return REFERENCE.pack(**{name: getattr(sample, name) for name in REFERENCE.names})


class ReferenceSource(LeafSystem):
    """The reference as a Drake source, a function of time only (no input).

    Output `samples` (28, the layout REFERENCE): theta1d, theta1d_dot, theta1d_ddot (4),
           lambda_d (1), q_d, qdot_d, qddot_d (5); what the controller and the logger read.
    Outputs `theta1d`, ..., `qddot_d`: the same signals one by one (slices of `samples`,
           computed only when something reads them).
    Add it as `builder.AddNamedSystem("reference", ReferenceSource(scenario, period=h))`.

    period = 0: the outputs are the reference at the context's time.
    period = h > 0 (the plant step; what the diagram uses): the reference is sampled as the
    discrete plant is. The outputs hold the sample of t = k h: k = 0 at the start, and the update
    at t_k = k h sets k + 1. Over [t_k, t_k+1), while the plant's state is already the one of
    t_k+1 (its update at t_k produced it), the controller thus sees the reference of t_k+1 beside
    it, and at the plant's update at t_k+1 the reference of t_k+1 too. Over a step the outputs do
    not change, so what depends on them (the controller's signals) is computed once per step, not
    at every integrator stage. With lead = 0 (the hardware mode, where the controller's inputs are
    held samples of t_k) the update at t_k puts the reference of t_k itself. The samples k h over
    the task are computed once, when the system is built, and looked up; `samples` is then a
    state output port, and the whole source costs one small update per plant step.
    """

    def __init__(self, scenario, reference: TaskReference | None = None, period: float = 0.0, lead: int = 1):
        super().__init__()
        self._reference = reference or TaskReference(scenario)
        self.period = float(period)
        self.lead = int(lead)
        if not (math.isfinite(self.period) and self.period >= 0):
            raise ValueError(f"period = {period!r} is out of range: allowed a number >= 0")
        if self.period > 0:
            stacked = self._reference.stacked_every(self.period)
            n = len(stacked["t"])
            self._table = np.hstack([np.asarray(stacked[name], float).reshape(n, -1) for name in REFERENCE.names])
            self._table.flags.writeable = False
            self._k = self.DeclareDiscreteState(1)  # k, the sample on the output
            self._samples_state = self.DeclareDiscreteState(self._table[0])
            self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._Advance)
            source = {self.discrete_state_ticket(self._samples_state)}
        else:
            self._table = None
            source = {self.time_ticket()}
        for name, size in REFERENCE:  # the named signals, then the packed one (the ports' order)
            self.DeclareVectorOutputPort(name=name, size=size, calc=self._slice_of_samples(REFERENCE[name]),
                                         prerequisites_of_calc=source)
        if self.period > 0:
            self._samples = self.DeclareStateOutputPort("samples", self._samples_state)
        else:
            self._samples = self.DeclareVectorOutputPort(name="samples", size=REFERENCE.size, calc=self._CalcSamples,
                                                         prerequisites_of_calc=source)

    @property
    def reference(self) -> TaskReference:
        return self._reference

    def sample(self, k: int) -> np.ndarray:
        """The packed sample of t = k h (at rest past the task's end)."""
        if 0 <= k < len(self._table):
            return self._table[k]
        return pack(self._reference.at(k * self.period))

    def sample_time(self, context) -> float:
        """The time of the sample on the outputs (context: this source's own, or the root
        context of a diagram that holds it)."""
        try:
            self.ValidateContext(context)
        except RuntimeError:
            context = self.GetMyContextFromRoot(context)
        if self.period > 0:
            return context.get_discrete_state(self._k).GetAtIndex(0) * self.period
        return context.get_time()

    def _Advance(self, context, discrete_state):
        k = round(context.get_time() / self.period) + self.lead
        discrete_state.set_value(self._k, np.array([float(k)]))
        discrete_state.set_value(self._samples_state, self.sample(k))

    def _CalcSamples(self, context, output: BasicVector):
        output.SetFromVector(pack(self._reference.at(context.get_time())))

    def _slice_of_samples(self, entries: slice):
        def calc(context, output: BasicVector):
            output.SetFromVector(self._samples.Eval(context)[entries])

        return calc
