"""Figures of merit of a run (the paper's Section 5, SPEC section 7), from its log.

    eps_s      = sqrt( 1/n sum_k ||L s||_k^2 )     [rad/s]
    eps_lambda = sqrt( 1/n sum_k lambda_err_k^2 )  [N]

over all logged samples. Besides them: the largest |lambda_err| after the force ramp, the
largest ||W||_F, the mean T / lambda while sliding (T the tangential force, the norm of F_E's
force part; sliding: the desired path speed above half its full value and lambda > 1 N), and
RMS figures per lap.
"""

from __future__ import annotations

import numpy as np

from .reference import path_angle
from .scenario import Scenario


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def compute_metrics(log: dict, scenario: Scenario) -> dict:
    t = log["t"]
    L_s_norm = log["controller.L_s_norm"].ravel()
    lam_err = log["controller.lambda_err"].ravel()
    lam = log["lambda"].ravel()
    task = scenario.task
    after_ramp = t > task.force_ramp_time
    m = {
        "eps_s": rms(L_s_norm),
        "eps_lambda": rms(lam_err),
        "max_abs_lambda_err_after_ramp": float(np.max(np.abs(lam_err[after_ramp]))) if after_ramp.any() else float("nan"),
        "mean_lambda_err_after_ramp": float(np.mean(lam_err[after_ramp])) if after_ramp.any() else float("nan"),
        "samples": int(t.size),
    }
    if "controller.compensator_state" in log and log["controller.compensator_state"].shape[1]:
        W = log["controller.compensator_state"]
        m["max_W_fro"] = float(np.max(np.linalg.norm(W, axis=1)))
        m["final_W_fro"] = float(np.linalg.norm(W[-1]))
    full_speed = 2 * np.pi / task.lap_period
    psi_dot = np.array([path_angle(ti, task)[1] for ti in t])
    sliding = (psi_dot > 0.5 * full_speed) & (lam > 1.0)
    T = np.linalg.norm(log["F_E"][:, 3:], axis=1)
    m["mean_T_over_lambda_sliding"] = float(np.mean(T[sliding] / lam[sliding])) if sliding.any() else float("nan")
    m["min_lambda_after_ramp"] = float(np.min(lam[after_ramp])) if after_ramp.any() else float("nan")
    # Per lap (the time of lap k is when psi passes 2 pi k).
    psi = np.array([path_angle(ti, task)[0] for ti in t])
    laps = []
    for k in range(int(np.ceil(task.laps))):
        sel = (psi >= 2 * np.pi * k) & (psi < 2 * np.pi * (k + 1)) & (t > 0)
        if sel.any():
            laps.append({"lap": k + 1, "rms_L_s": rms(L_s_norm[sel]), "rms_lambda_err": rms(lam_err[sel])})
    m["laps"] = laps
    if "controller.saturated" in log:
        m["saturated_fraction"] = float(np.mean(log["controller.saturated"].any(axis=1)))
    return m
