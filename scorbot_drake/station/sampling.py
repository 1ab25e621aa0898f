"""The controller as it would run on the arm: sampled, on encoder counts, one sample late.

With `hardware.control_period` T > 0 (a multiple of the plant step, 1 ms to 100 ms: 1 kHz down
to 10 Hz), the station builder (diagram.py) puts between the plant and the controller what a
real controller has:

- `EncoderSampler`: at each sample t_k, the joint angles quantised to the encoders' counts
  (SPEC section 1: 141.89 counts per degree at the base, 113.51 at the shoulder and elbow,
  27.90 at the wrist) and the velocities by the backward difference of two quantised samples,
  optionally low-passed (first order, `velocity_cutoff`); held until the next sample;
- a zero-order hold (Drake's) on the sensor's wrench at D in D, sampled at t_k (the F/T sensor's
  own noise and low-pass are `sensor.*` of the scenario), split into lambda and F_E at the
  encoders' pose (wrench_split.py), as a real controller can only do;
- a zero-order hold on u: the torque computed from the samples of t_k is applied from t_k+1 on
  (one sample of computation delay); over the first sample the arm gets no torque;
- the reference sampled at t_k as well (ReferenceSource with lead 0).

The compensator's state (e.g. the weights) remains continuous state, integrated at the plant
step on the held inputs. This module holds the systems and the pure functions; it imports
nothing of the builder.
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..common.arm import NUM_JOINTS
from ..common.checks import config, nonneg, require, vector


@config
class HardwareConfig:
    """The controller as it would run on the arm (scorbot_drake/station/sampling.py); off by default."""

    control_period: float = 0.0
    """T [s]: sample the controller's inputs and hold its torque every T (a multiple of the plant
    step, 0.001 to 0.1); 0 is off (the controller sees the plant at every plant step)."""
    counts_per_degree: list[float] = field(default_factory=lambda: [141.89, 113.51, 113.51, 27.90, 27.90])
    """Encoder resolution of each joint (SPEC section 1); 0 for a joint: no quantisation."""
    velocity_cutoff: float = 0.0
    """First-order low-pass of the encoder velocity estimate [Hz]; 0 is off."""
    torque_noise_std: float = 0.0
    """The drive's torque measurement (a real arm's comes from motor current): Gaussian noise
    [N m] on the torque an excitation run logs as measured (`measured.tau`, ident/excite.py)
    and on the split arm's status `joint_torque` (TorqueMeasurement)."""
    torque_bias: list[float] = field(default_factory=lambda: [0.0] * NUM_JOINTS)
    """A constant error of that measurement per joint [N m]."""
    lcm_url: str = "udpm://239.255.76.67:7667?ttl=0"
    """Where the arm and the controller meet when split (`station`, `control`; wire/messages.py): an LCM
    provider URL; ttl=0 keeps the packets on this machine."""
    channel_suffix: str = ""
    """Appended to the three channels' names, so that two pairs can share one network ("_B")."""
    watchdog: float = 0.02
    """The split arm's watchdog in real time [s]: no valid command for this long (of the arm's
    clock: the wall clock less the pauses of the simulated arm's own process) and the drive stops
    safe, with zero torque and the brakes on, and the run ends failed."""
    lockstep_watchdog: float = 1.0
    """The split arm's watchdog in lockstep [s], where the arm waits for each command and nothing
    keeps a pace: it guards against a controller that is gone (killed, crashed, its link cut),
    not a slow or paused one; as long as `control`'s own --station-timeout by default."""

    def check(self, key: str = "hardware", time_step: float = 0.001) -> None:
        nonneg(self.control_period, f"{key}.control_period")
        if self.control_period > 0:
            ratio = self.control_period / time_step
            require(0.001 - 1e-12 <= self.control_period <= 0.1 and abs(ratio - round(ratio)) < 1e-9,
                    f"{key}.control_period", f"0, or a multiple of the plant step {time_step} s from 0.001 to 0.1 s",
                    self.control_period)
        vector(self.counts_per_degree, f"{key}.counts_per_degree", NUM_JOINTS, nonneg)
        nonneg(self.velocity_cutoff, f"{key}.velocity_cutoff")
        nonneg(self.torque_noise_std, f"{key}.torque_noise_std")
        vector(self.torque_bias, f"{key}.torque_bias", NUM_JOINTS)
        require(self.lcm_url.split("://")[0] in ("udpm", "memq", "file", "tcpq") and "://" in self.lcm_url,
                f"{key}.lcm_url", "an LCM URL: udpm://GROUP:PORT?ttl=N, memq://, file://, tcpq://", self.lcm_url)
        require(all(c.isalnum() or c in "_-" for c in self.channel_suffix), f"{key}.channel_suffix",
                "letters, digits, '_' and '-'", self.channel_suffix)
        require(0.001 <= self.watchdog <= 10.0, f"{key}.watchdog", "0.001 to 10 s", self.watchdog)
        require(0.001 <= self.lockstep_watchdog <= 600.0, f"{key}.lockstep_watchdog", "0.001 to 600 s",
                self.lockstep_watchdog)


def count_sizes(config: HardwareConfig) -> np.ndarray:
    """One encoder count of each joint [rad] (0 where quantisation is off)."""
    counts = np.asarray(config.counts_per_degree, float)
    return np.where(counts > 0, (math.pi / 180.0) / np.where(counts > 0, counts, 1.0), 0.0)


def quantise(q: np.ndarray, step: np.ndarray) -> np.ndarray:
    """q rounded to whole counts (joints with a step of 0 pass unchanged)."""
    return np.where(step > 0, np.round(q / np.where(step > 0, step, 1.0)) * step, q)


class EncoderSampler(LeafSystem):
    """Input `plant_state` [q; qdot] (10, the plant's). Output `plant_state` [q_k; v_k] (10):
    q_k the encoder reading of the last sample, v_k = (q_k - q_k-1) / T (low-passed if set).
    Discrete state [q_k; v_k], updated every T from t = 0; it starts at the quantised q0, at rest."""

    def __init__(self, config: HardwareConfig, q0, period: float):
        super().__init__()
        self.period = float(period)
        self.step = count_sizes(config)
        cutoff = float(config.velocity_cutoff)
        self.alpha = math.exp(-2 * math.pi * cutoff * self.period) if cutoff > 0 else 0.0
        self._in = self.DeclareVectorInputPort("plant_state", 2 * NUM_JOINTS)
        self._x = self.DeclareDiscreteState(np.concatenate([quantise(np.asarray(q0, float), self.step), np.zeros(NUM_JOINTS)]))
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._Sample)
        self.DeclareStateOutputPort("plant_state", self._x)

    def _Sample(self, context, discrete_state):
        x = context.get_discrete_state(self._x).value()
        q_prev, v_prev = x[:NUM_JOINTS], x[NUM_JOINTS:]
        q = quantise(self._in.Eval(context)[:NUM_JOINTS], self.step)
        v = (q - q_prev) / self.period
        v = self.alpha * v_prev + (1.0 - self.alpha) * v
        discrete_state.get_mutable_vector(self._x).SetFromVector(np.concatenate([q, v]))


class TorqueMeasurement:
    """The drive's torque measurement (a real arm's comes from motor current): the torque applied
    plus `hardware.torque_bias` plus Gaussian noise of `hardware.torque_noise_std`, from a
    generator of its own (seed: an int or a sequence of them)."""

    def __init__(self, config: HardwareConfig, seed):
        self.bias = np.asarray(config.torque_bias, float)
        self.std = float(config.torque_noise_std)
        self.rng = np.random.default_rng(seed)

    def __call__(self, tau) -> np.ndarray:
        """The measurement of tau (5, or rows of 5: one draw per element, in order)."""
        tau = np.asarray(tau, float)
        return tau + self.bias + (self.rng.normal(0.0, self.std, tau.shape) if self.std > 0 else 0.0)


def control_period(scenario) -> float:
    """T of the scenario's hardware mode (0: the controller sees the plant at every step)."""
    return float(scenario.hardware.control_period)


__all__ = ["EncoderSampler", "HardwareConfig", "TorqueMeasurement", "control_period", "count_sizes", "quantise"]
