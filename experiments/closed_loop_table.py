"""A run's guarantee per cell with both sources of spread, and open against closed loop.

    python experiments/closed_loop_table.py runs/quad_cl                    # one run
    python experiments/closed_loop_table.py runs/mm_cl --open runs/mm_ol --levels 0.5 0.9

For every true system, score and level of RUN (an ``experiment`` run directory) it prints the
calibration's size ``n`` (scores in the quantile), the returned plans ``k``, the radius, planner
success, coverage, task completion and the nominal baseline's task completion (the baseline
is executed under the run's law too), and whether coverage and completion are at least
``1 - α - 3·SE`` with

    SE = sqrt(α(1 - α)/(n + 2) + α(1 - α)/k),

the calibration set's spread (the coverage given the calibration set is a Beta variable of
variance about ``α(1 - α)/(n + 2)``) and the test plans' binomial one. With ``--open`` it also
prints, per true system and score, the radius and planner success at ``--levels`` in the open-
and the closed-loop run side by side (two runs of the same config but ``execution``). The last
line counts the cells that hold.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from cct_drake.conformal import load_calibrations
from cct_drake.stats import guarantee_floor
from cct_drake.workflows.reproduction import markdown_table


def by_system_and_score(calibrations) -> dict[tuple[str, str], object]:
    """Calibrations by ``(true system, score)``; one's ``n_scores(alpha)`` is the size of the
    quantile at a level (per level for ``auto`` and the matched method)."""
    return {(cal.label, cal.identity.get("score", {}).get("name", cal.score_name)): cal
            for cal in calibrations}


def calibrations(run: Path) -> dict[tuple[str, str], object]:
    """Each calibration of a run directory, :func:`by_system_and_score`."""
    return by_system_and_score(cal for path in sorted(run.glob("calibration_*.json"))
                               for cal in load_calibrations(path))


def judge(summary: pd.DataFrame, made: dict) -> pd.DataFrame:
    """One row per cell of an experiment's ``summary`` with ``n`` (the scores behind its
    quantile, from its calibration in ``made``, keyed by ``(true system, score)``), the bound
    and the verdicts; a cell without plans is not judged (``holds`` None)."""
    rows = []
    for _, row in summary.iterrows():
        alpha, k = row.alpha, int(row.n_found)
        cal = made.get((row.true_system, row.score))
        n = None if cal is None else cal.n_scores(alpha)
        bound = guarantee_floor(alpha, k, n)
        rows.append({
            "true system": row.true_system, "score": row.score, "1-α": round(1 - alpha, 3),
            "n": n, "k": k, "q": row.q, "success": row.planner_success_rate,
            "coverage": row.coverage, "completion": row.task_completion_rate,
            "baseline": row.baseline_task_completion_rate, "bound": bound,
            "holds": bool(row.coverage >= bound and row.task_completion_rate >= bound)
            if k else None,
        })
    return pd.DataFrame(rows)


def judged(run: Path) -> pd.DataFrame:
    """:func:`judge` of a run directory's summary and calibrations."""
    return judge(pd.read_csv(run / "summary.csv"), calibrations(run))


def side_by_side(open_cells: pd.DataFrame, closed_cells: pd.DataFrame,
                 levels: list[float]) -> pd.DataFrame:
    """Radius and success at ``levels``, open loop then closed loop, per system and score."""
    rows = []
    both = closed_cells.merge(open_cells, on=["true system", "score", "1-α"],
                              suffixes=(" closed", " open"))
    for (system, score), group in both.groupby(["true system", "score"], sort=False):
        row = {"true system": system, "score": score}
        for level in levels:
            cell = group[group["1-α"].round(3) == round(level, 3)]
            if not len(cell):
                continue
            c = cell.iloc[0]
            row[f"q @{level:g} open / closed"] = f"{c['q open']:.3g} / {c['q closed']:.3g}"
            row[f"success @{level:g} open / closed"] = \
                f"{c['success open']:.2f} / {c['success closed']:.2f}"
        rows.append(row)
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="experiment run directory")
    parser.add_argument("--open", type=Path, help="the same config's open-loop run")
    parser.add_argument("--levels", type=float, nargs="+", default=[0.5, 0.9])
    args = parser.parse_args()
    for path in (args.run, args.open):
        if path is not None and not (path / "summary.csv").is_file():
            parser.error(f"{path}: not a run directory (no summary.csv)")
    cells = judged(args.run)
    print(markdown_table(cells))
    with_plans = cells[cells.k > 0]
    print(f"\n{int(with_plans.holds.sum())} of {len(with_plans)} cells with plans hold "
          f"(coverage and completion >= 1 - alpha - 3 SE); {len(cells) - len(with_plans)} "
          "without plans")
    if args.open is not None:
        print()
        print(markdown_table(side_by_side(judged(args.open), cells, args.levels)))


if __name__ == "__main__":
    main()
