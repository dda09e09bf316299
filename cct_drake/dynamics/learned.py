"""A learned nominal model: an MLP predicting the state increment (paper Sec. V-A (ii)).

The network ``h_φ`` maps (selected state coordinates, control) to the increment, and the model
steps as ``x̂_{t+1} = x̂_t + h_φ(x̂_t, u_t)``. Inputs are standardised and outputs
de-standardised with statistics stored alongside the weights, so a checkpoint is the whole
model. Only ``state_inputs`` feed the network: the quadrotor's dynamics do not depend on its
position, and leaving the position out spares the network learning that invariance.

The model's parts live one per module: the network, its numpy and torch evaluations and its
Jacobian (:mod:`cct_drake.dynamics.mlp`); its compiled one-state evaluation for the RRT
(:mod:`cct_drake.dynamics._mlp_kernel`); checkpoint files (:mod:`cct_drake.dynamics._checkpoint`).
Three evaluations of the same network give the same numbers (to rounding):

* :meth:`MLPNetwork.torch_increment` — torch, float64; the reference, used in training;
* :meth:`MLPNetwork.increment` / :meth:`MLPNetwork.increment_and_jacobian` — batched numpy,
  with a hand-written Jacobian (what calibration, certificates and trajopt use);
* :func:`~cct_drake.dynamics._mlp_kernel.mlp_step` — numba, one state at a time; the compiled
  RRT calls it (:meth:`LearnedModel.compiled_step`).
"""

from __future__ import annotations

import hashlib

import numpy as np

from cct_drake.dynamics._mlp_kernel import mlp_step, pack_network
from cct_drake.dynamics.base import CompiledStep, Dynamics, batched_identity
from cct_drake.dynamics.mlp import MLPNetwork

__all__ = ["LearnedModel"]


class LearnedModel(Dynamics):
    """A nominal model ``x̂_{t+1} = x̂_t + h_φ(x̂_t, u_t)`` with the bounds of ``base``.

    Parameters
    ----------
    network : MLPNetwork
    base : Dynamics
        A deterministic model of the same robot; it supplies the name, dimensions, ``dt``,
        bounds, angle coordinates and distance weights (its step function is not used).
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
        self.angle_indices, self.distance_weights = base.angle_indices, base.distance_weights
        self.state_names, self.control_names = base.state_names, base.control_names
        self.control_lower, self.control_upper = base.control_lower, base.control_upper
        self.state_lower, self.state_upper = base.state_lower, base.state_upper
        self._compiled = CompiledStep(mlp_step, pack_network(network))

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

    def compiled_step(self) -> CompiledStep:
        return self._compiled

    def describe(self) -> dict:
        return {"name": self.name, "dt": self.dt, "model": "mlp", "sizes": self.network.sizes,
                "checkpoint": self.source, "validation": self.network.metadata.get("validation")}

    def identity(self) -> dict:
        """The network by the hash of its checkpoint's bytes (or of its parameters), and the
        bounds of its base model; not where the file happens to lie."""
        if self.checkpoint_sha256 is not None:
            digest = {"checkpoint_sha256": self.checkpoint_sha256}
        else:
            packed = self._compiled.params.tobytes()
            digest = {"parameters_sha256": hashlib.sha256(packed).hexdigest()}
        return {"name": self.name, "dt": self.dt, "model": "mlp", "sizes": self.network.sizes,
                **digest, "base": self.base.identity()}
