"""A learned nominal model: an MLP predicting the state increment (paper Sec. V-A (ii)).

The network ``h_φ`` maps (selected state coordinates, control) to the increment, and the model
steps as ``x̂_{t+1} = x̂_t + h_φ(x̂_t, u_t)``. Inputs are standardised and outputs
de-standardised with statistics stored alongside the weights, so a checkpoint is the whole
model. Only ``state_inputs`` feed the network: the quadrotor's dynamics do not depend on its
position, and leaving the position out spares the network learning that invariance.

Three evaluations of the same network give the same numbers (to rounding):

* :meth:`MLPNetwork.torch_increment` — torch, float64; the reference, used in training;
* :meth:`MLPNetwork.increment` / :meth:`MLPNetwork.increment_and_jacobian` — batched numpy,
  with a hand-written Jacobian (what calibration, certificates and trajopt use);
* :func:`mlp_step` — numba, one state at a time, reading the weights from a packed parameter
  vector (:meth:`MLPNetwork.packed`); the compiled RRT calls it.

Checkpoints are a ``torch.save`` of a plain dict: a JSON header string and named float64
tensors. :func:`MLPNetwork.load` reads them with numpy (:mod:`cct_drake.dynamics._checkpoint`),
which never unpickles arbitrary objects and spares an interactive solve importing torch.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numba as nb
import numpy as np

from cct_drake.dynamics._checkpoint import read_checkpoint
from cct_drake.dynamics.base import Dynamics, RRTModel, batched_identity

FORMAT = "cct_drake.increment-mlp/1"


def _float64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class MLPNetwork:
    """A tanh MLP with input/output standardisation.

    Attributes
    ----------
    state_inputs : tuple of int
        State coordinates fed to the network (followed by every control).
    weights : tuple of numpy.ndarray
        Layer matrices, ``weights[l]`` of shape ``(out_l, in_l)`` (torch's ``Linear`` layout).
    biases : tuple of numpy.ndarray
        Layer biases, ``(out_l,)``.
    in_mean, in_std : numpy.ndarray, shape (in_0,)
        Input standardisation: the first layer sees ``(z - in_mean) / in_std``.
    out_mean, out_std : numpy.ndarray, shape (n,)
        Output de-standardisation: the increment is ``y * out_std + out_mean``.
    metadata : dict
        Free-form JSON-able description (training config, validation error, ...).
    """

    state_inputs: tuple[int, ...]
    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    in_mean: np.ndarray
    in_std: np.ndarray
    out_mean: np.ndarray
    out_std: np.ndarray
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        f64 = _float64
        object.__setattr__(self, "state_inputs", tuple(int(i) for i in self.state_inputs))
        object.__setattr__(self, "weights", tuple(f64(w) for w in self.weights))
        object.__setattr__(self, "biases", tuple(f64(b) for b in self.biases))
        for name in ("in_mean", "in_std", "out_mean", "out_std"):
            object.__setattr__(self, name, f64(getattr(self, name)))
        sizes = self.sizes
        for w, b, (n_in, n_out) in zip(self.weights, self.biases, itertools.pairwise(sizes),
                                       strict=True):
            if w.shape != (n_out, n_in) or b.shape != (n_out,):
                raise ValueError(f"layer shapes {w.shape}, {b.shape} do not chain as {sizes}")
        if self.in_mean.shape != (sizes[0],) or self.in_std.shape != (sizes[0],):
            raise ValueError(f"input statistics must have shape ({sizes[0]},)")
        if self.out_mean.shape != (sizes[-1],) or self.out_std.shape != (sizes[-1],):
            raise ValueError(f"output statistics must have shape ({sizes[-1]},)")
        if np.any(self.in_std <= 0) or np.any(self.out_std <= 0):
            raise ValueError("standard deviations must be positive")

    @property
    def sizes(self) -> list[int]:
        """Widths ``[in_0, hidden..., n]`` of the layers."""
        return [self.weights[0].shape[1], *(w.shape[0] for w in self.weights)]

    @property
    def control_dim(self) -> int:
        return self.sizes[0] - len(self.state_inputs)

    # ------------------------------------------------------------------ numpy
    def _inputs(self, states, controls) -> np.ndarray:
        x = np.asarray(states, dtype=float)
        u = np.asarray(controls, dtype=float)
        z = np.concatenate([x[:, list(self.state_inputs)], u], axis=1)
        return (z - self.in_mean) / self.in_std

    def increment(self, states, controls) -> np.ndarray:
        """Predicted increments ``(B, n)`` for states ``(B, n)`` and controls ``(B, m)``."""
        h = self._inputs(states, controls)
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = np.tanh(h @ w.T + b)
        y = h @ self.weights[-1].T + self.biases[-1]
        return y * self.out_std + self.out_mean

    def increment_and_jacobian(self, states, controls):
        """Increments ``(B, n)`` and their Jacobian ``(B, n, in_0)`` w.r.t. the raw inputs.

        The input columns are the ``state_inputs`` coordinates, then the controls.
        """
        h = self._inputs(states, controls)
        # d(first pre-activation)/d(raw input): the standardisation divides each column.
        jac = np.broadcast_to(self.weights[0] / self.in_std, (h.shape[0], *self.weights[0].shape))
        for layer, (w, b) in enumerate(zip(self.weights[:-1], self.biases[:-1], strict=True)):
            if layer > 0:
                jac = np.matmul(w, jac)
            h = np.tanh(h @ w.T + b)
            jac = (1.0 - h * h)[:, :, None] * jac
        y = h @ self.weights[-1].T + self.biases[-1]
        jac = np.matmul(self.weights[-1], jac) * self.out_std[:, None]
        return y * self.out_std + self.out_mean, jac

    # ------------------------------------------------------------------ torch
    def torch_module(self):
        """A float64 ``torch.nn.Sequential`` with these weights (standardisation outside)."""
        import torch

        module = build_torch_mlp(self.sizes)
        with torch.no_grad():
            linears = [m for m in module if isinstance(m, torch.nn.Linear)]
            for lin, w, b in zip(linears, self.weights, self.biases, strict=True):
                lin.weight.copy_(torch.from_numpy(w))
                lin.bias.copy_(torch.from_numpy(b))
        return module

    def torch_increment(self, states, controls) -> np.ndarray:
        """:meth:`increment` evaluated by torch in float64 (the reference)."""
        import torch

        with torch.no_grad():
            y = self.torch_module()(torch.from_numpy(self._inputs(states, controls)))
        return y.numpy() * self.out_std + self.out_mean

    @classmethod
    def from_torch(cls, module, state_inputs, in_mean, in_std, out_mean, out_std,
                   metadata=None) -> MLPNetwork:
        """Read the weights of a module made by :func:`build_torch_mlp`."""
        import torch

        linears = [m for m in module if isinstance(m, torch.nn.Linear)]
        return cls(
            tuple(state_inputs),
            tuple(lin.weight.detach().double().numpy().copy() for lin in linears),
            tuple(lin.bias.detach().double().numpy().copy() for lin in linears),
            in_mean, in_std, out_mean, out_std, dict(metadata or {}),
        )

    # ------------------------------------------------------------------ numba
    def packed(self) -> np.ndarray:
        """The parameter vector :func:`mlp_step` reads.

        Layout: ``[L, sizes (L + 1), state_inputs, in_mean, in_std, out_mean, out_std,
        then per layer W^T (in x out, row-major) and b]``. The transposed layout lets the
        compiled loop accumulate every output of a layer at once.
        """
        sizes = self.sizes
        parts = [
            [len(self.weights)], sizes, self.state_inputs, self.in_mean, self.in_std,
            self.out_mean, self.out_std,
        ]
        for w, b in zip(self.weights, self.biases, strict=True):
            parts += [w.T.ravel(), b]
        return np.concatenate([np.asarray(p, dtype=np.float64).ravel() for p in parts])

    # ------------------------------------------------------------------ files
    def save(self, path) -> None:
        """Write a checkpoint: a JSON header and named float64 tensors."""
        import torch

        header = {"format": FORMAT, "sizes": self.sizes, "activation": "tanh",
                  "state_inputs": list(self.state_inputs), "metadata": self.metadata}
        tensors = {"in_mean": self.in_mean, "in_std": self.in_std,
                   "out_mean": self.out_mean, "out_std": self.out_std}
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            tensors[f"layer{i}.weight"], tensors[f"layer{i}.bias"] = w, b
        torch.save({"header": json.dumps(header),
                    "tensors": {k: torch.from_numpy(v.copy()) for k, v in tensors.items()}},
                   Path(path))

    @classmethod
    def load(cls, path) -> MLPNetwork:
        """Read a checkpoint written by :meth:`save` (no arbitrary unpickling, no torch)."""
        path = Path(path)
        try:
            data = read_checkpoint(path)
            header = json.loads(data["header"])
            tensors = dict(data["tensors"])
        except (ValueError, KeyError, TypeError) as err:
            raise ValueError(f"{path}: not a cct_drake MLP checkpoint ({err})") from None
        if header.get("format") != FORMAT or header.get("activation") != "tanh":
            raise ValueError(f"{path}: unsupported checkpoint format {header.get('format')!r}")
        n_layers = len(header["sizes"]) - 1
        try:
            return cls(
                tuple(header["state_inputs"]),
                tuple(tensors[f"layer{i}.weight"] for i in range(n_layers)),
                tuple(tensors[f"layer{i}.bias"] for i in range(n_layers)),
                tensors["in_mean"], tensors["in_std"], tensors["out_mean"], tensors["out_std"],
                header.get("metadata", {}),
            )
        except KeyError as err:
            raise ValueError(f"{path}: checkpoint lacks tensor {err}") from None


def build_torch_mlp(sizes):
    """``Linear``/``Tanh`` layers of the given widths, in float64."""
    import torch

    layers = []
    for i, (n_in, n_out) in enumerate(itertools.pairwise(sizes)):
        if i > 0:
            layers.append(torch.nn.Tanh())
        layers.append(torch.nn.Linear(n_in, n_out, dtype=torch.float64))
    return torch.nn.Sequential(*layers)


@nb.njit(cache=True, inline="always")
def _tanh(v):
    # exp-based tanh: ~3x faster than the libm tanh numba calls, which dominated a compiled
    # step; its absolute error stays below 3e-16, so the step's outputs keep torch's to ~1e-15.
    t = np.exp(-2.0 * abs(v))
    r = (1.0 - t) / (1.0 + t)
    return r if v >= 0 else -r


@nb.njit(cache=True)
def mlp_step(x, u, params, out):
    """``out = x + h(x, u)`` for one state, reading the network from :meth:`MLPNetwork.packed`."""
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


class LearnedModel(Dynamics):
    """A nominal model ``x̂_{t+1} = x̂_t + h_φ(x̂_t, u_t)`` with the bounds of ``base``.

    Parameters
    ----------
    network : MLPNetwork
    base : Dynamics
        A deterministic model of the same robot; it supplies the name, dimensions, ``dt``,
        bounds and the RRT's sampling and metric (its step function is not used).
    source : str, optional
        Where the network was loaded from, for result metadata.
    checkpoint_sha256 : str, optional
        SHA-256 of the checkpoint file's bytes; it identifies the model in calibrations
        (:meth:`identity`). Without it the packed parameters are hashed instead.
    """

    def __init__(self, network: MLPNetwork, base: Dynamics, source: str | None = None,
                 checkpoint_sha256: str | None = None):
        if network.sizes[-1] != base.state_dim or network.control_dim != base.control_dim:
            raise ValueError(
                f"network maps {network.sizes[0]} inputs to {network.sizes[-1]} outputs, "
                f"which does not fit {base.name} (n={base.state_dim}, m={base.control_dim})"
            )
        if any(not 0 <= i < base.state_dim for i in network.state_inputs):
            raise ValueError(f"network state_inputs {network.state_inputs} out of range")
        self.network = network
        self.base = base
        self.source = source
        self.checkpoint_sha256 = checkpoint_sha256
        self.name = base.name
        self.state_dim, self.control_dim = base.state_dim, base.control_dim
        self.dt = base.dt
        self.position_indices = base.position_indices
        self.heading_index = base.heading_index
        self.control_lower, self.control_upper = base.control_lower, base.control_upper
        self.state_lower, self.state_upper = base.state_lower, base.state_upper
        self._packed = network.packed()

    def step(self, states, controls, rng=None):
        x = np.asarray(states, dtype=float)
        return x + self.network.increment(x, controls)

    def step_with_jacobians(self, states, controls):
        x = np.asarray(states, dtype=float)
        inc, jac = self.network.increment_and_jacobian(x, controls)
        k = len(self.network.state_inputs)
        b = x.shape[0]
        dx = batched_identity(b, self.state_dim)
        dx[:, :, list(self.network.state_inputs)] += jac[:, :, :k]
        return x + inc, dx, np.ascontiguousarray(jac[:, :, k:])

    def initial_state(self, position, rng):
        return self.base.initial_state(position, rng)

    def rrt_model(self) -> RRTModel:
        return replace(self.base.rrt_model(), step=mlp_step, params=self._packed)

    def describe(self) -> dict:
        return {"name": self.name, "dt": self.dt, "model": "mlp", "sizes": self.network.sizes,
                "checkpoint": self.source, "validation": self.network.metadata.get("validation")}

    def identity(self) -> dict:
        """The network by the hash of its checkpoint's bytes (or of its parameters), and the
        bounds of its base model; not where the file happens to lie."""
        if self.checkpoint_sha256 is not None:
            digest = {"checkpoint_sha256": self.checkpoint_sha256}
        else:
            digest = {"parameters_sha256": hashlib.sha256(self._packed.tobytes()).hexdigest()}
        return {"name": self.name, "dt": self.dt, "model": "mlp", "sizes": self.network.sizes,
                **digest, "base": self.base.identity()}
