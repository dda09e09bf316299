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
the judged table ``guarantee.csv`` (:func:`closed_loop_table.judge`, the rule a kept run
directory is judged by) under ``OUT/<config name>/`` and exits 1 when a judged cell fails.
Cells without plans are listed and not judged.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from closed_loop_table import by_system_and_score, judge

ROOT = Path(__file__).resolve().parent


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
        table = judge(result.summary, by_system_and_score(result.calibrations.values()))
        table.to_csv(folder / "guarantee.csv", index=False)
        print(f"## {path.stem}\n{table.round(3).to_string(index=False)}\n", flush=True)
        verdicts = table.holds.dropna()
        judged += len(verdicts)
        failed += int((~verdicts.astype(bool)).sum())
        empty += int(table.holds.isna().sum())
    print(f"{judged - failed}/{judged} cells with plans hold coverage and completion >= "
          f"1 - alpha - 3 SE; {empty} cells without plans")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
