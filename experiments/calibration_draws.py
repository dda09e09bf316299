"""A config's summary over several independent calibration draws: mean and spread per cell.

One calibration draw can sit low or high by chance (its coverage is a Beta variable around
``1 - α``); this runs the experiment of CONFIG with seeds ``1 .. DRAWS`` (new calibration and
test problems each time) and prints each cell's mean over the draws, then its minimum::

    python experiments/calibration_draws.py experiments/configs/dubins_deployment_matched.yaml \\
        --draws 6 --betas 0.05 0.1 --alphas 0.5 0.3 0.1

``--betas`` and ``--alphas`` shrink the run (they replace the config's); the baseline is off.
``--csv FILE`` keeps every draw's summary rows (with a ``seed`` column).
``cct-drake reproduce --draws K`` does the same for the paper's case studies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from cct_drake.config import load_config
from cct_drake.workflows.experiment import run_experiment

FIGURES = ["q", "coverage", "planner_success_rate", "task_completion_rate", "n_found"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("--draws", type=int, default=6)
    parser.add_argument("--betas", type=float, nargs="+", help="Dubins true systems to keep.")
    parser.add_argument("--alphas", type=float, nargs="+", help="levels to evaluate")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--csv", type=Path, help="also write every draw's summary rows here")
    args = parser.parse_args()
    changes = {"evaluation": {"baseline": False}}
    if args.alphas:
        changes["evaluation"]["alphas"] = args.alphas
    if args.betas:
        changes["system"] = {"betas": args.betas, "true_systems": []}
    base = load_config(args.config).updated(changes)
    summaries = []
    for seed in range(1, args.draws + 1):
        summary = run_experiment(base.updated({"seed": seed}), args.workers, progress=False)
        summaries.append(summary.summary.assign(seed=seed))
        print(f"draw {seed}/{args.draws} done", flush=True)
    frame = pd.concat(summaries, ignore_index=True)
    if args.csv:
        frame.to_csv(args.csv, index=False)
    cell = ["true_system", "score", "level"]
    grouped = frame.groupby(cell, sort=False)[FIGURES]
    print("mean over the draws:")
    print(grouped.mean().round(3).to_string())
    print("minimum over the draws:")
    print(grouped.min().round(3).to_string())


if __name__ == "__main__":
    main()
