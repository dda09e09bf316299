"""Check a run's summary against the guarantee, cell by cell, with binomial error bars.

    python experiments/guarantee_table.py runs/compare/compare.csv
    python experiments/guarantee_table.py runs/dubins_dm --markdown   # the run's summary.csv

For every (planner or score, true system, α) cell it prints the number of returned plans, the
coverage and task completion with their Wilson 95 % intervals, and whether each is at least
``1 - α - 2·SE`` with ``SE = sqrt(α(1 - α)/n)`` (the standard error of a rate whose true value
is ``1 - α``, on the cell's ``n`` plans); and ``certified_failure_rate`` (over all test
problems) against ``α + 2·SE``. Cells without plans are listed as such and not judged. The
last line counts the cells that hold.

``--calibration-size N`` judges by the stricter-to-pass, fairer rule of the later issues
instead: ``1 - α - 3·SE`` with SE combining the calibration set's own spread
``α(1 - α)/(N + 2)`` with the cell's binomial one (:func:`cct_drake.stats.guarantee_se`).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from cct_drake.stats import guarantee_floor, guarantee_se, wilson_interval
from cct_drake.workflows.reproduction import markdown_table


def table(summary: pd.DataFrame, n_calibration: int | None = None) -> pd.DataFrame:
    """One row per cell; ``n_calibration`` switches to the combined 3·SE rule."""
    width = 2 if n_calibration is None else 3
    # without a calibration size the binomial SE alone (an infinite set has no spread)
    n_cal = math.inf if n_calibration is None else n_calibration
    who = "planner" if "planner" in summary else "score"
    system = "true_system" if "true_system" in summary else "beta"
    n_found = summary.n_found if "n_found" in summary else summary.planner_success_rate * \
        summary.n_problems
    rows = []
    for (_, row), n in zip(summary.iterrows(), n_found.round().astype(int), strict=True):
        alpha = row.alpha
        floor = guarantee_floor(alpha, n, n_cal, width)
        out = {who: row[who], "system": row[system], "1-alpha": round(1 - alpha, 3), "n": n,
               "q": row.get("q", math.nan)}
        for col, name in (("coverage", "coverage"), ("task_completion_rate", "completion")):
            value = row[col]
            lo, hi = wilson_interval(round(value * n), n) if n else (math.nan, math.nan)
            out[name] = value
            out[f"{name}_95"] = f"[{lo:.2f}, {hi:.2f}]" if n else "n/a"
            out[f"{name}_ok"] = bool(value >= floor) if n else None
        n_all = int(row.n_problems)
        cfr = row.get("certified_failure_rate", math.nan)
        out["certified_failure_rate"] = cfr
        out["cfr_ok"] = bool(cfr <= alpha + width * guarantee_se(alpha, n_all, n_calibration))
        out["success"] = row.planner_success_rate
        rows.append(out)
    return pd.DataFrame(rows)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("summary", type=Path,
                        help="summary.csv or compare.csv, or a run directory holding one")
    parser.add_argument("--markdown", action="store_true", help="print a markdown table")
    parser.add_argument("--calibration-size", type=int, default=None, metavar="N",
                        help="judge by 1 - alpha - 3 SE, SE combining the calibration set's "
                             "spread (N calibration scores) with the cell's binomial one")
    args = parser.parse_args()
    path = args.summary
    if path.is_dir():
        path = next((path / name for name in ("summary.csv", "compare.csv")
                     if (path / name).is_file()), None)
        if path is None:
            parser.error(f"{args.summary} holds neither summary.csv nor compare.csv")
    elif not path.is_file():
        parser.error(f"{path}: no such file")
    frame = table(pd.read_csv(path), args.calibration_size)
    width = 2 if args.calibration_size is None else 3
    if args.markdown:
        print(markdown_table(frame))
    else:
        print(frame.round(3).to_string(index=False))
    judged = frame[frame.n > 0]
    ok = judged.coverage_ok.astype(bool) & judged.completion_ok.astype(bool) & judged.cfr_ok
    print(f"{int(ok.sum())}/{len(judged)} cells with plans hold coverage and completion >= "
          f"1 - alpha - {width} SE and certified failures <= alpha + {width} SE; "
          f"{int((frame.n == 0).sum())} cells without plans")
    return 0


if __name__ == "__main__":
    sys.exit(main())
