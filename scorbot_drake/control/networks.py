"""The compiled kernels of the networks' compensators: one layer of sigmoids, the per-joint sum of
weights times basis outputs (P-19), and the weights' adaptive law (P-23).

    f_hat_j = W_j^T sigma_j                                        (P-19)
    W_j_dot = F_W sigma_j r_j - k_W F_W ||r|| W_j,   r = L s      (P-23)

with sigma_j network j's hidden outputs: the paper's sigmoids (neural.py) or the Gaussian units
of the rbf networks (compensators.py), every network's stacked, and `joint_of_neuron` the joint
of each. With the force-aware r = L s - k_lambda J_h^T lambda_err in place of L s (ours) the same
kernel is neural_force's and rbf_force's law. control/law.py writes them out in plain numpy, and
tests/test_law.py pins them to it.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def hidden_layer(x, D_x, b):
    """sigma(D_x^T x + b): the hidden outputs of every network."""
    out = b.copy()
    for i in range(x.shape[0]):
        xi = x[i]
        if xi != 0.0:
            for h in range(out.shape[0]):
                out[h] += xi * D_x[i, h]
    for h in range(out.shape[0]):
        out[h] = 1.0 / (1.0 + np.exp(-out[h]))
    return out


@njit(cache=True)
def segment_dot(W, sigma, joint_of_neuron, n_out):
    """f_hat_j = sum of W sigma over network j's neurons (P-19)."""
    out = np.zeros(n_out)
    for h in range(W.shape[0]):
        out[joint_of_neuron[h]] += W[h] * sigma[h]
    return out


@njit(cache=True)
def adaptation(W, sigma, L_s, joint_of_neuron, F_W, k_W, L_s_norm):
    """W_dot = F_W sigma (L s)_j - k_W F_W ||L s|| W, neuron by neuron (P-23)."""
    out = np.empty(W.shape[0])
    leak = k_W * L_s_norm
    for h in range(W.shape[0]):
        out[h] = F_W * (sigma[h] * L_s[joint_of_neuron[h]] - leak * W[h])
    return out
