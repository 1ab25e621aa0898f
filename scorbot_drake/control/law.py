"""The paper's law in plain numpy, written to be read: the reference the compiled kernels are
pinned to (tests/test_law.py). Nothing in the simulation calls it; law_kernel.py and networks.py
do the same work in numba (SPEC section 4; P-xx are the paper's equation numbers).

    e = theta1d - theta1,  s = edot + Lambda e,  lambda_err = lambda_d - lambda   (P-11..P-14)
    u = f_hat + K_D L s - J_h^T (lambda_d + K_F lambda_err [+ K_I int lambda_err]) + nu   (P-17)
    nu = -J_b^T F_E                                                                   (P-24)
    f_hat_j = W_j^T sigma(D_j^T x_j)                                                  (P-19)
    W_j_dot = F_W sigma_j (L s)_j - k_W F_W ||L s|| W_j                               (P-23)

Signals go by the names of law_kernel.SIGNALS and ports.DIAGNOSTICS.
"""

import numpy as np

from ..common.arm import THETA1_INDEX


def sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


def signals(q, qdot, theta1d, theta1d_dot, theta1d_ddot, lambda_d, lam, F_E, L, J_h, J_b, Lambda, K_D, K_F) -> dict:
    """What comes before f_hat (P-11..P-14), from the measured q, qdot (theta1 = q[THETA1_INDEX]),
    the reference, the sensor (lambda, F_E) and the kinematics at q (L, J_h, J_b): e (P-11), edot,
    s (P-12), theta1r_dot = theta1d_dot + Lambda e, theta1r_ddot = theta1d_ddot + Lambda edot,
    L s and ||L s||, lambda_err (P-14), force = lambda_d + K_F lambda_err, u_PD = K_D L s (P-17)
    and nu = -J_b^T F_E (P-24)."""
    theta1d, theta1d_dot, theta1d_ddot = (np.asarray(v, float) for v in (theta1d, theta1d_dot, theta1d_ddot))
    e = theta1d - np.asarray(q)[THETA1_INDEX]
    edot = theta1d_dot - np.asarray(qdot)[THETA1_INDEX]
    s = edot + Lambda * e
    L_s = L @ s
    lambda_err = lambda_d - lam
    return dict(e=e, edot=edot, s=s, theta1r_dot=theta1d_dot + Lambda * e, theta1r_ddot=theta1d_ddot + Lambda * edot,
                L_s=L_s, L_s_norm=np.linalg.norm(L_s), lambda_err=lambda_err, force=lambda_d + K_F * lambda_err,
                u_PD=K_D * L_s, nu=-(J_b.T @ F_E), J_h=np.ravel(J_h))


def force_integral(integral_state, lambda_err, K_I, K_I_limit, sensor_fault=False):
    """(ours) (K_I int lambda_err, d/dt int lambda_err): the term clamped at +-K_I_limit (if > 0);
    while clamped the integral only moves back (anti-windup); on a stale reading it stops."""
    term, rate = K_I * integral_state, (0.0 if sensor_fault else lambda_err)
    if K_I_limit > 0 and abs(term) >= K_I_limit:
        term = float(np.copysign(K_I_limit, term))
        rate = rate if lambda_err * term < 0 else 0.0
    return term, rate


def control(sig: dict, f_hat, integral=0.0, effort_limits=None) -> dict:
    """(P-17) after `signals`: u_F = J_h^T (force + K_I int lambda_err), u = f_hat + u_PD - u_F + nu,
    clamped at +-effort_limits if given (`saturated` 1 where clamped; a NaN passes, flagged)."""
    u_F = sig["J_h"] * (sig["force"] + integral)
    u = f_hat + sig["u_PD"] - u_F + sig["nu"]
    clamped = u if effort_limits is None else np.clip(u, -effort_limits, effort_limits)
    return dict(sig, f_hat=f_hat, u_F=u_F, u=clamped, saturated=(clamped != u).astype(float))


def networks(W, D, inputs, x):
    """(f_hat, sigma) of the networks (P-19): f_hat_j = W_j^T sigma_j, sigma_j = sigma(D_j^T x_j),
    x_j = [x; 1][inputs_j] (the constant 1 is entry 20, after x's 20); W, D, inputs per joint."""
    x1 = np.append(x, 1.0)
    sigma = [sigmoid(D_j.T @ x1[ix]) for D_j, ix in zip(D, inputs)]
    return np.array([W_j @ sigma_j for W_j, sigma_j in zip(W, sigma)]), sigma


def weights_dot(W, sigma, L_s, F_W, k_W):
    """(P-23), every joint's W_j_dot stacked: F_W sigma_j (L s)_j - k_W F_W ||L s|| W_j."""
    norm = np.linalg.norm(L_s)
    return np.concatenate([F_W * sigma_j * L_s_j - k_W * F_W * norm * W_j for W_j, sigma_j, L_s_j in zip(W, sigma, L_s)])
