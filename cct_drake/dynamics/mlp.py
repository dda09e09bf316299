"""The network of the learned nominal model: a tanh MLP with its standardisation.

:class:`MLPNetwork` holds the weights and evaluates them on batches: the increment with numpy
(:meth:`MLPNetwork.increment`), with its hand-written Jacobian
(:meth:`MLPNetwork.increment_and_jacobian`, what calibration, certificates and trajopt use),
and with torch in float64 (:meth:`MLPNetwork.torch_increment`, the reference, used in
training). The compiled one-state evaluation the RRT calls is
:func:`cct_drake.dynamics._mlp_kernel.mlp_step`; checkpoints are read and written by
:mod:`cct_drake.dynamics._checkpoint`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from cct_drake.dynamics._checkpoint import load_network_fields, save_network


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

    # ------------------------------------------------------------------ files
    def save(self, path) -> None:
        """Write a checkpoint: a JSON header and named float64 tensors."""
        save_network(self, path)

    @classmethod
    def load(cls, path) -> MLPNetwork:
        """Read a checkpoint written by :meth:`save` (no arbitrary unpickling, no torch)."""
        return cls(**load_network_fields(path))


def build_torch_mlp(sizes):
    """``Linear``/``Tanh`` layers of the given widths, in float64."""
    import torch

    layers = []
    for i, (n_in, n_out) in enumerate(itertools.pairwise(sizes)):
        if i > 0:
            layers.append(torch.nn.Tanh())
        layers.append(torch.nn.Linear(n_in, n_out, dtype=torch.float64))
    return torch.nn.Sequential(*layers)
