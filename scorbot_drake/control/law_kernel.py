"""The compiled kernels of the hybrid law (P-17), and where in the packed vectors they read and write.

    e = theta1d - theta1,   s = edot + Lambda e,   lambda_err = lambda_d - lambda     (P-11..P-14)
    theta1r_dot = theta1d_dot + Lambda e,   theta1r_ddot = theta1d_ddot + Lambda edot
    u = f_hat + K_D L s - J_h^T (lambda_d + K_F lambda_err [+ K_I int lambda_err]) + nu   (P-17)
    (ours: the integral term clamped at +-K_I_limit, with no integration while clamped)
    nu = -J_b^T F_E                                                                    (P-24)

`law_signals` computes the inputs-only part of a sample into SIGNALS (P-11..P-14, P-24),
`law_step` the rest of (P-17) into DIAGNOSTICS; `first_not_finite` finds an input that is not
finite, `integral_term` is the force integral's clamp and `free_space_signals` the signals off
the surface (mode_switch.py). The offsets of SIGNALS and DIAGNOSTICS are module constants,
compiled into the kernels. law.py writes the same law out in plain numpy to be read, and
tests/test_law.py pins the kernels to it; hybrid.py's HybridForceController calls them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..common.arm import NUM_JOINTS, THETA1_INDEX
from ..common.layout import Layout
from ..common.ports import DIAGNOSTICS, READING, REFERENCE

THETA1 = np.array(THETA1_INDEX)
"""Positions of theta1 = (q1, q3, q4, q5) in q (kinematics.THETA1_INDEX)."""
N1 = len(THETA1_INDEX)

INPUTS = Layout(("plant_state", 2 * NUM_JOINTS), ("sensor_reading", READING.size), ("reference", REFERENCE.size))
"""The input ports, by name and size."""


SIGNALS = Layout(
    ("e", N1),
    ("edot", N1),
    ("theta1d", N1),
    ("theta1d_dot", N1),
    ("theta1d_ddot", N1),
    ("s", N1),
    ("theta1r_dot", N1),
    ("theta1r_ddot", N1),
    ("L_s", NUM_JOINTS),
    ("L_s_norm", 1),
    ("lambda_err", 1),
    ("force", 1),
    ("u_PD", NUM_JOINTS),
    ("nu", NUM_JOINTS),
    ("u_known", NUM_JOINTS),
)
"""The packed signals of a sample; its first five fields are x of (P-16)."""
SIGNALS_SIZE = SIGNALS.size
X = slice(SIGNALS.start("e"), SIGNALS["theta1d_ddot"].stop)
"""x = [e, edot, theta1d, theta1d_dot, theta1d_ddot] (P-16) within SIGNALS."""
# Where each signal lies in SIGNALS (module constants: compiled into the kernels).
_E = SIGNALS.start("e")
_ED = SIGNALS.start("edot")
_TD = SIGNALS.start("theta1d")
_TDD = SIGNALS.start("theta1d_dot")
_TDDD = SIGNALS.start("theta1d_ddot")
_S = SIGNALS.start("s")
_R = SIGNALS.start("theta1r_dot")
_RR = SIGNALS.start("theta1r_ddot")
_LS = SIGNALS.start("L_s")
_NORM = SIGNALS.start("L_s_norm")
_ERR = SIGNALS.start("lambda_err")
_FORCE = SIGNALS.start("force")
_UPD = SIGNALS.start("u_PD")
_NU = SIGNALS.start("nu")
_UK = SIGNALS.start("u_known")
_N_E = SIGNALS.size_of("e")  # the theta1 entries
# Where the law reads its inputs, from their layouts (an argument of the kernel, not a constant
# compiled into it, so that the kernel's cache can never hold an old layout).
INPUT_OFFSETS = np.array([REFERENCE.start("theta1d"), REFERENCE.start("theta1d_dot"), REFERENCE.start("theta1d_ddot"),
                           REFERENCE.start("lambda_d"), READING.start("lambda"), READING.start("F_E")])
SENSED_LAYOUT = READING.subset("lambda", "F_E")  # what the law reads of the sensor, where it lies:
SENSED = slice(READING.start("lambda"), READING.start("lambda") + SENSED_LAYOUT.size)
_LAMBDA_D = REFERENCE.start("lambda_d")
_Q_D, _QDOT_D = REFERENCE["q_d"], REFERENCE["qdot_d"]


@njit(cache=True)
def first_not_finite(x, reading, reference, sensed_start, sensed_stop):
    """0 if every input the law reads is finite, else 1, 2 or 3: the first port that is not
    (plant_state, the sensed entries of sensor_reading, reference)."""
    for v in x:
        if not np.isfinite(v):
            return 1
    for k in range(sensed_start, sensed_stop):
        if not np.isfinite(reading[k]):
            return 2
    for v in reference:
        if not np.isfinite(v):
            return 3
    return 0


@njit(cache=True)
def law_signals(x, reading, reference, at, theta1, L, J_h, J_b, Lambda, K_D, K_F, p):
    """The inputs-only part of the law into p (SIGNALS), from the plant state x = [q; qdot], the
    sensor's reading and the reference's sample (read at the offsets `at`, INPUT_OFFSETS):
    e = theta1d - theta1 (P-11), s = edot + Lambda e (P-12), theta1r_dot = theta1d_dot + Lambda e,
    theta1r_ddot = theta1d_ddot + Lambda edot, L s and ||L s||, lambda_err = lambda_d - lambda
    (P-14), the force term lambda_d + K_F lambda_err of (P-17), u_PD = K_D L s, nu = -J_b^T F_E
    (P-24), and u_known = u_PD - J_h^T force + nu (all of u but f_hat and the force integral)."""
    n = x.shape[0] // 2
    for i in range(theta1.shape[0]):
        j = theta1[i]
        td, td_dot, td_ddot = reference[at[0] + i], reference[at[1] + i], reference[at[2] + i]
        e = td - x[j]
        edot = td_dot - x[n + j]
        p[_E + i], p[_ED + i] = e, edot
        p[_TD + i], p[_TDD + i], p[_TDDD + i] = td, td_dot, td_ddot
        p[_S + i] = edot + Lambda[i] * e
        p[_R + i] = td_dot + Lambda[i] * e
        p[_RR + i] = td_ddot + Lambda[i] * edot
    norm2 = 0.0
    for r in range(n):
        L_s = 0.0
        for c in range(theta1.shape[0]):
            L_s += L[r, c] * p[_S + c]
        p[_LS + r] = L_s
        norm2 += L_s * L_s
    p[_NORM] = np.sqrt(norm2)
    lambda_d = reference[at[3]]
    lambda_err = lambda_d - reading[at[4]]
    force = lambda_d + K_F * lambda_err
    p[_ERR], p[_FORCE] = lambda_err, force
    for r in range(n):
        nu = 0.0
        for k in range(6):
            nu -= reading[at[5] + k] * J_b[k, r]
        u_PD = K_D[r] * p[_LS + r]
        p[_UPD + r], p[_NU + r] = u_PD, nu
        p[_UK + r] = u_PD - J_h[r] * force + nu


# Where each signal lies in DIAGNOSTICS (module constants: compiled into law_step).
_U = DIAGNOSTICS.start("actuation")
_DE = DIAGNOSTICS.start("e")
_DS = DIAGNOSTICS.start("s")
_DLS = DIAGNOSTICS.start("L_s")
_DNORM = DIAGNOSTICS.start("L_s_norm")
_FHAT = DIAGNOSTICS.start("f_hat")
_DUPD = DIAGNOSTICS.start("u_PD")
_UF = DIAGNOSTICS.start("u_F")
_DNU = DIAGNOSTICS.start("nu")
_DERR = DIAGNOSTICS.start("lambda_err")
_SAT = DIAGNOSTICS.start("saturated")
_FAULT = DIAGNOSTICS.start("sensor_fault")


@njit(cache=True)
def law_step(p, f_hat, J_h, integral, effort_limits, saturate, sensor_fault, out):
    """One evaluation of (P-17) into out (DIAGNOSTICS), from the signals p (SIGNALS), f_hat and
    K_I int lambda_err (0 without the integral): u = f_hat + u_known - J_h^T integral, clamped
    at the effort limits if `saturate`; u_F = J_h^T (lambda_d + K_F lambda_err + integral)."""
    n, n1 = f_hat.shape[0], _N_E  # joints, theta1 entries
    force = p[_FORCE] + integral
    for i in range(n1):
        out[_DE + i], out[_DS + i] = p[_E + i], p[_S + i]
    for r in range(n):
        u = f_hat[r] + p[_UK + r]
        if integral != 0.0:
            u = u - J_h[r] * integral
        clamped = u
        if saturate and u == u:  # a NaN passes, for the plant's checks to name it
            clamped = min(max(u, -effort_limits[r]), effort_limits[r])
        out[_U + r] = clamped
        out[_SAT + r] = 1.0 if saturate and clamped != u else 0.0
        out[_DLS + r], out[_FHAT + r] = p[_LS + r], f_hat[r]
        out[_DUPD + r], out[_DNU + r] = p[_UPD + r], p[_NU + r]
        out[_UF + r] = J_h[r] * force
    out[_DNORM], out[_DERR] = p[_NORM], p[_ERR]
    out[_FAULT] = 1.0 if sensor_fault else 0.0


def integral_term(K_I: float, K_I_limit: float, integral_state: float, lambda_err: float,
                   sensor_fault: bool) -> tuple[float, bool]:
    """(K_I int lambda_err, clamped at +-K_I_limit; whether the integral runs at this sample).
    Anti-windup: while the term is clamped it stops growing; nothing runs on a stale reading."""
    integral = K_I * integral_state
    integrate = not sensor_fault
    if K_I_limit > 0 and abs(integral) >= K_I_limit:
        integral = math.copysign(K_I_limit, integral)
        integrate = integrate and (lambda_err * integral < 0)
    return integral, integrate


def free_space_signals(p: np.ndarray, x, reference, Lambda_free) -> None:
    """Off the surface (mode_switch.py) there is no constraint and no force: in the packed signals p,
    the compensator's error L s becomes the joint-space error of the free-space law,
    s = (qdot_d - qdot) + Lambda_free (q_d - q) over all five joints, and there is no force error
    to integrate or learn from."""
    s = (reference[_QDOT_D] - x[NUM_JOINTS:]) + Lambda_free * (reference[_Q_D] - x[:NUM_JOINTS])
    p[_LS : _LS + NUM_JOINTS], p[_NORM] = s, math.sqrt(s @ s)
    p[_ERR], p[_FORCE] = 0.0, reference[_LAMBDA_D]

