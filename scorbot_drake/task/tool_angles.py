"""The tool's angles along a motion (SPEC section 6): the base angle q1 = atan2(y, x) of a point,
and the pitch gamma = q2 + q3 + q4 at which a tool axis is seen in the arm's pitch plane, each
with its first and second time rates, in closed form.

The pitch plane at base angle q1 is spanned by e_r = (cos q1, sin q1, 0) and e_z; an axis a
leaves it by out_of_plane = a.e_p, e_p = (-sin q1, cos q1, 0). The tool "normal" of the task
points the tool along -n, n the surface normal, so its pitch is that of a = -n.
"""

from __future__ import annotations

import numpy as np


def tool_pitch_rates(a, a_dot, a_ddot, q1, q1_dot, q1_ddot):
    """(gamma, gamma_dot, gamma_ddot, out_of_plane) of the tool axis a(t) (3, unit) seen in the
    pitch plane at base angle q1(t): one row of `tool_pitch_rates_many`."""
    rows = [np.asarray(x, float).reshape(1, 3) for x in (a, a_dot, a_ddot)]
    angles = (np.array([float(x)]) for x in (q1, q1_dot, q1_ddot))
    return tuple(float(x[0]) for x in tool_pitch_rates_many(*rows, *angles))


def tool_pitch_rates_many(a, a_dot, a_ddot, q1, q1_dot, q1_ddot):
    """(gamma, gamma_dot, gamma_ddot, out_of_plane), each (k,), of the tool axes a (k x 3, unit)
    with their rates, seen in the pitch plane at base angles q1 (k) with theirs: with
    e_r = (cos q1, sin q1, 0), e_p = (-sin q1, cos q1, 0), z = a.e_r + i a_z, gamma = arg z,
    gamma_dot = Im(z'/z), gamma_ddot = Im(z''/z - (z'/z)^2); out_of_plane = a.e_p (the sine of
    the angle by which a leaves the plane)."""
    c, s = np.cos(q1), np.sin(q1)

    def along(v):  # (v.e_r, v.e_p)
        return v[:, 0] * c + v[:, 1] * s, -v[:, 0] * s + v[:, 1] * c

    ar, ap = along(a)
    ad_r, ad_p = along(a_dot)
    add_r, _ = along(a_ddot)
    ar_dot = ad_r + q1_dot * ap
    ar_ddot = add_r + 2 * q1_dot * ad_p + q1_ddot * ap - q1_dot**2 * ar
    z = ar + 1j * a[:, 2]
    w1 = (ar_dot + 1j * a_dot[:, 2]) / z
    w2 = (ar_ddot + 1j * a_ddot[:, 2]) / z
    return np.arctan2(a[:, 2], ar), w1.imag, (w2 - w1 * w1).imag, ap


def base_angle_rates(p, p_dot, p_ddot):
    """(q1, q1_dot, q1_ddot) of q1 = atan2(y, x) along p(t) (p a 3-vector, or k x 3 with the
    results k each)."""
    p, p_dot, p_ddot = (np.asarray(v, float).T for v in (p, p_dot, p_ddot))
    x, y = p[0], p[1]
    xd, yd = p_dot[0], p_dot[1]
    r2 = x * x + y * y
    w = (x * yd - y * xd) / r2
    w_dot = (x * p_ddot[1] - y * p_ddot[0]) / r2 - 2.0 * (x * xd + y * yd) * w / r2
    return np.arctan2(y, x), w, w_dot
