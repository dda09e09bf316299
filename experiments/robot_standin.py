"""A stand-in robot the package does not contain: executes ``plans.jsonl``, writes executions.

Run from the repository root::

    python experiments/robot_standin.py runs/rec/export/plans.jsonl --out runs/rec/executions.jsonl

The robot is a car driven by the plans' turn-rate commands, but not the Dubins car the
planner's model is: its steering has a dead band (``|u| <= DEAD_BAND`` does nothing, larger
commands lose the band), its wheels slip more the harder it turns (the forward speed drops by
``SLIP`` times the squared turn rate, and the car slides sideways, outwards, by
``SIDE_SLIP`` times speed times turn rate), and its heading is disturbed by a little noise.
It is simulated at ``SUBSTEPS`` times the plans' rate, and recorded as a motion-capture
system would record it: at ``RATE_HZ`` (not the plans' rate), with the heading wrapped to
``(-π, π]``, each execution a JSON line ``{"plan_id", "states", "times"}``; the package
resamples that onto the plans' grid (:mod:`cct_drake.workflows.recorded`).

:func:`execute` is the robot on the plans' own grid, for a script that judges fresh plans on
it (``experiments/recorded_guarantee.py``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np

SPEED = 1.0
DEAD_BAND = 0.015
"""Turn-rate commands up to this (rad/s) do not turn the wheels."""
SLIP = 0.1
"""Forward speed lost per (rad/s)² of turn rate."""
SIDE_SLIP = 0.03
"""Sideways slide per unit of speed and turn rate (units per rad)."""
NOISE = 0.01
"""Standard deviation of the heading-rate disturbance (rad/s per sqrt(s))."""
SUBSTEPS = 4
RATE_HZ = 25.0


def _steering(u: np.ndarray) -> np.ndarray:
    return np.sign(u) * np.maximum(np.abs(u) - DEAD_BAND, 0.0)


def simulate(controls, x_init, dt: float, rng: np.random.Generator) -> tuple[np.ndarray,
                                                                             np.ndarray]:
    """The robot's states at every sub-step ``(SUBSTEPS·T + 1, 3)`` and their times (s)."""
    controls = np.asarray(controls, dtype=float).reshape(-1)
    h = dt / SUBSTEPS
    states = [np.asarray(x_init, dtype=float)]
    x, y, theta = states[0]
    for u in np.repeat(_steering(controls), SUBSTEPS):
        speed = SPEED * (1.0 - SLIP * u * u)
        side = -SIDE_SLIP * speed * u  # outwards of the turn
        x += h * (speed * np.cos(theta) - side * np.sin(theta))
        y += h * (speed * np.sin(theta) + side * np.cos(theta))
        theta += h * u + NOISE * np.sqrt(h) * rng.standard_normal()
        states.append(np.array([x, y, theta]))
    return np.array(states), np.arange(len(states)) * h


def execute(controls, x_init, dt: float, rng: np.random.Generator) -> np.ndarray:
    """The robot's states on the plan's grid ``(T + 1, 3)`` (heading not wrapped)."""
    states, _ = simulate(controls, x_init, dt, rng)
    return states[::SUBSTEPS]


def recorded(controls, x_init, dt: float, rng: np.random.Generator) -> dict:
    """One execution as the motion-capture record gives it: ``states`` and ``times`` at
    ``RATE_HZ`` over the plan's duration, the heading wrapped."""
    states, times = simulate(controls, x_init, dt, rng)
    clock = np.arange(0.0, times[-1] + 1e-12, 1.0 / RATE_HZ)
    if clock[-1] < times[-1] - 1e-9:
        clock = np.append(clock, times[-1])  # the record runs to the plan's end
    samples = np.stack([np.interp(clock, times, states[:, i]) for i in range(3)], axis=1)
    samples[:, 2] = np.angle(np.exp(1j * samples[:, 2]))
    return {"states": samples.tolist(), "times": clock.tolist()}


def plan_rng(seed: int, plan_id: str) -> np.random.Generator:
    """The disturbance of one execution: from the run's seed and the plan's id."""
    digest = hashlib.sha256(f"{seed}:{plan_id}".encode()).digest()
    return np.random.default_rng(int.from_bytes(digest[:8], "little"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plans", type=Path, help="plans.jsonl of cct-drake export-plans")
    parser.add_argument("--out", type=Path, required=True, help="executions file (.jsonl)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.out.exists():
        raise SystemExit(f"error: --out {args.out} exists; name a new file")
    lines = []
    for text in args.plans.read_text().splitlines():
        plan = json.loads(text)
        if plan["controls"] is None:  # the planner found no plan: nothing to execute
            continue
        run = recorded(plan["controls"], plan["x_init"], plan["dt"],
                       plan_rng(args.seed, plan["plan_id"]))
        lines.append(json.dumps({"plan_id": plan["plan_id"], **run}))
    args.out.write_text("".join(line + "\n" for line in lines))
    print(f"{len(lines)} executions -> {args.out}")


if __name__ == "__main__":
    main()
