"""How the quadrotor's disturbance alone moves the true system away from its plan.

From hover with zero controls, the noiseless nominal model stays put and the stochastic true
system (the paper's N(0, 1) accelerations clipped to ±3) drifts. For several Δt this prints
the 0.9-quantile over 2,000 draws of the largest full-state, position and velocity deviation up
to T = 0.5 .. 2.5 s, their growth exponents in T between 2 and 2.5 s, and the full-state
quantile at 2.5 s over sqrt(Δt)·T^2.5::

    python experiments/noise_scaling.py
"""

from __future__ import annotations

import numpy as np

from cct_drake.dynamics import PlanarQuadrotor, QuadrotorParams

HORIZONS = (0.5, 1.0, 1.5, 2.0, 2.5)
DRAWS = 2000


def deviations(dt: float, rng: np.random.Generator) -> np.ndarray:
    """``(len(HORIZONS), 3)``: q0.9 of the max full-state, position, velocity deviation."""
    true = PlanarQuadrotor(QuadrotorParams(dt=dt, stochastic=True))
    states = np.zeros((DRAWS, 6))
    worst = np.zeros((DRAWS, 3))
    out = {}
    for k in range(1, round(HORIZONS[-1] / dt) + 1):
        states = true.step(states, np.zeros((DRAWS, 2)), rng)
        parts = (states, states[:, :2], states[:, 3:5])
        worst = np.maximum(worst, np.stack([np.linalg.norm(p, axis=1) for p in parts], axis=1))
        for horizon in HORIZONS:
            if abs(k * dt - horizon) < dt / 2:
                out[horizon] = np.quantile(worst, 0.9, axis=0)
    return np.array([out[h] for h in HORIZONS])


def main() -> None:
    rng = np.random.default_rng(0)
    for dt in (0.01, 0.005, 0.0025, 0.001):
        q = deviations(dt, rng)
        late = np.log(q[-1] / q[-2]) / np.log(HORIZONS[-1] / HORIZONS[-2])
        print(f"dt = {dt}: q0.9 full-state {np.round(q[:, 0], 3).tolist()}, position "
              f"{np.round(q[:, 1], 3).tolist()}, velocity {np.round(q[:, 2], 3).tolist()}; "
              f"exponent in T at 2-2.5 s: full {late[0]:.2f}, position {late[1]:.2f}, "
              f"velocity {late[2]:.2f}; full / (sqrt(dt) T^2.5) at 2.5 s: "
              f"{q[-1, 0] / (np.sqrt(dt) * HORIZONS[-1] ** 2.5):.2f}")


if __name__ == "__main__":
    main()
