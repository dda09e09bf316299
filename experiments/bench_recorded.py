"""Benchmark: calibrating from recorded executions (``calibrate --plans --executions``).

Run from the repository root::

    python experiments/bench_recorded.py                  # 1,000 executions of 500 steps
    python experiments/bench_recorded.py --problems 20 --plans 5 --steps 100

It writes a synthetic plan export (``--problems`` calibration problems of a Dubins config
with ``--plans`` plans each, every plan ``--steps`` random controls: the export's format,
without planning, which is not what is measured) and an executions file of each plan run
once on a slowed, noisy car, then times what ``calibrate --plans --executions`` does after
loading its config: reading and checking both files, re-rolling every plan through the
nominal model and computing the five shipped scores' calibrations, in this process (one
core). It prints, for each format (JSON Lines, CSV), the elapsed and CPU seconds of the
whole and the elapsed seconds of each part (on a machine shared with other jobs the elapsed
time exceeds the CPU time; ``uptime``'s load says by how much). Target: at most 5 s for
1,000 executions of 500 steps with five scores.
"""

from __future__ import annotations

import argparse
import csv
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from cct_drake.config import parse_config
from cct_drake.dynamics import Dubins, DubinsParams
from cct_drake.workflows import build
from cct_drake.workflows.plan_export import plan_id, read_export, write_export
from cct_drake.workflows.recorded import read_executions
from cct_drake.workflows.recorded_calibration import (
    calibrate_recorded,
    reader_model,
    recorded_scores,
)

SCORES = ["full-state", "position", {"name": "time-normalized", "norm": "position",
                                     "profile": "fitted"},
          "displacement-normalized", "displacement-capsule"]


def synthetic_export(folder: Path, n_problems: int, n_plans: int, steps: int, seed: int = 0):
    """A config, its export of random-control plans and one noisy slowed execution of each."""
    config = parse_config({
        "system": {"name": "dubins", "betas": [0.1]},
        "problems": {"horizon": steps},
        "calibration": {"n_problems": n_problems, "plans_per_problem": n_plans,
                        "score": SCORES},
    })
    nominal = build.nominal_model(config.system)
    robot = Dubins(DubinsParams(beta=0.1, noise_std=0.05))
    rng = np.random.default_rng(seed)
    lines, executions = [], []
    for index in range(n_problems):
        problem = build.sample_problem(config, "calibration", index)
        for k in range(n_plans):
            controls = rng.uniform(-1.0, 1.0, (steps, 1))
            lines.append({"plan_id": plan_id(index, k), "problem_index": index, "plan_index": k,
                          "problem": problem.to_dict(), "dt": nominal.dt,
                          "x_init": problem.x_init.tolist(), "controls": controls.tolist(),
                          "nominal_states": nominal.rollout(problem.x_init, controls).tolist(),
                          "state_names": list(nominal.state_names),
                          "control_names": list(nominal.control_names)})
            executions.append((plan_id(index, k), robot.rollout(problem.x_init, controls, rng)))
    write_export(folder / "export", config, lines)
    jsonl = folder / "executions.jsonl"
    jsonl.write_text("".join(json.dumps({"plan_id": pid, "states": s.tolist()}) + "\n"
                             for pid, s in executions))
    path = folder / "executions.csv"
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["plan_id", "step", *nominal.state_names])
        for pid, states in executions:
            writer.writerows([pid, k, *map(repr, s)] for k, s in enumerate(states.tolist()))
    return config, folder / "export", jsonl, path


def parts(config, export: Path, executions: Path) -> dict[str, float]:
    """Seconds of each part of the calibration, and of the whole (``calibrate_recorded``)."""
    out = {}
    start = time.perf_counter()
    plans = read_export(export, config)
    out["read plans"] = time.perf_counter() - start
    start = time.perf_counter()
    runs = read_executions(executions, plans, reader_model(config))
    out["read executions"] = time.perf_counter() - start
    start = time.perf_counter()
    recorded_scores(config, plans, runs)
    out["envelopes"] = time.perf_counter() - start
    start, cpu = time.perf_counter(), time.process_time()
    calibrations = calibrate_recorded(config, export, executions)
    out["total"] = time.perf_counter() - start
    out["cpu"] = time.process_time() - cpu
    assert len(calibrations) == len(SCORES)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=100)
    parser.add_argument("--plans", type=int, default=10)
    parser.add_argument("--steps", type=int, default=500)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        config, export, jsonl, csv_path = synthetic_export(Path(folder), args.problems,
                                                           args.plans, args.steps)
        n = args.problems * args.plans
        build.nominal_model(config.system).rollout(np.zeros(3), np.zeros((2, 1)))  # warm up
        for name, path in (("JSON Lines", jsonl), ("CSV", csv_path)):
            timing = parts(config, export, path)
            detail = ", ".join(f"{k} {v:.2f} s" for k, v in timing.items()
                               if k not in ("total", "cpu"))
            print(f"{name}: calibrating from {n} recorded executions of {args.steps} steps "
                  f"with {len(SCORES)} scores: {timing['total']:.2f} s elapsed, "
                  f"{timing['cpu']:.2f} s CPU, one process (target <= 5 s at 1,000 x 500)")
            print(f"  of which {detail}")


if __name__ == "__main__":
    main()
