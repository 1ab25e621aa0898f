"""Contact-force profiles lambda_d(t) [N] of the task (SPEC section 6), and the configs that name
them in a scenario (`task.force_profile: !Steps {...}`).

A force profile gives lambda_d(t) and its rate, 0 before t = 0, from the quintic smoothstep
s(u) = 10u^3 - 15u^4 + 6u^5 on u clipped to [0, 1] (s' = s'' = 0 at both ends, so C2; ramps.py):

- `RampHoldProfile(F, T)`: lambda_d = F s(t / T).
- `StepsProfile(levels, times, T)`: lambda_d = F_0 s(t / T) + sum_{i >= 1} (F_i - F_{i-1}) s((t - t_i) / T).
- `SinusoidProfile(mean, amplitude, f, T)`: lambda_d = s(t / T) (mean + amplitude sin(2 pi f t)).
"""

from __future__ import annotations

import math
from dataclasses import field

import numpy as np

from ..common.checks import built, check_finite, config, positive
from .ramps import smoothstep

TWO_PI = 2.0 * math.pi


class ForceProfile:
    """A desired normal force lambda_d(t) [N], 0 before t = 0."""

    def at(self, t: float) -> tuple[float, float]:
        """(lambda_d, d lambda_d / dt) at time t; 0 before t = 0."""
        raise NotImplementedError

    def at_many(self, t: np.ndarray) -> np.ndarray:
        """lambda_d at each time of t (k,) (by default one call per time)."""
        return np.array([self.at(float(x))[0] for x in np.asarray(t, float)])


class RampHoldProfile(ForceProfile):
    """lambda_d = F s(t / T): a quintic ramp 0 -> F over [0, T], then F; rate F s'(t / T) / T."""

    def __init__(self, force: float, ramp_time: float):
        positive(force, "force")
        positive(ramp_time, "ramp_time")
        self.force, self.ramp_time = float(force), float(ramp_time)

    def at(self, t):
        s, ds, _ = smoothstep(t / self.ramp_time)
        return self.force * s, self.force * ds / self.ramp_time

    def at_many(self, t):
        return self.force * smoothstep(np.asarray(t, float) / self.ramp_time)[0]


class StepsProfile(ForceProfile):
    """lambda_d = F_0 s(t / T) + sum_{i >= 1} (F_i - F_{i-1}) s((t - t_i) / T), t_0 = 0.

    A quintic ramp 0 -> F_0 over [0, T], then at each t_i a ramp F_{i-1} -> F_i over [t_i, t_i + T];
    the ramps may touch (t_{i+1} - t_i = T) but not overlap.
    """

    def __init__(self, levels, times, ramp_time: float):
        levels, times = list(levels), list(times)
        if not levels or len(levels) != len(times):
            raise ValueError(f"levels has {len(levels)} entries and times {len(times)}: allowed equal lengths >= 1")
        for i, f in enumerate(levels):
            positive(f, f"levels[{i}]")
        for i, x in enumerate(times):
            check_finite(x, f"times[{i}]")
        positive(ramp_time, "ramp_time")
        self.levels, self.times = [float(f) for f in levels], [float(x) for x in times]
        self.ramp_time = float(ramp_time)
        if self.times[0] != 0.0:
            raise ValueError(f"times[0] = {self.times[0]!r} is out of range: allowed 0 (the first ramp starts at t = 0)")
        for i in range(len(self.times) - 1):
            gap = self.times[i + 1] - self.times[i]
            if not gap > 0.0:
                raise ValueError(f"times[{i + 1}] = {self.times[i + 1]!r} is out of range: allowed > times[{i}] = "
                                 f"{self.times[i]!r} (times must increase)")
            if gap < self.ramp_time:
                raise ValueError(f"times[{i + 1}] - times[{i}] = {gap!r} s is out of range: allowed >= ramp_time = "
                                 f"{self.ramp_time!r} s (the ramps would overlap)")
        prev = [0.0] + self.levels[:-1]
        self._jumps = [f - p for f, p in zip(self.levels, prev)]

    def at(self, t):
        T = self.ramp_time
        lam = dlam = 0.0
        for jump, ti in zip(self._jumps, self.times):
            s, ds, _ = smoothstep((t - ti) / T)
            lam += jump * s
            dlam += jump * ds / T
        return lam, dlam

    def at_many(self, t):
        t = np.asarray(t, float)
        lam = np.zeros(len(t))
        for jump, ti in zip(self._jumps, self.times):
            lam += jump * smoothstep((t - ti) / self.ramp_time)[0]
        return lam


class SinusoidProfile(ForceProfile):
    """lambda_d = s(t / T) (m + A sin(2 pi f t)), 0 <= A < m so the force never reaches 0.

    Rate s'(t / T) / T (m + A sin) + s(t / T) 2 pi f A cos(2 pi f t).
    """

    def __init__(self, mean: float, amplitude: float, frequency: float, ramp_time: float):
        positive(mean, "mean")
        check_finite(amplitude, "amplitude")
        self.mean, self.amplitude = float(mean), float(amplitude)
        if not 0.0 <= self.amplitude < self.mean:
            raise ValueError(f"amplitude = {self.amplitude!r} is out of range: allowed 0 <= amplitude < mean = "
                             f"{self.mean!r} (else the force would reach 0 and the tool lift)")
        positive(frequency, "frequency")
        positive(ramp_time, "ramp_time")
        self.frequency, self.ramp_time = float(frequency), float(ramp_time)

    def at(self, t):
        if t <= 0.0:
            return 0.0, 0.0
        s, ds, _ = smoothstep(t / self.ramp_time)
        w = TWO_PI * self.frequency
        base = self.mean + self.amplitude * math.sin(w * t)
        return s * base, ds / self.ramp_time * base + s * self.amplitude * w * math.cos(w * t)

    def at_many(self, t):
        t = np.asarray(t, float)
        s = smoothstep(t / self.ramp_time)[0]
        return np.where(t <= 0.0, 0.0, s * (self.mean + self.amplitude * np.sin(TWO_PI * self.frequency * t)))


@config
class RampHold:
    """The paper's force: a quintic ramp from 0 to `force` over `ramp_time`, then held."""

    force: float = 10.0
    """lambda_d after the ramp [N]."""
    ramp_time: float = 1.0
    """[s]"""

    def build(self, key: str = "task.force_profile") -> ForceProfile:
        return built(key, self, lambda: RampHoldProfile(self.force, self.ramp_time))


@config
class Steps:
    """Force `levels` [N], each reached by a quintic ramp over `ramp_time` starting at its time."""

    levels: list[float] = field(default_factory=lambda: [10.0])
    """[N]"""
    times: list[float] = field(default_factory=lambda: [0.0])
    """When each level's ramp starts [s]; the first is 0."""
    ramp_time: float = 1.0
    """[s]"""

    def build(self, key: str = "task.force_profile") -> ForceProfile:
        return built(key, self, lambda: StepsProfile(self.levels, self.times, self.ramp_time))


@config
class Sinusoid:
    """`mean` + `amplitude` sin(2 pi `frequency` t), ramped in over `ramp_time`."""

    mean: float = 10.0
    """[N]"""
    amplitude: float = 0.0
    """[N], below the mean (the tool would lift off)."""
    frequency: float = 0.5
    """[Hz]"""
    ramp_time: float = 1.0
    """[s]"""

    def build(self, key: str = "task.force_profile") -> ForceProfile:
        return built(key, self, lambda: SinusoidProfile(self.mean, self.amplitude, self.frequency, self.ramp_time))


FORCE_PROFILES = [RampHold, Steps, Sinusoid]
"""The force profiles by YAML tag; the first is the default. One's own: a config class with a
`ramp_time` and build(key) -> ForceProfile, added by `scenario.register_force_profile`."""
