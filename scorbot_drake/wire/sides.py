"""The arm and the controller as two sides of the wire, each stepped one control period at a time.

`ArmSide` is the simulated arm: the station of one process (builder.py) with the controller's
place taken by the wire's end (arm_link.CommandPort). `ControllerSide` is the controller with
the arm behind the wire (`build_diagram(..., hardware=True)`, remote.py). The loops that carry
their samples over LCM are in arm_loop.py and controller_loop.py; here is what each does with
a sample, and why a split run in lockstep equals the run of one process to rounding:

In one process (hardware mode), at each t_k the plant steps first (its state becomes that of
t_k+1), then the discrete updates: the encoders latch the new q, the hold the new wrench, and the
torque's hold latches the controller's output from the samples held until then; the weights
integrate over [t_k, t_k+1) on the new samples. A split run does the same in two contexts, each
stopped just before t_k's updates. Sample k, stamped t_k, is what the encoders and the wrench's
hold hold then: the arm's reading of q(t_k) (sample 0: the holds' start, the quantised q0 at rest
and no wrench). The arm publishes it (`status`), advances to t_k+1 (`step`: the plant's step at
t_k runs on the torque held before, so it needs no answer yet), then waits for the command
stamped t_k and puts it on the torque's hold (`latch`), as the hold would have latched it at
t_k. The controller takes sample k as what its holds latched at t_k-1, runs on to t_k (the
weights on sample k), and answers with its output there (`answer`), which is what the torque's
hold latches at t_k in one process.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import BasicVector

from ..common.arm import NUM_JOINTS
from ..common.checks import ScenarioError
from ..runs.simulate import collect_log, prepare
from ..station.arm_link import CommandPort
from ..station.builder import build_diagram
from ..station.remote import check_split_task
from ..station.sampling import TorqueMeasurement, control_period
from ..task.reference import TaskReference
from .guard import ArmGuard


def period_count(scenario, t_end: float) -> int:
    """The number of control periods a split run of t_end lasts: t_end rounded up to a whole
    period (at least one)."""
    return max(1, math.ceil(t_end / control_period(scenario) - 1e-9))


class ArmSide:
    """The simulated arm behind the wire, stopped just before sample k's updates."""

    def __init__(self, scenario):
        T = control_period(scenario)
        try:
            check_split_task(scenario, TaskReference(scenario))
        except ValueError as e:
            raise ScenarioError(str(e)) from None
        self.scenario, self.period, self.k = scenario, T, 0
        self.port = CommandPort()
        self.station, self.context, self.simulator = prepare(scenario, self.port)
        d, c = self.station.diagram, self.context
        self._encoders = d.GetSubsystemByName("encoders")
        self._hold_wrench = d.GetSubsystemByName("hold_wrench")
        self._hold_u_context = d.GetSubsystemByName("hold_actuation").GetMyMutableContextFromRoot(c)
        self._port_context = self.port.GetMyMutableContextFromRoot(c)
        self._command = self.port.GetInputPort("command").FixValue(self._port_context, np.zeros(NUM_JOINTS))
        self._measure = TorqueMeasurement(scenario.hardware, int(scenario.sensor.seed) + 1)
        self.measured_torque = self._measure(np.zeros(NUM_JOINTS))
        """The drive's measurement of the torque it holds from now on (the status's
        `joint_torque`)."""
        self.simulator.Initialize()

    @property
    def t(self) -> float:
        return self.k * self.period

    def status(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sample k: ([q_k; v_k] that the encoders hold, the wrench at D in D that its hold holds,
        the torque the drive holds over [t_k, t_k+1) (the command latched for sample k-1), and
        its measurement)."""
        c = self.context
        state = self._encoders.GetMyContextFromRoot(c).get_discrete_state(0).CopyToVector()
        wrench = self._hold_wrench.GetMyContextFromRoot(c).get_discrete_state(0).CopyToVector()
        applied = self._hold_u_context.get_discrete_state(0).CopyToVector()
        return state, wrench, applied, self.measured_torque

    def step(self) -> None:
        """From t_k to t_k+1: the plant's step, which the command of sample k does not enter. At
        t_k the plant steps on what the torque's hold held until then while the hold latches the
        command (so a command acts from t_k+1 on, the module's docstring): the arm can step while
        the controller computes, and `latch` then puts sample k's command on the hold as if it
        had been there at t_k."""
        self.k += 1
        self.simulator.AdvanceTo(self.t)

    def latch(self, tau) -> None:
        """Sample k's command (k: the sample just stepped from) on the torque's hold, the drive's
        measurement of it taken: what the plant steps on over [t_k+1, t_k+2)."""
        tau = np.asarray(tau, float)
        self._command.GetMutableData().set_value(BasicVector(tau))
        self._hold_u_context.SetDiscreteState(tau)
        self.measured_torque = self._measure(tau)

    def brake(self) -> None:
        """The drive's safe stop: zero torque and every joint's brake on, the plant's joints
        locked (their velocities zero, their angles held). The arm is not stepped further: with
        every joint locked and the table on the world body, Drake's step fails (drake#24773), and
        a locked arm does not move anyway."""
        self.port.GetInputPort("command").FixValue(self._port_context, np.zeros(NUM_JOINTS))
        plant = self.station.plant
        plant_context = plant.GetMyMutableContextFromRoot(self.context)
        for i in plant.GetJointIndices(self.station.world.model):
            if plant.get_joint(i).num_velocities() > 0:
                plant.get_joint(i).Lock(plant_context)

    def log(self) -> dict:
        """The simulated arm's own log (its true state and force, every logged sample)."""
        return collect_log(self.station, self.context)


class ControllerSide:
    """The controller with the arm behind the wire, stopped just before sample k's updates; with
    guard, each sample and each answer checked first (guard.ArmGuard: GuardTripped)."""

    def __init__(self, scenario, controller="neural", guard: bool = True):
        self.scenario, self.period, self.k = scenario, control_period(scenario), 0
        reference = TaskReference(scenario)
        try:
            self.station = build_diagram(scenario, controller, reference=reference, hardware=True)
        except ValueError as e:
            raise ScenarioError(str(e)) from None
        self.simulator = Simulator(self.station.diagram)
        ApplySimulatorConfig(scenario.simulator, self.simulator)
        self.context = self.simulator.get_mutable_context()
        controller = self.station.controller
        set_initial_state = getattr(controller, "SetInitialState", None)
        if set_initial_state is not None:
            set_initial_state(controller.GetMyMutableContextFromRoot(self.context))
        self._controller_context = controller.GetMyContextFromRoot(self.context)
        link = self.station.diagram.GetSubsystemByName("arm_link")
        self._link_context = link.GetMyMutableContextFromRoot(self.context)
        state_in, wrench_in = link.GetInputPort("status_state"), link.GetInputPort("status_wrench_D")
        q0 = link.GetOutputPort("plant_state").Eval(link.GetMyContextFromRoot(self.context))
        # fixed once and set in place each sample (a FixValue per sample allocates a new value)
        self._state_in = state_in.FixValue(self._link_context, q0)
        self._wrench_in = wrench_in.FixValue(self._link_context, np.zeros(6))
        self._actuation = controller.GetOutputPort("actuation")
        self.guard = ArmGuard(scenario, reference, self.period) if guard else None
        self._warm_up()
        self.simulator.Initialize()

    def _warm_up(self) -> None:
        """Runs a copy of the context through a few periods, so that the kernels are loaded (or
        compiled) and every callback has run once before the first sample, not within its period."""
        scratch = Simulator(self.station.diagram, self.context.Clone())
        ApplySimulatorConfig(self.scenario.simulator, scratch)
        scratch.AdvanceTo(3 * self.period)
        self._actuation.Eval(self.station.controller.GetMyContextFromRoot(scratch.get_context()))

    def answer(self, k: int, state, wrench_D) -> np.ndarray:
        """The command for sample k (state [q_k; v_k], wrench_D at D in D): sample 0 starts the
        holds; sample k > 0 is latched at t_k-1 and the controller runs on to t_k. The answer is
        its output there. A sample that skips periods (k past the next) first runs those on the
        last sample."""
        if k < self.k:
            raise ValueError(f"sample {k} is behind the controller's {self.k}")
        state, wrench_D = np.asarray(state, float), np.asarray(wrench_D, float)
        if self.guard is not None:
            self.guard.sample(k, state, wrench_D)
        if k == 0:
            self._link_context.SetDiscreteState(0, state)
            self._link_context.SetDiscreteState(1, wrench_D)
        else:
            if k > self.k + 1:
                self.simulator.AdvanceTo((k - 1) * self.period)
            self._state_in.GetMutableData().set_value(BasicVector(state))
            self._wrench_in.GetMutableData().set_value(BasicVector(wrench_D))
            self.simulator.AdvanceTo(k * self.period)
        self.k = k
        tau = np.asarray(self._actuation.Eval(self._controller_context), float).copy()
        if self.guard is not None:
            self.guard.command(k, tau)
        return tau


__all__ = ["ArmSide", "ControllerSide", "period_count"]
