"""Benchmarks: RRT speed per system, OMPL's control RRT on the same problems, throughput.

Run from the repository root::

    python experiments/bench.py --out bench.json            # all systems whose config exists
    python experiments/bench.py --systems dubins --rrt-problems 50 --no-ompl

What it measures, per system (``SYSTEMS``; a config missing on this checkout is skipped):

- ``rrt``: our kinodynamic RRT on the first ``--rrt-problems`` test problems of the config,
  untightened, one call each: solves/s (planner calls per second of planning), iterations/s,
  success rate and mean time-to-solution over the solved calls.
- ``ompl`` (when the optional ``ompl`` package is installed, ``pip install ompl``): OMPL's
  ``oc.RRT`` on the same problems with the same budget (a counting termination condition
  stops it after ``max_iterations`` iterations), the same goal bias and control durations,
  the model's own ``step`` as the Python propagator (called once per Δt step), the state
  bounds and the package's clearance in the validity checker (OMPL does not enforce bounds).
  A returned path counts as solved only if its controls, re-rolled through the nominal model,
  solve the problem within the horizon (the same check as ours). Only the first
  ``--ompl-problems`` problems (OMPL calls Python for every step); printed as ratios against
  ours on those same problems: OMPL's mean time-to-solution over ours on the problems both
  solved (speed-up), and our success rate over theirs.
- ``throughput``: end-to-end test problems/s (tighten, plan at every alpha and true system,
  certify, execute, judge; plus the baseline) with 1 and with ``--workers`` processes, and
  the speed-up (target >= 1.8x with 2 workers).

Timings on a machine shared with other jobs are noisy; rerun on a quiet machine for figures
to publish. ``cpu_share`` (CPU seconds of the tasks over elapsed seconds x workers) tells how
much of its cores a run actually got: well below 1 means other jobs took them.

Other benchmarks (trajopt solve times) live in their own scripts; a new system
joins this one by adding its config to ``SYSTEMS``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

import cct_drake
from cct_drake.config import load_config
from cct_drake.geometry import point_free_clearance, point_goal_clearance
from cct_drake.planners.rrt import DistanceMetric, StateSampler, compiled_step_of
from cct_drake.workflows import build
from cct_drake.workflows.calibrate import calibrate_scores
from cct_drake.workflows.experiment import run_test_problem
from cct_drake.workflows.pool import run_tasks
from cct_drake.workflows.seeds import task_rng

ROOT = Path(__file__).resolve().parent
SYSTEMS = {"dubins": "dubins.yaml", "quadrotor": "quadrotor.yaml"}
"""System name -> its config file under ``--configs``; a new system joins the benchmark here."""
THROUGHPUT_PROBLEMS = {"dubins": 200, "quadrotor": 16}
"""Default test problems per throughput run: a few seconds of work per worker count or more
(Dubins test problems take ~0.2 s each, quadrotor ones ~3 s)."""


def _summary(times, iterations, found) -> dict:
    times, iterations, found = np.asarray(times), np.asarray(iterations), np.asarray(found)
    total = float(times.sum())
    return {
        "n_calls": int(times.size),
        "success_rate": float(found.mean()),
        "solves_per_s": times.size / total,
        "iterations_per_s": float(iterations.sum()) / total,
        "mean_time_to_solution_s": float(times[found].mean()) if found.any() else math.nan,
        "median_time_to_solution_s": float(np.median(times[found])) if found.any() else math.nan,
        "total_planning_time_s": total,
    }


def _warm_planner(config):
    """A planner of ``config`` that has solved one real problem in this process.

    Building the planner compiles its kernel, but the first real call can still compile a
    variant (for read-only margin arrays), taking seconds; that belongs to neither the timing
    nor the forked workers' work.
    """
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    planner.plan(build.sample_problem(config, "calibration", 0), np.random.default_rng(0))
    return planner


def bench_rrt(config, n_problems: int) -> tuple[dict, list, list]:
    """Our RRT on the first ``n_problems`` test problems of ``config``.

    Returns the summary, the problems, and ``(time_s, iterations, found)`` per problem.
    """
    planner = _warm_planner(config)
    problems = [build.sample_problem(config, "test", i) for i in range(n_problems)]
    results = []
    for i, problem in enumerate(problems):
        r = planner.plan(problem, task_rng(config.seed, "test", i, "baseline"))
        results.append((r.planning_time_s, r.iterations, r.found))
    return _summary(*zip(*results, strict=True)), problems, results


def ompl_plan(problem, nominal, options, verifier):
    """OMPL's ``oc.RRT`` on ``problem``: ``(elapsed_s, iterations, solved)``.

    The state space is ``R^n`` with the workspace as position bounds and the RRT's sampling
    bounds elsewhere; angles are wrapped into ``[-π, π)`` after each step, which changes no
    clearance and lets OMPL's metric see headings as ours does.
    """
    import ompl.base as ob
    import ompl.control as oc

    if problem.is_tightened:
        raise ValueError("the OMPL comparison runs on original (untightened) problems")

    step = compiled_step_of(nominal)
    sampler, metric = StateSampler.default(nominal), DistanceMetric.default(nominal)
    n, m = nominal.state_dim, nominal.control_dim
    i, j = problem.position_indices
    lo, hi = sampler.lower.copy(), sampler.upper.copy()
    lo[[i, j]] = problem.box[:2]
    hi[[i, j]] = problem.box[2:]
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for d in range(n):
        bounds.setLow(d, float(lo[d]))
        bounds.setHigh(d, float(hi[d]))
    space.setBounds(bounds)
    cspace = oc.RealVectorControlSpace(space, m)
    cbounds = ob.RealVectorBounds(m)
    for d in range(m):
        cbounds.setLow(d, float(nominal.control_lower[d]))
        cbounds.setHigh(d, float(nominal.control_upper[d]))
    cspace.setBounds(cbounds)
    setup = oc.SimpleSetup(cspace)
    wrap = np.flatnonzero(metric.wrap)
    x_lo, x_hi = nominal.state_lower, nominal.state_upper

    # Lean callbacks: the model's compiled step and the compiled point clearance, called on
    # small preallocated arrays, so OMPL is not charged for numpy's per-call overhead.
    box, circles, goal = problem.box, problem.circles, problem.goal_array
    x_buf, u_buf, nxt = np.empty(n), np.empty(m), np.empty(n)

    def valid(state):
        for d in range(n):
            v = state[d]
            if v < x_lo[d] or v > x_hi[d]:  # OMPL does not enforce state bounds
                return False
        return point_free_clearance(state[i], state[j], box, circles) >= 0.0

    def propagate(start, control, duration, result):
        # OMPL calls this once per propagation step (duration = dt).
        for d in range(n):
            x_buf[d] = start[d]
        for d in range(m):
            u_buf[d] = control[d]
        step.function(x_buf, u_buf, step.params, nxt)
        nxt[wrap] = np.remainder(nxt[wrap] + np.pi, 2 * np.pi) - np.pi
        for d in range(n):
            result[d] = float(nxt[d])

    class GoalDisc(ob.GoalRegion):
        def __init__(self, si):
            super().__init__(si)
            # OMPL tests distance < threshold (strict), and inside the disc the distance is 0.
            self.setThreshold(1e-12)

        def distanceGoal(self, state):  # OMPL virtual method, hence the camelCase
            return max(0.0, -point_goal_clearance(state[i], state[j], goal))

    setup.setStateValidityChecker(valid)
    setup.setStatePropagator(propagate)
    si = setup.getSpaceInformation()
    si.setPropagationStepSize(nominal.dt)
    si.setMinMaxControlDuration(*options.hold_steps)
    start = space.allocState()
    for d in range(n):
        start[d] = float(problem.x_init[d])
    setup.setStartState(start)
    setup.setGoal(GoalDisc(si))
    planner = oc.RRT(si)
    planner.setGoalBias(options.goal_bias)
    setup.setPlanner(planner)
    count = [0]

    def budget_spent():
        count[0] += 1
        return count[0] > options.max_iterations

    t0 = time.perf_counter()
    status = setup.solve(ob.PlannerTerminationCondition(budget_spent))
    elapsed = time.perf_counter() - t0
    solved = False
    if str(status) == "Exact solution":
        path = setup.getSolutionPath()
        steps = [round(dur / nominal.dt) for dur in path.getControlDurations()]
        controls = [np.repeat([[c[d] for d in range(m)]], k, axis=0)
                    for c, k in zip(path.getControls(), steps, strict=True)]
        solved = bool(controls) and verifier(problem, np.concatenate(controls)) is not None
    return elapsed, min(count[0], options.max_iterations), solved


def bench_ompl(config, problems) -> tuple[dict, list]:
    """OMPL's control RRT on ``problems``: summary and ``(time_s, iterations, found)`` each."""
    import ompl.util as ou

    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    # OMPL seeds every planner's generator from one process-wide seed, which takes effect only
    # before its first generator exists: set here, a run of the same systems in the same order
    # repeats OMPL's draws (unseeded, its success on the quadrotor varied from 30 to 55 %).
    # OMPL refuses a seed of 0, hence the +1.
    ou.RNG.setSeed(config.seed + 1)
    nominal = build.nominal_model(config.system)
    planner = build.make_planner(config.planner, nominal)
    results = [ompl_plan(p, nominal, planner.options, planner.verified) for p in problems]
    return _summary(*zip(*results, strict=True)), results


def compare_with_ompl(ours: list, theirs: list) -> dict:
    """Ratios on the same problems: time-to-solution where both solved, and success rates."""
    t_ours, _, ok_ours = (np.asarray(x) for x in zip(*ours, strict=True))
    t_theirs, _, ok_theirs = (np.asarray(x) for x in zip(*theirs, strict=True))
    both = ok_ours & ok_theirs
    return {
        "n_problems": int(both.size),
        "n_solved_by_both": int(both.sum()),
        "speedup_time_to_solution": (
            float(t_theirs[both].mean() / t_ours[both].mean()) if both.any() else math.nan
        ),
        "success_ratio": float(ok_ours.mean() / ok_theirs.mean()) if ok_theirs.any()
        else math.inf,
    }


def _with_cpu_time(fn, item):
    """``(fn(item), CPU seconds it took)``, measured in the process that ran it."""
    start = time.process_time()
    return fn(item), time.process_time() - start


def bench_throughput(config, n_problems: int, n_calibration: int, workers: int) -> dict:
    """Test problems/s of the experiment's test phase with 1 and ``workers`` processes."""
    config = config.model_copy(update={
        "calibration": config.calibration.model_copy(update={"n_problems": n_calibration}),
        "evaluation": config.evaluation.model_copy(update={"n_problems": n_problems}),
    })
    _warm_planner(config)  # before the pools fork
    t0 = time.perf_counter()
    calibrations = calibrate_scores(config, workers, progress=False)
    calibration_s = time.perf_counter() - t0
    task = partial(_with_cpu_time, partial(run_test_problem, config, calibrations))
    out = {"n_test_problems": n_problems, "n_calibration_problems": n_calibration,
           "calibration_problems_per_s": n_calibration / calibration_s, "workers": {}}
    rows = {}
    for w in sorted({1, workers}):
        t0 = time.perf_counter()
        per_problem = run_tasks(task, range(n_problems), w, progress=False)
        elapsed = time.perf_counter() - t0
        rows[w] = [r for problem_rows, _ in per_problem for r in problem_rows]
        cpu = sum(c for _, c in per_problem)
        out["workers"][str(w)] = {
            "elapsed_s": elapsed, "test_problems_per_s": n_problems / elapsed, "task_cpu_s": cpu,
            # Below 1 when other jobs take the cores: the speed-up is then not ours to judge.
            "cpu_share": cpu / (elapsed * w),
        }
    drop = "planning_time_s"
    same = [[{k: v for k, v in r.items() if k != drop} for r in rs] for rs in rows.values()]
    out["identical_results"] = all(s == same[0] for s in same)
    t1, tw = out["workers"]["1"]["elapsed_s"], out["workers"][str(workers)]["elapsed_s"]
    out[f"speedup_{workers}_vs_1"] = t1 / tw
    return out


def _table(report: dict) -> str:
    lines = [f"{'system':10} {'measure':34} {'value':>12}"]
    for name, r in report["systems"].items():
        rrt = r["rrt"]
        lines += [
            f"{name:10} {'RRT solves/s':34} {rrt['solves_per_s']:12.1f}",
            f"{name:10} {'RRT iterations/s':34} {rrt['iterations_per_s']:12.0f}",
            f"{name:10} {'RRT success rate':34} {rrt['success_rate']:12.2f}",
            f"{name:10} {'RRT mean time-to-solution (ms)':34} "
            f"{1e3 * rrt['mean_time_to_solution_s']:12.2f}",
            f"{name:10} {'RRT median time-to-solution (ms)':34} "
            f"{1e3 * rrt['median_time_to_solution_s']:12.2f}",
        ]
        ompl = r.get("ompl")
        if ompl and "skipped" not in ompl:
            lines += [
                f"{name:10} {'OMPL RRT success rate':34} {ompl['success_rate']:12.2f}  "
                f"(ours {ompl['ours_on_the_same_problems']['success_rate']:.2f} on the same)",
                f"{name:10} {'OMPL mean time-to-solution (ms)':34} "
                f"{1e3 * ompl['mean_time_to_solution_s']:12.2f}",
                f"{name:10} {'OMPL median time-to-solution (ms)':34} "
                f"{1e3 * ompl['median_time_to_solution_s']:12.2f}",
                f"{name:10} {'speed-up vs OMPL (time-to-sol.)':34} "
                f"{ompl['speedup_time_to_solution']:12.1f}  "
                f"(on {ompl['n_solved_by_both']}/{ompl['n_problems']} solved by both)",
                f"{name:10} {'success rate ours / OMPL':34} {ompl['success_ratio']:12.2f}",
            ]
        elif ompl:
            lines.append(f"{name:10} {'OMPL':34} {'skipped':>12}  ({ompl['skipped']})")
        tp = r.get("throughput")
        if tp:
            for w, v in tp["workers"].items():
                lines.append(f"{name:10} {f'test problems/s, {w} worker(s)':34} "
                             f"{v['test_problems_per_s']:12.2f}  "
                             f"(cpu share {v['cpu_share']:.2f} per worker)")
            key = next(k for k in tp if k.startswith("speedup_"))
            lines.append(f"{name:10} {key.replace('_', ' '):34} {tp[key]:12.2f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS), choices=list(SYSTEMS))
    parser.add_argument("--rrt-problems", type=int, default=50)
    parser.add_argument("--configs", type=Path, default=ROOT / "configs",
                        help="folder of the systems' configs")
    parser.add_argument("--no-ompl", action="store_true", help="skip the OMPL comparison")
    parser.add_argument("--ompl-problems", type=int, default=20,
                        help="how many of the RRT problems OMPL also solves (it is slower)")
    parser.add_argument("--throughput-problems", type=int, default=None,
                        help="test problems per throughput run (default: "
                        + ", ".join(f"{k} {v}" for k, v in THROUGHPUT_PROBLEMS.items())
                        + "; enough for a few seconds of work, or the ratio is noise)")
    parser.add_argument("--calibration-problems", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-throughput", action="store_true")
    parser.add_argument("--out", type=Path, help="write the report as JSON")
    args = parser.parse_args(argv)

    report = {
        "cct_drake_version": cct_drake.__version__,
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "note": "timings are noisy on a shared machine",
        "systems": {},
    }
    for name in args.systems:
        path = args.configs / SYSTEMS[name]
        if not path.exists():
            print(f"{name}: {path} not found, skipped", file=sys.stderr)
            continue
        config = load_config(path)
        entry = {"config": str(path), "max_iterations": config.planner.max_iterations}
        entry["rrt"], problems, results = bench_rrt(config, args.rrt_problems)
        if not args.no_ompl:
            try:
                import ompl  # noqa: F401
            except ImportError:
                entry["ompl"] = {"skipped": "ompl is not installed (pip install ompl)"}
            else:
                k = min(args.ompl_problems, len(problems))
                ompl_r, theirs = bench_ompl(config, problems[:k])
                ompl_r["ours_on_the_same_problems"] = _summary(*zip(*results[:k], strict=True))
                ompl_r.update(compare_with_ompl(results[:k], theirs))
                entry["ompl"] = ompl_r
        if not args.no_throughput:
            entry["throughput"] = bench_throughput(config, args.throughput_problems
                                                   or THROUGHPUT_PROBLEMS[name],
                                                   args.calibration_problems, args.workers)
        report["systems"][name] = entry
    print(_table(report))
    if args.out is not None:
        args.out.write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
