"""The guarantee on a robot the package does not simulate, through recorded executions.

Run from the repository root::

    python experiments/recorded_guarantee.py --out runs/recorded_guarantee
    python experiments/recorded_guarantee.py --out runs/rg_small --draws 2 --test-problems 10

Per calibration draw ``d`` (seed ``d`` of ``experiments/recorded_standin.yaml``: new
calibration and test problems), in ``OUT/draw_d/``:

1. ``cct-drake export-plans`` hands out the calibration plans (``export/``);
2. ``experiments/robot_standin.py`` executes them on the stand-in robot and writes what a
   motion-capture system would record (``executions.jsonl``: 25 Hz, heading wrapped);
3. ``cct-drake calibrate --plans export --executions executions.jsonl`` calibrates on it;
4. each fresh test problem is tightened at each level, planned, certified by the shared
   certificate (:meth:`~cct_drake.conformal.base.BoundCalibration.certify`, as
   ``cct-drake certify`` does), and a certified plan is executed on the stand-in with a fresh
   disturbance: is it covered (inside the tube at every step) and does it complete the task?

It prints, per level ``1 - α``, the coverage and the task completion of the certified plans:
their mean over the draws, their smallest draw, and that draw's floor ``1 - α - 3·SE`` with
``SE² = α(1 - α)/(n + 2) + (1 - α)α/m`` (the calibration set's own spread over ``n`` scores
and the binomial spread of the draw's ``m`` certified test plans). A level holds when both
means are at least ``1 - α`` and no draw falls below its floor (a draw without a certified
plan at a level fails it).
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import robot_standin

from cct_drake import load_config
from cct_drake.stats import guarantee_floor
from cct_drake.workflows import build
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.solve import calibration_for_solve

HERE = Path(__file__).resolve().parent
CONFIG = HERE / "recorded_standin.yaml"
CLI = [sys.executable, "-m", "cct_drake.cli"]


def round_trip(folder: Path, seed: int, test_problems: int, workers: int) -> Path:
    """Steps 1-3 for one draw: the config of seed ``seed``, its export, the stand-in's
    executions and the calibration file (``folder/cal.json``)."""
    folder.mkdir(parents=True, exist_ok=True)
    config_path = folder / "config.yaml"
    text = CONFIG.read_text().replace("seed: 0", f"seed: {seed}", 1)
    config_path.write_text(text.replace("n_problems: 60", f"n_problems: {test_problems}"))
    executions, cal = folder / "executions.jsonl", folder / "cal.json"
    commands = [
        [*CLI, "export-plans", config_path, "--out", folder / "export", "--workers", workers,
         "--quiet"],
        [sys.executable, HERE / "robot_standin.py", folder / "export" / "plans.jsonl", "--out",
         executions, "--seed", seed],
        [*CLI, "calibrate", config_path, "--plans", folder / "export", "--executions",
         executions, "--out", cal, "--quiet"],
    ]
    for command in commands:
        if command[-2] == "--seed" and executions.exists():
            executions.unlink()  # a rerun of the draw: the stand-in writes a new file
        subprocess.run([str(c) for c in command], check=True, stdout=subprocess.DEVNULL)
    return config_path


def judge_problem(config_path: Path, index: int) -> list[dict]:
    """Step 4 on test problem ``index``: one row per level."""
    config = load_config(config_path)
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    cal, _ = calibration_for_solve(config_path.parent / "cal.json", config, config.planner,
                                   None)
    problem = build.sample_problem(config, "test", index)
    rows = []
    for a, alpha in enumerate(config.evaluation.alphas):
        row = {"index": index, "alpha": alpha, "n_scores": cal.n, "certified": False,
               "covered": False, "task_completed": False}
        if math.isfinite(cal.q(alpha)):
            plan = planner.plan(cal.tighten(problem, alpha),
                                task_rng(config.seed, "test", index, "plan", a))
            cert = plan.found and cal.certify(plan.controls, problem, nominal, alpha)
            if cert:
                true = robot_standin.execute(plan.controls, problem.x_init, nominal.dt,
                                             task_rng(config.seed, "test", index, "execute", a))
                row.update(certified=True,
                           covered=cal.covered(cert.nominal_states, true, alpha),
                           task_completed=problem.solved_by(true))
        rows.append(row)
    return rows


def draw_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per level of one draw: certified plans ``m``, coverage, task completion, floor."""
    out = []
    for alpha, cell in rows.groupby("alpha"):
        done = cell[cell.certified]
        m, n = len(done), int(cell.n_scores.iloc[0])
        out.append({"level": round(1 - alpha, 3), "n": n, "m": m,
                    "coverage": done.covered.mean() if m else math.nan,
                    "task_completion": done.task_completed.mean() if m else math.nan,
                    "floor": guarantee_floor(alpha, m, n)})
    return pd.DataFrame(out)


def summary(draws: list[pd.DataFrame]) -> pd.DataFrame:
    """Per level: means over the draws, the smallest draw, whether the level holds."""
    table = pd.concat([d.assign(draw=k) for k, d in enumerate(draws)], ignore_index=True)
    rows = []
    for level, cell in table.groupby("level"):
        worst = cell[["coverage", "task_completion"]].min(axis=1).fillna(-1.0)  # no plan: fails
        above = (cell.coverage >= cell.floor) & (cell.task_completion >= cell.floor)
        rows.append({
            "1-alpha": level, "draws": len(cell), "certified plans (mean)": cell.m.mean(),
            "coverage (mean)": cell.coverage.mean(), "coverage (min)": cell.coverage.min(),
            "completion (mean)": cell.task_completion.mean(),
            "completion (min)": cell.task_completion.min(),
            "floor of the min draw": cell.floor[worst.idxmin()],
            "holds": bool(cell.coverage.mean() >= level and cell.task_completion.mean() >= level
                          and above.all()),
        })
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--draws", type=int, default=5)
    parser.add_argument("--test-problems", type=int, default=60)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    draws = []
    for seed in range(args.draws):
        folder = args.out / f"draw_{seed}"
        config_path = round_trip(folder, seed, args.test_problems, args.workers)
        per_problem = run_tasks(partial(judge_problem, config_path), range(args.test_problems),
                                args.workers, desc=f"draw {seed}", progress=False)
        rows = pd.DataFrame([row for rows in per_problem for row in rows])
        rows.to_csv(folder / "test_plans.csv", index=False)
        draws.append(draw_table(rows))
        print(f"draw {seed}:\n{draws[-1].round(3).to_string(index=False)}", flush=True)
    table = summary(draws)
    table.to_csv(args.out / "summary.csv", index=False)
    print(table.round(3).to_string(index=False))
    print(f"{int(table.holds.sum())}/{len(table)} levels hold")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
