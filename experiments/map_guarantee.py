"""The guarantee on the shipped polygon maps, cell by cell.

    python experiments/map_guarantee.py --out runs/map_guarantee
    python experiments/map_guarantee.py --out runs/mg experiments/configs/map_corridor.yaml

Runs each config's experiment (default: every ``experiments/configs/map_*.yaml``) and, for
every (score, true system, α) cell with plans, checks that the coverage and the task
completion are at least ``1 - α - 3·SE`` with

    SE = sqrt(α(1 - α)/(n + 2) + α(1 - α)/m),

the calibration set's spread (``n`` scores behind the cell's quantile; the coverage given a
calibration set of ``n`` exchangeable scores has variance about ``α(1 - α)/(n + 2)``) combined
with the binomial one of the cell's ``m`` test plans. Writes each run's ``summary.csv`` and
the judged table ``guarantee.csv`` under ``OUT/<config name>/`` and exits 1 when a judged cell
fails. Cells without plans are listed and not judged.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from cct_drake.stats import guarantee_floor

ROOT = Path(__file__).resolve().parent


def judge(summary: pd.DataFrame, calibrations: dict) -> pd.DataFrame:
    """The summary's cells with ``n``, ``m``, ``SE``, the bound and the two verdicts."""
    rows = []
    for _, row in summary.iterrows():
        key = f"{row.true_system}_{row.score}"
        n = calibrations[key].n_scores(row.alpha) if key in calibrations else \
            calibrations[row.true_system].n_scores(row.alpha)
        m = int(row.n_found)
        a = float(row.alpha)
        bound = guarantee_floor(a, m, n)
        rows.append({"score": row.score, "system": row.true_system, "1-alpha": round(1 - a, 3),
                     "q": row.q, "n_cal": n, "plans": m, "success": row.planner_success_rate,
                     "coverage": row.coverage, "completion": row.task_completion_rate,
                     "bound": bound,
                     "coverage_ok": bool(row.coverage >= bound) if m else None,
                     "completion_ok": bool(row.task_completion_rate >= bound) if m else None})
    return pd.DataFrame(rows)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("configs", nargs="*", type=Path,
                        default=sorted((ROOT / "configs").glob("map_*.yaml")))
    parser.add_argument("--out", type=Path, required=True, help="a new run directory")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    if args.out.exists():
        parser.error(f"{args.out} exists; give a new directory")
    from cct_drake.config import load_config
    from cct_drake.workflows.experiment import run_experiment

    failed = judged = empty = 0
    for path in args.configs:
        result = run_experiment(load_config(path), args.workers, progress=False)
        folder = args.out / path.stem
        folder.mkdir(parents=True)
        result.summary.to_csv(folder / "summary.csv", index=False)
        table = judge(result.summary, result.calibrations)
        table.to_csv(folder / "guarantee.csv", index=False)
        print(f"## {path.stem}\n{table.round(3).to_string(index=False)}\n", flush=True)
        with_plans = table[table.plans > 0]
        ok = with_plans.coverage_ok.astype(bool) & with_plans.completion_ok.astype(bool)
        judged += len(with_plans)
        failed += int((~ok).sum())
        empty += int((table.plans == 0).sum())
    print(f"{judged - failed}/{judged} cells with plans hold coverage and completion >= "
          f"1 - alpha - 3 SE; {empty} cells without plans")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
