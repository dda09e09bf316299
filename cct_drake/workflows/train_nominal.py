"""Learning the quadrotor's nominal model ``h_φ`` from noiseless trajectories (Sec. V-A (ii)).

Data: ``n_trajectories`` rollouts of the noiseless dynamics, each from a state drawn uniformly
within the state bounds, under random controls (uniform in the bounds) held for a random
number of steps as the RRT does; a trajectory ends at the first state outside the bounds, since
the planners never step from such states. Whole trajectories are split into training and
validation sets, so validation states are held out. Training: Adam on the mean squared error of
the standardised increments with a cosine learning-rate decay, in float32 on one thread with
``torch.manual_seed(seed)``, so retraining from the same config gives the same network.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from cct_drake.config import TrainConfig
from cct_drake.dynamics import MLPNetwork, PlanarQuadrotor
from cct_drake.dynamics.mlp import build_torch_mlp
from cct_drake.dynamics.quadrotor_system import quadrotor_params


@dataclass(frozen=True, eq=False)
class TransitionData:
    """Transitions ``x -> x_next`` under ``u``: arrays ``(N, n)``, ``(N, m)``, ``(N, n)``."""

    states: np.ndarray
    controls: np.ndarray
    next_states: np.ndarray

    def __len__(self) -> int:
        return len(self.states)


def generate_transitions(dynamics: PlanarQuadrotor, n_trajectories: int, steps: int,
                         hold_steps: tuple[int, int], rng: np.random.Generator):
    """Per-trajectory transitions of the noiseless dynamics (see the module docstring).

    Returns
    -------
    list of TransitionData
        One entry per trajectory (possibly empty when its first step leaves the bounds).
    """
    lo, hi = dynamics.state_lower.copy(), dynamics.state_upper.copy()
    lo[list(dynamics.position_indices)] = 0.0
    hi[list(dynamics.position_indices)] = 0.0
    x0 = rng.uniform(lo, hi, size=(n_trajectories, dynamics.state_dim))
    controls = np.empty((n_trajectories, steps, dynamics.control_dim))
    for k in range(n_trajectories):
        t = 0
        while t < steps:
            hold = int(rng.integers(hold_steps[0], hold_steps[1] + 1))
            controls[k, t:t + hold] = rng.uniform(dynamics.control_lower, dynamics.control_upper)
            t += hold
    states = dynamics.rollout(x0, controls)
    inside = np.all((states >= dynamics.state_lower) & (states <= dynamics.state_upper), axis=2)
    trajectories = []
    for k in range(n_trajectories):
        # Transitions up to (and including the one into) the first out-of-bounds state.
        out = np.flatnonzero(~inside[k, 1:])
        end = out[0] + 1 if out.size else steps
        trajectories.append(TransitionData(states[k, :end], controls[k, :end],
                                           states[k, 1:end + 1]))
    return trajectories


def _stack(parts: list[TransitionData]) -> TransitionData:
    return TransitionData(*(np.concatenate([getattr(p, f) for p in parts])
                            for f in ("states", "controls", "next_states")))


def validation_errors(network: MLPNetwork, data: TransitionData) -> dict:
    """Errors of the predicted increments on ``data``, per state coordinate.

    ``rmse`` and ``max_abs`` are in state units per step; ``relative_rmse`` divides the RMSE
    by the standard deviation of the true increment.
    """
    true_inc = data.next_states - data.states
    err = network.increment(data.states, data.controls) - true_inc
    rmse = np.sqrt(np.mean(err**2, axis=0))
    return {
        "n_transitions": len(data),
        "rmse": rmse.tolist(),
        "max_abs": np.max(np.abs(err), axis=0).tolist(),
        "relative_rmse": (rmse / np.maximum(true_inc.std(axis=0), 1e-12)).tolist(),
    }


def train_nominal(config: TrainConfig, progress: bool = True) -> MLPNetwork:
    """Generate data, train ``h_φ`` and return it with its validation errors in the metadata."""
    start = time.perf_counter()
    dynamics = PlanarQuadrotor(quadrotor_params(config.system, stochastic=False))
    if any(not 0 <= i < dynamics.state_dim for i in config.network.state_inputs):
        raise ValueError(f"network.state_inputs: indices must lie in [0, {dynamics.state_dim})")
    train, val = _split_transitions(config, dynamics)
    idx = list(config.network.state_inputs)
    inputs = np.concatenate([train.states[:, idx], train.controls], axis=1)
    targets = train.next_states - train.states
    in_mean, in_std = inputs.mean(axis=0), inputs.std(axis=0)
    out_mean, out_std = targets.mean(axis=0), targets.std(axis=0)
    module = _fit(config, (inputs - in_mean) / in_std, (targets - out_mean) / out_std, progress)
    network = MLPNetwork.from_torch(module, idx, in_mean, in_std, out_mean, out_std)
    metadata = {
        "system": asdict(config.system),
        "train_config": config.model_dump(mode="json"),
        "n_train_transitions": len(train),
        "validation": validation_errors(network, val),
        "training_time_s": round(time.perf_counter() - start, 1),
    }
    return replace(network, metadata=metadata)


def _split_transitions(config: TrainConfig, dynamics: PlanarQuadrotor):
    """The training and validation transitions of ``config.data``, split by whole trajectory
    (drawn from ``config.seed``)."""
    rng = np.random.default_rng(config.seed)
    d = config.data
    trajectories = generate_transitions(dynamics, d.n_trajectories, d.steps_per_trajectory,
                                        tuple(d.hold_steps), rng)
    order = rng.permutation(len(trajectories))
    n_val = max(1, round(d.validation_fraction * len(trajectories)))
    val = _stack([trajectories[i] for i in order[:n_val]])
    train = _stack([trajectories[i] for i in order[n_val:]])
    if len(train) == 0 or len(val) == 0:
        raise ValueError("data: no transitions stay within the state bounds")
    return train, val


def _fit(config: TrainConfig, inputs: np.ndarray, targets: np.ndarray, progress: bool):
    """The torch MLP fitted to the standardised ``inputs`` ``(N, in)`` and increments
    ``targets`` ``(N, n)`` as ``config.training`` says (see the module docstring)."""
    import torch

    sizes = [inputs.shape[1], *config.network.hidden, targets.shape[1]]
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # one thread: reproducible sums, and fair to other processes
    try:
        torch.manual_seed(config.seed)
        module = build_torch_mlp(sizes).float()
        x = torch.from_numpy(inputs.astype(np.float32))
        y = torch.from_numpy(targets.astype(np.float32))
        opt = config.training
        optimizer = torch.optim.Adam(module.parameters(), lr=opt.learning_rate)
        batches = -(-len(x) // opt.batch_size)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(
            optimizer, T_max=opt.epochs * batches, eta_min=opt.final_learning_rate
        )
        generator = torch.Generator().manual_seed(config.seed)
        for epoch in range(opt.epochs):
            perm = torch.randperm(len(x), generator=generator)
            total = 0.0
            for b in range(batches):
                sel = perm[b * opt.batch_size:(b + 1) * opt.batch_size]
                loss = torch.mean((module(x[sel]) - y[sel]) ** 2)
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                schedule.step()
                total += loss.item() * len(sel)
            if progress and (epoch + 1) % max(1, opt.epochs // 10) == 0:
                print(f"epoch {epoch + 1}/{opt.epochs}: train mse {total / len(x):.3e}")
    finally:
        torch.set_num_threads(threads)
    return module
