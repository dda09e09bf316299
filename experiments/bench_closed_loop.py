"""Closed-loop execution's cost and effect: LQR gains per plan, calibration time, tracking.

Three measurements on a config (default ``experiments/configs/quadrotor_closed_loop.yaml``,
the paper's Δt = 0.001 s quadrotor with LQR tracking)::

    python experiments/bench_closed_loop.py --problems 6

1. **Gains.** The time of :meth:`~cct_drake.controllers.LQRTracker.gains` (the nominal
   model's Jacobians along the plan and the Riccati recursion) for a plan of the config's
   full horizon (held random controls), median of ``--repeats`` calls.
2. **Calibration.** ``calibrate_scores`` on the first ``--problems`` calibration problems,
   one process, open loop and under the config's law (the same plans: the planner's seeds do
   not depend on the law), after an untimed one-problem calibration; wall and CPU time and
   their ratio (on a loaded machine the CPU ratio is the one to read).
3. **Tracking.** Along the RRT plans of those problems (one each): the largest full-state
   deviation on the true system open and closed loop (one noise draw), the closed loop's on
   the noiseless analytic system (the nominal model's own error, a floor no feedback removes),
   how often the saturation changed a control, and the learned model's largest relative
   Jacobian error against the analytic one.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from cct_drake.config import load_config, parse_config
from cct_drake.controllers import OpenLoop, execute
from cct_drake.workflows import build
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.calibration import calibrate_scores

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "experiments" / "configs" / "quadrotor_closed_loop.yaml"


def bench_gains(config, repeats: int) -> tuple[int, float, float]:
    """Steps of a full-horizon plan and the median wall and CPU time (s) of its gains."""
    nominal = build.nominal_model(config.system)
    law = build.tracking_law(config, nominal)
    rng = np.random.default_rng(0)
    horizon = config.problems.horizon
    held = rng.uniform(0.3 * nominal.control_lower, 0.3 * nominal.control_upper,
                       (horizon // 50 + 1, nominal.control_dim))
    controls = np.repeat(held, 50, axis=0)[:horizon]
    states = nominal.rollout(np.zeros(nominal.state_dim), controls)
    law.gains(controls, states)  # load the compiled kernel
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        law.gains(controls, states)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return horizon, float(np.median(wall)), float(np.median(cpu))


def bench_calibration(config, n_problems: int) -> dict:
    """Wall and CPU seconds of a calibration of ``n_problems`` problems, per law."""
    small = config.updated({"calibration": {"n_problems": n_problems}})
    data = small.model_dump(mode="json")
    del data["execution"]  # the default: open loop
    out = {}
    # untimed first: loading the compiled kernels and the network once per process would
    # otherwise be charged to whichever calibration runs first (the timed size itself, since
    # a fitted score refuses a smaller calibration set)
    calibrate_scores(small, workers=1, progress=False)
    for name, cfg in (("open-loop", parse_config(data)), (config.execution.name, small)):
        wall, cpu = time.perf_counter(), time.process_time()
        calibrate_scores(cfg, workers=1, progress=False)
        out[name] = (time.perf_counter() - wall, time.process_time() - cpu)
    return out


def bench_tracking(config, n_problems: int) -> list[dict]:
    """Deviations, saturation and Jacobian error along one RRT plan per problem."""
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    law, open_loop = build.tracking_law(config, nominal), OpenLoop(nominal)
    true = build.true_systems(config.system)[0].dynamics
    analytic = build.nominal_model(dataclasses.replace(config.system, nominal_model="analytic"))
    rows = []
    for i in range(n_problems):
        problem = build.sample_problem(config, "calibration", i)
        result = planner.plan(problem, task_rng(config.seed, "calibration", i, "plan", 0))
        if not result.found:
            continue
        plan = law.track(result.controls, x_init=problem.x_init)
        saturated = []
        closed = execute(true, plan, problem.x_init, np.random.default_rng(i), saturated)
        opened = execute(true, open_loop.track(result.controls, plan.nominal_states),
                         problem.x_init, np.random.default_rng(i))
        floor = execute(analytic, plan, problem.x_init)
        _, _, b_learned = nominal.step_with_jacobians(plan.nominal_states[:-1], result.controls)
        _, _, b_exact = analytic.step_with_jacobians(plan.nominal_states[:-1], result.controls)
        rows.append({"steps": len(result.controls),
                     **{name: _largest_deviation(states, plan.nominal_states)
                        for name, states in (("open", opened), ("closed", closed),
                                             ("floor", floor))},
                     "saturated": float(np.mean(saturated)),
                     "jacobian": float(np.abs(b_learned - b_exact).max()
                                       / np.abs(b_exact).max())})
    return rows


def _shown(path: str) -> str:
    """``path`` relative to the repository when it lies inside it (what the output shows)."""
    resolved = Path(path).resolve()
    return str(resolved.relative_to(ROOT)) if resolved.is_relative_to(ROOT) else path


def _largest_deviation(states: np.ndarray, nominal_states: np.ndarray) -> float:
    return float(np.linalg.norm(states - nominal_states, axis=1).max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", nargs="?", default=str(DEFAULT), help="experiment config")
    parser.add_argument("--problems", type=int, default=6, help="calibration problems")
    parser.add_argument("--repeats", type=int, default=20, help="gain computations timed")
    args = parser.parse_args()
    config = load_config(args.config)
    if config.execution.name == "open-loop":
        parser.error(f"{args.config} executes open loop: nothing to compare")
    steps, wall, cpu = bench_gains(config, args.repeats)
    nominal = build.nominal_model(config.system)
    print(f"{_shown(args.config)}: {config.execution.name} gains for a {steps}-step plan on "
          f"{type(nominal).__name__}: {wall * 1e3:.1f} ms wall, {cpu * 1e3:.1f} ms CPU "
          f"(median of {args.repeats}; target <= 20 ms)")
    rows = bench_tracking(config, args.problems)
    print(f"tracking along {len(rows)} RRT plans (largest full-state deviation, one draw):")
    print(f"{'steps':>6}{'open':>8}{'closed':>8}{'floor':>8}{'saturated':>11}{'jacobian':>10}")
    for r in rows:
        print(f"{r['steps']:>6}{r['open']:>8.3f}{r['closed']:>8.3f}{r['floor']:>8.3f}"
              f"{r['saturated']:>11.4f}{r['jacobian']:>10.4f}")
    timed = bench_calibration(config, args.problems)
    (open_wall, open_cpu), (closed_wall, closed_cpu) = timed.values()
    print(f"calibration of {args.problems} problems, 1 process: open loop {open_wall:.1f} s "
          f"({open_cpu:.1f} s CPU), {config.execution.name} {closed_wall:.1f} s "
          f"({closed_cpu:.1f} s CPU): {closed_cpu / open_cpu:.2f}x CPU, "
          f"{closed_wall / open_wall:.2f}x wall (target <= 1.5x)")


if __name__ == "__main__":
    main()
