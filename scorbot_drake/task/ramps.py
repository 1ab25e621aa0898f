"""The quintic ramp every smooth start and stop of the task is made of.

s(u) = 10u^3 - 15u^4 + 6u^5 on u clipped to [0, 1], with s' = s'' = 0 at both ends (so C2): the
force profiles' ramps (force_profiles.py), the path's speed profile sigma(t) (config.py; SPEC
section 6) and the approach's and lift-off's heights (schedule.py).
"""

from __future__ import annotations

import numpy as np


def clip01(u):
    """u clipped to [0, 1] (a number or an array)."""
    return min(max(u, 0.0), 1.0) if isinstance(u, float) else np.clip(u, 0.0, 1.0)


def smoothstep(u):
    """The quintic smoothstep s(u) = 10u^3 - 15u^4 + 6u^5 on u clipped to [0, 1], with s', s''
    (u a number or an array)."""
    u = clip01(u)
    s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u**2 * (1.0 - u) ** 2
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return s, ds, dds
