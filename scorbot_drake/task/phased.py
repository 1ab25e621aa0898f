"""The reference of a phased task (SPEC section 6; schedule.py lays the phases out in time), at
many times at once: the approach before the tracking, the tracking shifted by it, the force
released at rest at the path's end, then the lift-off.

- Approach and lift-off: point D leaves the tracking's first (last) point along the surface
  normal n there by the elevation e(t) (`approach_elevation`, `elevation`), the tool's pitch and
  roll held: the task motion of (p_D + e n, e_dot n, e_ddot n). lambda_d is the guard's
  touchdown_force in the approach and 0 in the lift-off.
- Tracking: the task without phases at tau = t - t_touch (tracking.py), its lambda_d not below
  the touchdown force during the force ramp (`from_touchdown`).
- Release: at rest at the tracking's last sample, lambda_d = lambda_end (1 - s((t - t_track_end)
  / release)), s the quintic smoothstep (ramps.py).
"""

from __future__ import annotations

import numpy as np

from ..common.arm import THETA1_INDEX
from ..common.checks import ScenarioError
from .ramps import smoothstep
from .schedule import approach_elevation, elevation
from .tracking import tracking_samples


def tracking_ends(ref) -> tuple[dict, dict]:
    """The tracking's first and last samples (one row each, as `tracking_samples` gives them),
    which the approach and the lift-off start from."""
    return tracking_samples(ref, [0.0]), tracking_samples(ref, [ref.plan.tracking])


def phased_samples(ref, times) -> dict[str, np.ndarray] | None:
    """`tracking_samples` of a phased task `ref` (a TaskReference): the tracking, the approach,
    the release and the lift-off each at once; None where the tracking's arrays cannot take its
    times (the caller then takes the times one by one)."""
    times = np.asarray(times, float).reshape(-1)
    plan = ref.plan
    on = (times >= plan.t_touch) & ((times <= plan.t_track_end) | (plan.lift == 0))
    parts = []
    if on.any():
        tracking = tracking_samples(ref, times[on] - plan.t_touch)
        if tracking is None:
            return None
        tracking["t"] = times[on]
        tracking["lambda_d"] = from_touchdown(ref, times[on] - plan.t_touch, tracking["lambda_d"])
        parts.append((on, tracking))
    start, end = ref.phase_ends
    approach, release, lift = times < plan.t_touch, ~on & (times >= plan.t_touch) & (times < plan.t_lift), \
        ~on & (times >= plan.t_lift)
    if approach.any():
        parts.append((approach, off_surface(ref, times[approach], start, approach_elevation(times[approach], ref.task),
                                            plan.touchdown_force)))
    if release.any():  # at rest at the path's end, the force ramped down
        parts.append((release, released(ref, times[release], end)))
    if lift.any():
        parts.append((lift, off_surface(ref, times[lift], end, elevation(times[lift], plan.t_lift, plan.lift,
                                                                         plan.retract_height, True), 0.0)))
    if any(part is None for _, part in parts):
        return None
    out = {}
    for key, value in start.items():
        out[key] = np.empty((len(times),) + value.shape[1:])
        for where, part in parts:
            out[key][where] = part[key]
    return out


def from_touchdown(ref, tau, lambda_d):
    """lambda_d of the tracking at its times tau, ramped from the touchdown force: during the
    force ramp it does not fall below task.touchdown_force, the force the guard holds."""
    floor = np.where(np.asarray(tau) < ref.task.force_ramp_time, ref.plan.touchdown_force, 0.0)
    return np.maximum(lambda_d, floor)


def released(ref, times, end: dict) -> dict[str, np.ndarray]:
    """The release at the times: the tracking's last sample `end` held, its lambda_d ramped down
    to 0 over the release by the smoothstep."""
    plan, k = ref.plan, len(times)
    out = {key: np.repeat(value, k, axis=0) for key, value in end.items()}
    out["t"] = np.asarray(times, float)
    out["lambda_d"] = end["lambda_d"][0] * (1.0 - smoothstep((out["t"] - plan.t_track_end) / plan.release)[0])
    return out


def off_surface(ref, times, on: dict, height, lambda_d: float) -> dict | None:
    """The samples at the times of an approach or a lift-off (the task map on arrays): D moved
    from the point of the sample `on` (one row) along the surface normal there by height =
    (e, e_dot, e_ddot) arrays, the pitch and the roll held, lambda_d given. A point out of reach
    raises, named by its time and height (None if none does alone: a point at the reach's very
    edge, by rounding)."""
    k = len(times)
    e, e_dot, e_ddot = (np.asarray(x, float).reshape(k) for x in height)
    p_D, gamma, roll = on["p_D_d"][0], on["gamma_d"][0], on["q_d"][0, 4]
    g = ref.surface.gradient(p_D)
    n = g / np.linalg.norm(g)  # the normal at D's foot (the same along the normal, for these surfaces)
    D = (p_D + e[:, None] * n, e_dot[:, None] * n, e_ddot[:, None] * n)
    hold = lambda v: (np.full(k, v), np.zeros(k), np.zeros(k))  # noqa: E731 (a held angle's triple)
    motion = ref.kinematics.task.task_motion_many(*D, hold(gamma), hold(roll))
    if motion is None:
        for i, t in enumerate(times):  # the first point out of reach alone names it
            try:
                ref.kinematics.task_motion(D[0][i], D[1][i], D[2][i], (gamma, 0.0, 0.0), (roll, 0.0, 0.0))
            except ValueError as err:
                phase = "lift-off" if t > ref.plan.t_touch else "approach"
                raise ScenarioError(f"reference at t = {t:.3f} s ({phase}, {e[i] * 1e3:.1f} mm above the surface): "
                                    f"{err}") from None
        return None
    q, qdot, qddot = motion
    rows = lambda v: np.repeat(v, k, axis=0)  # noqa: E731 (the sample's row, held)
    return {"t": np.asarray(times, float), "psi": rows(on["psi"]), "p_d": rows(on["p_d"]), "q_d": q, "qdot_d": qdot,
            "qddot_d": qddot, "theta1d": q[:, THETA1_INDEX], "theta1d_dot": qdot[:, THETA1_INDEX],
            "theta1d_ddot": qddot[:, THETA1_INDEX], "lambda_d": np.full(k, lambda_d), "p_D_d": D[0],
            "gamma_d": rows(on["gamma_d"]), "out_of_plane": rows(on["out_of_plane"]), "elevation": e}
