"""The checks of a task's reference made before any run (SPEC section 6), and its samples
written to a file.

`validate_reference` refuses a path point out of reach or off the surface's body, a joint beyond
its URDF range or faster than its datasheet speed (URDF velocity limit), a surface normal out of
the arm's pitch plane by more than task.pitch_plane_tolerance (tool "normal"), and a constraint
singular for the dependent shoulder (|dh/dq2| < MIN_DH_DQ2), naming the time, the point and the
limit. Every check runs at once over the samples; the first sample that may fail is then checked
alone, which names what is wrong there. `write_reference` writes the validated samples to an .npz.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..common.arm import JOINT_NAMES
from ..common.checks import ScenarioError
from ..model.kinematics import MIN_DH_DQ2
from ..model.surfaces.base import solid_centre_z
from .reference import SAMPLE_KEYS, ReferenceSample, TaskReference
from .tracking import path_keys


def _where(s: ReferenceSample, surface) -> str:
    if surface.kind == "table":
        return f"reference at t = {s.t:.3f} s, tip point (x, y) = ({s.p_d[0]:.4f}, {s.p_d[1]:.4f}) m"
    p = s.p_D_d
    return (f"reference at t = {s.t:.3f} s, path point (u, v) = ({s.p_d[0]:.4f}, {s.p_d[1]:.4f}) m on the "
            f"{surface.kind}, D at (x, y, z) = ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m")


def _check_sample(s: ReferenceSample, ref: TaskReference, lower, upper, vmax) -> None:
    scenario, kin = ref.scenario, ref.kinematics
    where = _where(s, ref.surface)
    if ref.surface.off_body_many(np.asarray(s.p_d, float).reshape(1, 2))[0]:
        raise ScenarioError(f"{where}: {ref.surface.off_body_reason()}{path_keys(ref)}")
    for name in ("q_d", "qdot_d", "qddot_d"):
        if not np.all(np.isfinite(getattr(s, name))):
            raise ScenarioError(f"{where}: the desired joints are not finite ({name}): the task is singular there")
    e = kin.evaluate(s.q_d)
    if abs(e.h - s.elevation) > 1e-9:
        raise ScenarioError(f"{where}: the IK misses the surface by h = {e.h - s.elevation:.3g} m (is the URDF the "
                            "SPEC's DH arm?)")
    tol = scenario.task.pitch_plane_tolerance
    angle = math.degrees(math.asin(min(1.0, abs(s.out_of_plane))))
    if angle > tol:
        raise ScenarioError(
            f"{where}: the surface normal leaves the arm's pitch plane (the vertical plane through the "
            f"base axis and the tip) by {angle:.2f} deg, more than task.pitch_plane_tolerance = {tol} deg: "
            "the 5-axis arm cannot hold its tool normal there; use task.tool 'fixed_pitch' with a ball tip"
        )
    if abs(e.dh_dq2) < MIN_DH_DQ2:
        raise ScenarioError(
            f"{where}: the constraint is singular for the dependent shoulder joint: |dh/dq2| = "
            f"{abs(e.dh_dq2):.4f} m is below {MIN_DH_DQ2} m (the shoulder barely moves the tip along the normal)"
        )
    for i, name in enumerate(JOINT_NAMES):
        q = s.q_d[i]
        if not lower[i] <= q <= upper[i]:
            raise ScenarioError(
                f"{where}: joint '{name}' q = {q:.4f} rad ({math.degrees(q):.1f} deg) is beyond its "
                f"URDF range [{lower[i]:.4f}, {upper[i]:.4f}] rad "
                f"([{math.degrees(lower[i]):.0f}, {math.degrees(upper[i]):.0f}] deg)"
            )
    for i, name in enumerate(JOINT_NAMES):
        v = abs(s.qdot_d[i])
        if v > vmax[i] * (1 + 1e-12):
            k = scenario.task
            raise ScenarioError(
                f"{where}: joint '{name}' speed {v:.4f} rad/s ({math.degrees(v):.1f} deg/s) exceeds its "
                f"datasheet speed {vmax[i]:.4f} rad/s ({math.degrees(vmax[i]):.0f} deg/s, the URDF "
                f"velocity limit); the path is too fast (task.path = {k.path}, task.lap_period = "
                f"{ref.task.lap_period} s, task.roll_amplitude = {k.roll_amplitude} rad)"
            )


def validate_reference(
    scenario, dt: float | None = None, reference: TaskReference | None = None
) -> dict[str, np.ndarray]:
    """Samples the reference every dt (default the plant step) over its whole duration and
    refuses it (ScenarioError, a ValueError) at the first time whose point is out of reach or
    off the table, or whose joint is beyond its URDF range or faster than its URDF velocity
    limit, naming the time, the point and the limit. Returns the samples (SAMPLE_KEYS)."""
    ref = reference or TaskReference(scenario)
    kin = ref.kinematics
    plant = kin.plant
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    vmax = plant.GetVelocityUpperLimits()
    stacked = ref.stacked_every(dt)  # kept: the source's table is the same samples
    _check_table_clearance(stacked, ref)
    # Every check at once over the samples; the first sample that may fail is then checked
    # alone, which names the time, the point and the limit.
    for k in np.flatnonzero(_suspect_samples(stacked, ref, lower, upper, vmax)):
        _check_sample(ref.at(stacked["t"][k]), ref, lower, upper, vmax)
    return {key: stacked[key] for key in SAMPLE_KEYS}


def _check_table_clearance(stacked, ref: TaskReference) -> None:
    """A task on a surface other than the table: refuses a path that would put the tool into the
    table (its lowest point, D less the tip's rho, below the table's top), naming the time and the
    point; warns when the surface's solid has half of itself or more inside the table (its centre
    at or below the top), which runs but is seldom what was meant."""
    surface, scenario = ref.surface, ref.scenario
    if surface.kind == "table":
        return
    top, rho = scenario.table.top_z, scenario.tip.rho
    low = stacked["p_D_d"][:, 2] - rho
    under = np.flatnonzero(low < top - 1e-9)
    if under.size:
        k = under[0]
        p = stacked["p_D_d"][k]
        raise ScenarioError(
            f"reference at t = {stacked['t'][k]:.3f} s: the tool would go into the table: its lowest point "
            f"(D at (x, y, z) = ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m{f', less the tip radius {rho:.4f} m' if rho else ''})"
            f" is {1e3 * (top - low[k]):.1f} mm below the table's top (table.top_z = {top} m): raise the surface "
            "or keep the path off its lower part")
    centre = solid_centre_z(surface)
    if centre <= top:
        warnings.warn(f"surface: the {surface.kind}'s solid has its centre at z = {centre:.4f} m, at or below the "
                      f"table's top (table.top_z = {top} m): half of it or more is inside the table", UserWarning,
                      stacklevel=3)


def _suspect_samples(stacked, ref: TaskReference, lower, upper, vmax) -> np.ndarray:
    """A flag per sample: True where `_check_sample` may refuse it (never False where it would)."""
    scenario, kin = ref.scenario, ref.kinematics
    bad = ref.surface.off_body_many(stacked["p_d"]).copy()
    for name in ("q_d", "qdot_d", "qddot_d"):
        bad |= ~np.all(np.isfinite(stacked[name]), axis=1)
    sin_tol = math.sin(math.radians(min(90.0, scenario.task.pitch_plane_tolerance)))
    bad |= np.abs(stacked["out_of_plane"]) >= sin_tol * (1 - 1e-12)
    q, qdot = stacked["q_d"], stacked["qdot_d"]
    bad |= np.any((q < lower) | (q > upper), axis=1)
    bad |= np.any(np.abs(qdot) > vmax * (1 + 1e-12), axis=1)
    ok = np.flatnonzero(~bad)
    h, dh_dq2 = kin.h_and_dh_dq2_at(q[ok])
    bad[ok] = (np.abs(h - stacked["elevation"][ok]) > 1e-9) | (np.abs(dh_dq2) < MIN_DH_DQ2)
    return bad


def write_reference(scenario, path) -> Path:
    """Validates the reference and writes it, sampled at the plant step, to an .npz with the
    arrays of SAMPLE_KEYS (t, psi, p_d, q_d, qdot_d, qddot_d, theta1d, theta1d_dot, theta1d_ddot,
    lambda_d, p_D_d, gamma_d)."""
    samples = validate_reference(scenario)
    path = Path(path)
    np.savez(path, **samples)
    return path
