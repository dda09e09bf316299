"""Compiled inference of the learned model: one state through the MLP, in numba.

The RRT steps one state at a time, where numpy's per-call overhead would dominate, so the
network is also evaluated here by a numba loop over a packed parameter vector
(:func:`pack_network`, the only writer of the layout :func:`mlp_step` reads). It computes the
same increments as :meth:`~cct_drake.dynamics.mlp.MLPNetwork.increment` to rounding (the
tests bound the relative difference by 1e-12), not bit for bit: that one multiplies matrices
with BLAS and uses numpy's ``tanh``, and making either path the other's would change every
plan or every calibration made with the learned model. The module holds only the kernel and
its layout, so the RRT's kernel cache (keyed by this file's source) is not renewed by edits to
the network class.
"""

from __future__ import annotations

import numba as nb
import numpy as np


def pack_network(network) -> np.ndarray:
    """The parameter vector of ``network`` (an :class:`~cct_drake.dynamics.mlp.MLPNetwork`)
    that :func:`mlp_step` reads, shape ``(p,)``.

    Layout: ``[L, sizes (L + 1), state_inputs, in_mean, in_std, out_mean, out_std, then per
    layer W^T (in x out, row-major) and b]``. The transposed layout lets the compiled loop
    accumulate every output of a layer at once.
    """
    parts = [
        [len(network.weights)], network.sizes, network.state_inputs, network.in_mean,
        network.in_std, network.out_mean, network.out_std,
    ]
    for w, b in zip(network.weights, network.biases, strict=True):
        parts += [w.T.ravel(), b]
    return np.concatenate([np.asarray(p, dtype=np.float64).ravel() for p in parts])


@nb.njit(cache=True, inline="always")
def _tanh(v):
    # exp-based tanh: ~3x faster than the libm tanh numba calls, which dominated a compiled
    # step; its absolute error stays below 3e-16, so the step's outputs keep torch's to ~1e-15.
    t = np.exp(-2.0 * abs(v))
    r = (1.0 - t) / (1.0 + t)
    return r if v >= 0 else -r


@nb.njit(cache=True)
def mlp_step(x, u, params, out):
    """``out = x + h(x, u)`` for one state, reading the network from :func:`pack_network`."""
    n_layers = int(params[0])
    sizes = params[1:n_layers + 2]
    n_in = int(sizes[0])
    n_state_in = n_in - u.shape[0]
    o = n_layers + 2
    idx = params[o:o + n_state_in]
    o += n_state_in
    in_mean = params[o:o + n_in]
    in_std = params[o + n_in:o + 2 * n_in]
    o += 2 * n_in
    n = x.shape[0]
    out_mean = params[o:o + n]
    out_std = params[o + n:o + 2 * n]
    o += 2 * n
    width = 0
    for s in sizes:
        width = max(width, int(s))
    h = np.empty(width)
    nxt = np.empty(width)
    for i in range(n_state_in):
        h[i] = (x[int(idx[i])] - in_mean[i]) / in_std[i]
    for i in range(u.shape[0]):
        k = n_state_in + i
        h[k] = (u[i] - in_mean[k]) / in_std[k]
    for layer in range(n_layers):
        a, b = int(sizes[layer]), int(sizes[layer + 1])
        wt = params[o:o + a * b]
        bias = params[o + a * b:o + a * b + b]
        o += a * b + b
        for j in range(b):
            nxt[j] = 0.0
        for i in range(a):
            hi = h[i]
            row = i * b
            for j in range(b):
                nxt[j] += wt[row + j] * hi
        last = layer == n_layers - 1
        for j in range(b):
            v = nxt[j] + bias[j]
            h[j] = v if last else _tanh(v)
    for d in range(n):
        out[d] = x[d] + (h[d] * out_std[d] + out_mean[d])
