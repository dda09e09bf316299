"""Result-table regression check: run a fixed suite of small configs, compare two runs.

A refactoring step must leave every result table identical (timing columns aside); a change
of definition is its own commit with its before/after tables. Run this before and after::

    python experiments/check_tables.py run --out /tmp/tables_before     # on the old commit
    python experiments/check_tables.py run --out /tmp/tables_after      # on the new one
    python experiments/check_tables.py compare /tmp/tables_before /tmp/tables_after

``run`` executes :data:`SUITE` (every shipped score, the three planners, both case studies,
a polygon map, closed-loop execution and the deployment-matched method, shrunk to a few
minutes on 2 cores) and writes each table as CSV under ``OUT/<case>/``
with the timing columns dropped, plus the calibration scores. ``compare`` prints, per table,
``identical`` or the first differing cells, and exits 1 when any table differs (columns that
exist on one side only are listed, not counted as a difference, so that a step that *adds* a
column still compares the rest).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent
CONFIGS = ROOT / "configs"

SUITE = {
    "dubins_quick": ("experiment", "dubins_quick.yaml", {}),
    "dubins_scores": ("experiment", "dubins_scores.yaml",
                      {"calibration": {"n_problems": 40}, "evaluation": {"n_problems": 20}}),
    "compare": ("compare", "compare_planners.yaml",
                {"calibration": {"n_problems": 20}, "evaluation": {"n_problems": 6}}),
    "quadrotor": ("experiment", "quadrotor_quick.yaml",
                  {"calibration": {"n_problems": 10},
                   "evaluation": {"n_problems": 6, "alphas": [0.5, 0.1]}}),
    "map": ("experiment", "map_corridor.yaml",
            {"calibration": {"n_problems": 20}, "evaluation": {"n_problems": 10}}),
    "closed_loop": ("experiment", "dubins_mismatches_closed_loop.yaml",
                    {"calibration": {"n_problems": 20},
                     "evaluation": {"n_problems": 10, "alphas": [0.5, 0.1]}}),
    "matched": ("experiment", "dubins_deployment_matched.yaml",
                {"system": {"betas": [0.05, 0.2]}, "calibration": {"n_problems": 20},
                 "evaluation": {"n_problems": 10, "alphas": [0.5, 0.1]}}),
}
"""case -> (command, config file, overrides merged into the config)."""


def _timing(column: str) -> bool:
    return "time" in column


def _write(frame: pd.DataFrame, path: Path) -> None:
    frame.drop(columns=[c for c in frame.columns if _timing(c)]).to_csv(path, index=False)


def _scores(calibration):
    """A calibration's scores for ``calibrations.json``: its scores, or for one made by level
    (deployment-matched, ``auto``) each calibrated level's, under that level's ``alpha``."""
    if hasattr(calibration, "scores"):  # a calibration, or one deployment-matched level
        return calibration.scores.tolist()
    return {f"{alpha:g}": _scores(level) for alpha, level in sorted(calibration.levels.items())}


def run(out: Path, workers: int | None) -> None:
    from cct_drake.config import load_config

    out.mkdir(parents=True, exist_ok=True)
    for case, (command, filename, overrides) in SUITE.items():
        config = load_config(CONFIGS / filename).updated(overrides)
        folder = out / case
        folder.mkdir(exist_ok=True)
        if command == "experiment":
            from cct_drake.workflows.experiment import run_experiment

            result = run_experiment(config, workers, progress=False)
            tables = {"results": result.results, "summary": result.summary}
        else:
            from cct_drake.workflows.compare import run_comparison

            result = run_comparison(config, workers, progress=False)
            tables = {"results": result.results, "compare": result.summary}
        for name, frame in tables.items():
            _write(frame, folder / f"{name}.csv")
        scores = {label: _scores(cal) for label, cal in result.calibrations.items()}
        (folder / "calibrations.json").write_text(json.dumps(scores, indent=1, sort_keys=True))
        print(f"{case}: {', '.join(tables)} -> {folder}", flush=True)


def _compare_frames(a: pd.DataFrame, b: pd.DataFrame) -> list[str]:
    notes = []
    only = sorted(set(a.columns) ^ set(b.columns))
    if only:
        notes.append(f"columns on one side only (not compared): {only}")
    common = [c for c in a.columns if c in b.columns]
    if len(a) != len(b):
        return [*notes, f"DIFFERENT: {len(a)} rows vs {len(b)}"]
    a, b = a[common].reset_index(drop=True), b[common].reset_index(drop=True)
    diff = ~((a == b) | (a.isna() & b.isna()))
    if diff.to_numpy().any():
        rows, cols = diff.to_numpy().nonzero()
        first = [f"row {r} {common[c]}: {a.iat[r, c]!r} vs {b.iat[r, c]!r}"
                 for r, c in list(zip(rows, cols, strict=True))[:5]]
        return [*notes, f"DIFFERENT in {diff.to_numpy().sum()} cells; " + "; ".join(first)]
    return [*notes, "identical"]


def compare(before: Path, after: Path) -> int:
    differs = 0
    for case in SUITE:
        for path in sorted((before / case).glob("*")):
            other = after / case / path.name
            if not other.exists():
                print(f"{case}/{path.name}: missing after")
                differs += 1
                continue
            if path.suffix == ".json":
                same = json.loads(path.read_text()) == json.loads(other.read_text())
                notes = ["identical" if same else "DIFFERENT calibration scores"]
            else:
                notes = _compare_frames(pd.read_csv(path), pd.read_csv(other))
            differs += any(n.startswith("DIFFERENT") for n in notes)
            print(f"{case}/{path.name}: " + " | ".join(notes))
    print("all tables identical" if not differs else f"{differs} tables differ")
    return 1 if differs else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run the suite and write its tables")
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("--workers", type=int, default=None)
    c = sub.add_parser("compare", help="compare the tables of two runs")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = parser.parse_args()
    if args.command == "run":
        run(args.out, args.workers)
        return 0
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
