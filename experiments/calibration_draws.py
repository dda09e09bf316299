"""A config's summary over several independent calibration draws: mean and spread per cell.

One calibration draw can sit low or high by chance (its coverage is a Beta variable around
``1 - α``); this runs the experiment of CONFIG with seeds ``1 .. DRAWS`` (new calibration and
test problems each time) and prints each cell's mean over the draws, then its minimum::

    python experiments/calibration_draws.py experiments/configs/dubins_deployment_matched.yaml \\
        --draws 6 --betas 0.05 0.1 --alphas 0.5 0.3 0.1

``--betas`` and ``--alphas`` shrink the run (they replace the config's); the baseline is off.
``--set KEY=VALUE`` changes one config key (dotted, the value read as YAML), e.g.
``--set calibration.pac_delta=0.1`` or ``--set "calibration.score=[auto]"``; with
``--first-seed 0 --draws 1`` the run is the config's own seed-0 experiment (its summary, less
the baseline). ``--csv FILE`` keeps every draw's summary rows (with a ``seed`` column), which
``guarantee_table.py FILE`` judges cell by cell. ``cct-drake reproduce --draws K`` does the
same for the paper's case studies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
import yaml

from cct_drake.config import ConfigError, load_config
from cct_drake.workflows.experiment import run_experiment

FIGURES = ["q", "coverage", "planner_success_rate", "task_completion_rate", "n_found"]


def override(text: str) -> dict:
    """``--set a.b=VALUE`` as the nested mapping ``{"a": {"b": VALUE}}`` (VALUE read as YAML)."""
    key, sep, value = text.partition("=")
    if not sep or any(not part for part in key.split(".")):
        raise argparse.ArgumentTypeError(f"{text!r}: expected KEY=VALUE, KEY dotted")
    try:
        nested = yaml.safe_load(value)
    except yaml.YAMLError:
        raise argparse.ArgumentTypeError(f"{text!r}: the value is not YAML") from None
    for part in reversed(key.split(".")):
        nested = {part: nested}
    return nested


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("--draws", type=int, default=6)
    parser.add_argument("--first-seed", type=int, default=1, help="seed of the first draw")
    parser.add_argument("--betas", type=float, nargs="+", help="Dubins true systems to keep.")
    parser.add_argument("--alphas", type=float, nargs="+", help="levels to evaluate")
    parser.add_argument("--set", type=override, action="append", default=[],
                        metavar="KEY=VALUE", help="change one config key (the value as YAML)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--csv", type=Path, help="also write every draw's summary rows here")
    args = parser.parse_args()
    changes = {"evaluation": {"baseline": False}}
    if args.alphas:
        changes["evaluation"]["alphas"] = args.alphas
    if args.betas:
        changes["system"] = {"betas": args.betas, "true_systems": []}
    try:
        base = load_config(args.config)
        for change in [*args.set, changes]:
            base = base.updated(change)
    except ConfigError as err:
        parser.error(str(err))
    summaries = []
    for n, seed in enumerate(range(args.first_seed, args.first_seed + args.draws), 1):
        summary = run_experiment(base.updated({"seed": seed}), args.workers, progress=False)
        summaries.append(summary.summary.assign(seed=seed))
        print(f"draw {n}/{args.draws} (seed {seed}) done", flush=True)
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
