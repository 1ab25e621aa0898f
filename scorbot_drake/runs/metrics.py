"""Figures of merit of a run (the paper's Section 5, SPEC section 7), from its log.

    eps_s      = sqrt( 1/n sum_k ||L s||_k^2 )     [rad/s]
    eps_lambda = sqrt( 1/n sum_k lambda_err_k^2 )  [N]

over all logged samples. Besides them: the largest |lambda_err| after the force ramp, the
largest ||W||_F, the mean T / lambda while sliding (T the tangential force, the norm of F_E's
force part; sliding: the desired speed of point D above half its largest value and lambda > 1 N),
RMS figures per lap, and after the ramps (t past both the speed and the force ramp) the RMS and
largest |lambda_err| and the tip error |p_D(q) - p_D(q_d)| (RMS and largest), point D from the
task's kinematics, with its part in the surface's tangent plane (RMS) and its mean sink along the
normal (how deep the contact lets D sit below the surface it is asked to run on). The landing:
the first contact (lambda above 0.5 N), eps_s and eps_lambda from 0.2 s after it on, and the
share of the summed squared force error the first contact's transient carries. A phased task
(task/schedule.py) adds the touchdown's figures, its peak force, overshoot and settling time,
and the lift-off's time to no force (`touchdown_figures`).
"""

from __future__ import annotations

import math

import numpy as np

from ..common.arm import NUM_JOINTS, THETA1_INDEX
from ..model.kinematics import ConstraintKinematics
from ..scenario.schema import Scenario
from ..station.sampling import control_period
from ..task.config import path_angle
from ..task.reference import TaskReference, task_plan
from ..task.schedule import Schedule


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def tip_points(log: dict, scenario: Scenario, with_normals: bool = False):
    """(p_D, p_D_d) (n x 3): point D at the logged q and at the logged q_d, in the world; with
    with_normals also the surface normal at each p_D_d."""
    kin = ConstraintKinematics.from_scenario(scenario)
    chain = kin.chain
    q, q_d = log["plant_state"][:, :5], log["reference.q_d"]
    p_D, p_D_d = chain.positions(q), chain.positions(q_d)
    if not with_normals:
        return p_D, p_D_d
    return p_D, p_D_d, np.array([kin.surface.gradient(p) for p in p_D_d]).reshape(-1, 3)


def station_errors(log: dict, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(||L s||, lambda_err) at each sample from the station's own signals: the plant state, the
    reference and the sensor (e = theta1d - theta1, s = edot + Lambda e (P-11, P-12), L at the
    logged q; lambda_err = lambda_d - lambda (P-14)). Without the hardware mode's encoders and
    holds these are the law's own signals to the bit."""
    kin = ConstraintKinematics.from_scenario(scenario)
    x = log["plant_state"]
    q, qdot = x[:, :NUM_JOINTS], x[:, NUM_JOINTS:]
    e = log["reference.theta1d"] - q[:, THETA1_INDEX]
    s = log["reference.theta1d_dot"] - qdot[:, THETA1_INDEX] + np.asarray(scenario.controller.Lambda, float) * e
    L_s = np.array([kin.evaluate(np.ascontiguousarray(qk)).L @ sk for qk, sk in zip(q, s)]).reshape(-1, NUM_JOINTS)
    return np.linalg.norm(L_s, axis=1), log["reference.lambda_d"].ravel() - log["lambda"].ravel()


def tracking_errors(log: dict, scenario: Scenario) -> tuple[np.ndarray, np.ndarray, str]:
    """(||L s||, lambda_err, where they come from): the controller's own when it logs them and
    sees the arm itself (off the hardware mode: the station's to the bit, and a phased task's
    free-space law its own), else the station's (the arm's, as its log has it). In the hardware
    mode the controller's own are what its encoders and holds gave it (metrics.json `measured`)."""
    if _own_errors(log) and not control_period(scenario) > 0:
        return log["controller.L_s_norm"].ravel(), log["controller.lambda_err"].ravel(), "controller"
    return (*station_errors(log, scenario), "station")


def _own_errors(log: dict) -> bool:
    return "controller.L_s_norm" in log and "controller.lambda_err" in log


def measured_figures(L_s_norm, lam_err, source: str) -> dict:
    """metrics.json `measured`: eps_s and eps_lambda of what the controller measured (`source`)."""
    return {"eps_s": rms(L_s_norm), "eps_lambda": rms(lam_err), "from": source}


CONTACT_FORCE = 0.5
"""The normal force [N] above which the tool counts as touching (first contact)."""
LANDING = 0.2
"""How long after the first contact its transient is counted [s]: the landing."""


def landing_figures(t, lam, L_s_norm, lam_err) -> dict:
    """The first contact (lambda above CONTACT_FORCE), eps_s and eps_lambda after the landing
    (LANDING past it), and the landing's share of the summed squared force error."""
    keys = ("first_contact_time", "eps_s_after_landing", "eps_lambda_after_landing", "landing_share_of_eps_lambda")
    touching = np.flatnonzero(lam > CONTACT_FORCE)
    if not touching.size:
        return {"figures_absent": dict.fromkeys(keys, f"no contact: lambda never rose above {CONTACT_FORCE} N")}
    t_c = float(t[touching[0]])
    after = t > t_c + LANDING
    total = float(np.sum(lam_err**2))
    out = {"first_contact_time": t_c,
           "landing_share_of_eps_lambda": float(np.sum(lam_err[~after] ** 2) / total) if total > 0 else 0.0}
    if after.any():
        out.update(eps_s_after_landing=rms(L_s_norm[after]), eps_lambda_after_landing=rms(lam_err[after]))
    else:
        out["figures_absent"] = dict.fromkeys(keys[1:3], f"the run ends within {LANDING:g} s of the first contact")
    return out


def touchdown_figures(t, lam, lam_d, plan: Schedule, contact_force: float, ramp_time: float) -> dict:
    """The touchdown, measured against its own target: the force lambda_d asks at the first contact
    (the guard's, touchdown_target_force), the touch's peak force and its excess over lambda_d in
    the landing (LANDING past the first contact), the overshoot (that excess over the target), and
    the time from the first contact until lambda stays within 10% of the first held level of
    lambda_d (its value ramp_time into the tracking) for as long as lambda_d holds that level. The
    lift-off: the time from the release's start to no force, absent if it never came (with why in
    figures_absent)."""
    out, absent = {}, {}
    touching = np.flatnonzero((lam > contact_force) & (t <= plan.t_track_end))
    if touching.size:
        k_c = touching[0]
        t_c, target = float(t[k_c]), float(lam_d[k_c])
        landing = (t >= t_c) & (t <= t_c + LANDING)
        excess = max(0.0, float(np.max(lam[landing] - lam_d[landing])))
        out.update(touchdown_time=t_c, touchdown_target_force=target,
                   touchdown_peak_force=float(np.max(lam[landing])), touchdown_excess_force=excess)
        if target > 0:
            out["touchdown_overshoot"] = excess / target
        else:
            absent["touchdown_overshoot"] = "lambda_d is 0 at the first contact: no target to measure it against"
        t_level = plan.t_touch + ramp_time
        k_level = min(int(np.searchsorted(t, t_level - 1e-9)), t.size - 1)
        level = float(lam_d[k_level])  # the first held level: the ramp's end
        moved = np.flatnonzero((t > t[k_level]) & (np.abs(lam_d - level) > 1e-9 * max(1.0, level)))
        t_hold_end = min(float(t[moved[0]]) if moved.size else math.inf, plan.t_track_end)
        hold = (t >= t_c) & (t < t_hold_end)
        off = hold & (np.abs(lam - lam_d) > 0.1 * level)
        out["touchdown_settle_time"] = (float(t[np.flatnonzero(off)[-1]]) if off.any() else t_c) - t_c
    if plan.lift > 0:  # from the release's start (lambda_d ramped down) to no force
        free = np.flatnonzero((t >= plan.t_track_end) & (lam <= 0.05))
        if free.size:
            out["liftoff_time_to_zero_force"] = float(t[free[0]] - plan.t_track_end)
        else:
            absent["liftoff_time_to_zero_force"] = "the force never fell to zero after the release began"
    if absent:
        out["figures_absent"] = absent
    return out


def compute_metrics(log: dict, scenario: Scenario) -> dict:
    """The figures of merit of a run's log (the module's docstring). A phased task (schedule.py):
    the paper's figures over its tracking phase, its time counted from the tracking's start, and
    beside them the touchdown's and the lift-off's figures."""
    plan = task_plan(scenario)
    if not plan.phased:
        return _finished(_figures(log, scenario))
    t = log["t"]
    n = t.size
    on = (t >= plan.t_touch) & (t <= plan.t_track_end)
    tracking = {k: (v[on] if isinstance(v, np.ndarray) and v.ndim and len(v) == n else v) for k, v in log.items()}
    tracking["t"] = t[on] - plan.t_touch
    m = _figures(tracking, scenario) if on.any() else {"figures_absent": dict.fromkeys(
        ("eps_s", "eps_lambda"), f"the run ends before the tracking begins (t = {plan.t_touch:.3f} s)")}
    lam, lam_d = log["lambda"].ravel(), log["reference.lambda_d"].ravel()
    absent = m.pop("figures_absent", {})
    for part in (landing_figures(t, lam, *tracking_errors(log, scenario)[:2]),
                 touchdown_figures(t, lam, lam_d, plan, CONTACT_FORCE, scenario.task.force_profile.ramp_time)):
        absent.update(part.pop("figures_absent", {}))
        m.update(part)
    m["figures_absent"] = absent
    kin = ConstraintKinematics.from_scenario(scenario)
    m["final_tip_height"] = float(kin.evaluate(np.ascontiguousarray(log["plant_state"][-1, :NUM_JOINTS])).h)
    m["tracking_phase"] = [plan.t_touch, plan.t_track_end]
    return _finished(m)


def _finished(m: dict) -> dict:
    """m without a NaN anywhere at its top level (a figure with no samples is absent, and
    figures_absent says why), and figures_absent naming only what is absent."""
    absent = dict(m.pop("figures_absent", {}))
    for key, value in list(m.items()):
        if isinstance(value, float) and math.isnan(value):
            del m[key]
            absent.setdefault(key, "the run has no samples for it")
    absent = {k: why for k, why in absent.items() if k not in m}
    if absent:
        m["figures_absent"] = absent
    return m


def _tip_and_sliding(log: dict, scenario: Scenario, task, lam, lam_err) -> tuple[dict, dict]:
    """The figures after the ramps (the force error, the tip error |p_D(q) - p_D(q_d)| and its
    parts) and T / lambda while sliding; with figures_absent's entries for those the run has no
    samples for."""
    t = log["t"]
    m, absent = {}, {}
    p_D, p_D_d, normals = tip_points(log, scenario, with_normals=True)
    e = p_D - p_D_d
    tip_error = np.linalg.norm(e, axis=1)
    e_n = np.einsum("ij,ij->i", e, normals)  # along the surface normal: the contact's sink (< 0)
    tip_error_tangential = np.linalg.norm(e - e_n[:, None] * normals, axis=1)
    speed = np.linalg.norm(np.gradient(p_D_d, t, axis=0), axis=1) if t.size > 1 else np.zeros(t.size)
    after_ramps = t > max(task.ramp_time, task.force_ramp_time)
    if after_ramps.any():
        m["rms_lambda_err_after_ramps"] = rms(lam_err[after_ramps])
        m["max_abs_lambda_err_after_ramps"] = float(np.max(np.abs(lam_err[after_ramps])))
        m["tip_error_rms_after_ramps"] = rms(tip_error[after_ramps])
        m["tip_error_max_after_ramps"] = float(np.max(tip_error[after_ramps]))
        m["tip_error_tangential_rms_after_ramps"] = rms(tip_error_tangential[after_ramps])
        m["tip_sink_mean_after_ramps"] = float(-np.mean(e_n[after_ramps]))
    else:
        for key in ("rms_lambda_err_after_ramps", "max_abs_lambda_err_after_ramps", "tip_error_rms_after_ramps",
                    "tip_error_max_after_ramps", "tip_error_tangential_rms_after_ramps", "tip_sink_mean_after_ramps"):
            absent[key] = (f"the run ends before the path's and the force's ramps do "
                           f"(t = {max(task.ramp_time, task.force_ramp_time):g} s)")
    sliding = (speed > 0.5 * speed.max()) & (lam > 1.0) if speed.size and speed.max() > 0 else np.zeros(t.size, bool)
    T = np.linalg.norm(log["F_E"][:, 3:], axis=1)
    if sliding.any():
        m["mean_T_over_lambda_sliding"] = float(np.mean(T[sliding] / lam[sliding]))
    else:
        absent["mean_T_over_lambda_sliding"] = "no sample slides in contact (D's desired speed above half its peak, lambda > 1 N)"
    return m, absent


def _figures(log: dict, scenario: Scenario) -> dict:
    t = log["t"]
    L_s_norm, lam_err, source = tracking_errors(log, scenario)
    lam = log["lambda"].ravel()
    task = scenario.task
    after_ramp = t > task.force_ramp_time
    absent = {}
    m = {
        "eps_s": rms(L_s_norm),
        "eps_lambda": rms(lam_err),
        "samples": int(t.size),
        "errors_from": source,
    }
    if control_period(scenario) > 0 and _own_errors(log):  # the hardware mode: what the controller measured
        m["measured"] = measured_figures(log["controller.L_s_norm"].ravel(), log["controller.lambda_err"].ravel(),
                                         "the controller's samples (encoders, the held sensor)")
    landing = landing_figures(t, lam, L_s_norm, lam_err)
    absent.update(landing.pop("figures_absent", {}))
    m.update(landing)
    if after_ramp.any():
        m["max_abs_lambda_err_after_ramp"] = float(np.max(np.abs(lam_err[after_ramp])))
        m["mean_lambda_err_after_ramp"] = float(np.mean(lam_err[after_ramp]))
        m["min_lambda_after_ramp"] = float(np.min(lam[after_ramp]))
    else:
        for key in ("max_abs_lambda_err_after_ramp", "mean_lambda_err_after_ramp", "min_lambda_after_ramp"):
            absent[key] = f"the run ends before the force ramp does (t = {task.force_ramp_time:g} s)"
    if "controller.compensator_state" in log and log["controller.compensator_state"].shape[1]:
        W = log["controller.compensator_state"]
        m["max_W_fro"] = float(np.max(np.linalg.norm(W, axis=1)))
        m["final_W_fro"] = float(np.linalg.norm(W[-1]))
    task = TaskReference.timed(scenario)
    tip, tip_absent = _tip_and_sliding(log, scenario, task, lam, lam_err)
    m.update(tip)
    absent.update(tip_absent)
    # Per lap (the time of lap k is when psi passes 2 pi k).
    psi = path_angle(t, task)[0]  # on the array at once
    laps = []
    for k in range(int(np.ceil(task.laps))):
        sel = (psi >= 2 * np.pi * k) & (psi < 2 * np.pi * (k + 1)) & (t > 0)
        if sel.any():
            laps.append({"lap": k + 1, "rms_L_s": rms(L_s_norm[sel]), "rms_lambda_err": rms(lam_err[sel])})
    m["laps"] = laps
    if "controller.saturated" in log:
        m["saturated_fraction"] = float(np.mean(log["controller.saturated"].any(axis=1)))
    if absent:
        m["figures_absent"] = absent
    return m
