"""The reference of the task without its phases (SPEC section 6), at many times at once.

At the times t (k), on arrays: the phase psi(t) and its rates (config.path_angle), the path point
c(psi) in the surface's (u, v) with uv_dot = c' psi_dot and uv_ddot = c'' psi_dot^2 + c' psi_ddot,
its map onto the surface p(u, v) by the chain rule, point D = p + rho n (a ball tip's centre, rho
its radius; the pad's face centre, rho = 0), the tool's pitch (tool "normal": that of -n in the
arm's pitch plane, tool_angles.py; "fixed_pitch": task.tool_pitch), the roll q5d, and the
closed-form task motion (q_d, qdot_d, qddot_d) of `TaskIK.task_motion_many` (on a level plane
with the tool "normal", the tool-down one); lambda_d is the force profile's.

One time is one row: `TaskReference.at` is this at a single time. A single time that the arrays
cannot take (off the surface's chart, D on the base's axis, out of reach) is refused with a
ScenarioError naming it.
"""

from __future__ import annotations

import math

import numpy as np

from ..common.arm import THETA1_INDEX
from ..common.checks import ScenarioError
from .config import path_angle
from .tool_angles import base_angle_rates, tool_pitch_rates_many


def tracking_samples(ref, times) -> dict[str, np.ndarray] | None:
    """The reference `ref` (a TaskReference) without its phases at the times (k), as arrays keyed
    by the fields of its samples (t, psi, p_d, q_d, ..., out_of_plane, elevation). Where the
    arrays cannot take every time, each time they refuse is taken alone, and the first that is
    refused raises, naming it; None if none is (a point at the reach's very edge, by rounding):
    the caller then takes the times one by one. A single time is never None."""
    t = np.asarray(times, float).reshape(-1)
    psi, psi_dot, psi_ddot = path_angle(t, ref.task)
    c, dc, ddc = ref.curve.at_many(psi)
    uv_dot = dc * psi_dot[:, None]
    uv_ddot = ddc * psi_dot[:, None] ** 2 + dc * psi_ddot[:, None]
    q5 = ref.roll(psi, psi_dot, psi_ddot)
    bad, D, gamma, out_of_plane, motion = _joints_many(ref, t, c, uv_dot, uv_ddot, q5)
    if motion is None:  # more than one time (a single one is refused where it fails)
        for k in np.flatnonzero(bad) if bad.any() else range(len(t)):
            tracking_samples(ref, t[k:k + 1])  # the first time refused alone raises, naming it
        return None
    q, qdot, qddot = motion
    return {"t": t, "psi": psi, "p_d": c, "q_d": q, "qdot_d": qdot, "qddot_d": qddot,
            "theta1d": q[:, THETA1_INDEX], "theta1d_dot": qdot[:, THETA1_INDEX],
            "theta1d_ddot": qddot[:, THETA1_INDEX], "lambda_d": ref.force_profile.at_many(t), "p_D_d": D[0],
            "gamma_d": gamma, "out_of_plane": out_of_plane, "elevation": np.zeros(len(t))}


def _joints_many(ref, t, uv, uv_dot, uv_ddot, q5):
    """(bad, D, gamma, out_of_plane, (q, qdot, qddot)) at the path points uv (k x 2) of the times t
    with their rates and the roll q5: point D's motion, the tool's pitch and the task motion. The
    motion is None where the arrays cannot take every point: off the surface's chart, on the
    base's axis (flagged in bad), or out of reach; a single point there is refused."""
    n = len(uv)
    bad = np.zeros(n, bool)
    surface_motion = _surface_motion(ref, t, uv, uv_dot, uv_ddot)
    if surface_motion is None:
        return bad, None, None, None, None
    p, p_dot, p_ddot = surface_motion
    tool_down = ref.task.tool == "normal" and ref.down_on_a_level_plane
    if tool_down:  # the normal constant, D on the plane offset by rho (the paper's table)
        D = (p + ref.rho * ref.surface.n, p_dot, p_ddot)
    else:
        nrm = ref.surface.normal_rates_many(p, p_dot, p_ddot)
        D = tuple(x + ref.rho * dn for x, dn in zip((p, p_dot, p_ddot), nrm))
    bad = np.hypot(D[0][:, 0], D[0][:, 1]) < 1e-6
    if bad.any():
        if n == 1:
            x, y, z = D[0][0]
            raise ScenarioError(f"reference at t = {t[0]:.3f} s: point D ({x:.4f}, {y:.4f}, {z:.4f}) m is on the "
                                "base's axis, where the base angle is undefined; move the path (task.path)")
        return bad, D, None, None, None
    if tool_down:
        pitch, out_of_plane = (np.full(n, -math.pi / 2), np.zeros(n), np.zeros(n)), np.zeros(n)
    elif ref.task.tool == "normal":
        *pitch, out_of_plane = tool_pitch_rates_many(*(-x for x in nrm), *base_angle_rates(*D))
    else:
        pitch, out_of_plane = (np.full(n, math.radians(ref.task.tool_pitch)), np.zeros(n), np.zeros(n)), np.zeros(n)
    return bad, D, pitch[0], out_of_plane, _task_motion(ref, t, D, tuple(pitch), q5, tool_down)


def _surface_motion(ref, t, uv, uv_dot, uv_ddot):
    """(p, p_dot, p_ddot) (each k x 3) of the path on the surface (`Surface.motion_many`); None
    where a point is off the surface's chart, but for a single point, which the surface's
    `motion` takes alone or refuses, named by its time."""
    motion = ref.surface.motion_many(uv, uv_dot, uv_ddot)
    if motion is None and len(t) == 1:
        try:
            motion = tuple(np.reshape(x, (1, 3)) for x in ref.surface.motion(uv[0], uv_dot[0], uv_ddot[0]))
        except ValueError as e:
            raise ScenarioError(f"reference at t = {t[0]:.3f} s: {e}{path_keys(ref)}") from None
    return motion


def path_keys(ref) -> str:
    """On a surface other than the table, the keys that put the path where it is ('; ...'), for
    a refusal: task.path's values are (u, v) in the surface's own coordinates, and a `base:`
    (the paper's, say) keeps its table's centre. '' on the table."""
    if ref.surface.kind == "table":
        return ""
    path = ref.task.path
    keys = ", ".join(f"{name}: {value}" for name, value in vars(path).items() if not name.startswith("_"))
    return (f"; the path is task.path = !{type(path).__name__} {{{keys}}}, read as (u, v) in the {ref.surface.kind}'s "
            f"own coordinates (surface: !{type(ref.scenario.surface).__name__}): set task.path for this surface, "
            "a `base:` keeps its own path (docs/scenario.md)")


def _task_motion(ref, t, D, pitch, q5, tool_down: bool):
    """(q, qdot, qddot) (each k x 5) of the task map at D's motion with the pitch and the roll
    (each a triple of k arrays); None if a point is out of reach, but for a single point, which
    is refused, named by its time and by the task's IK."""
    task = ref.kinematics.task
    if tool_down:
        motion = task.tool_down_motion_many(D[0][:, :2], D[1][:, :2], D[2][:, :2], *q5)
    else:
        motion = task.task_motion_many(*D, pitch, q5)
    if motion is None and len(t) == 1:  # the map at one point raises, naming the point
        try:
            if tool_down:
                task.tool_down_motion(D[0][0, :2], D[1][0, :2], D[2][0, :2], *(float(x[0]) for x in q5))
            else:
                task.task_motion(*(x[0] for x in D), tuple(x[0] for x in pitch), tuple(x[0] for x in q5))
        except ValueError as e:
            raise ScenarioError(f"reference at t = {t[0]:.3f} s: {e}{path_keys(ref)}") from None
    return motion
