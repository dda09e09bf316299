"""Benchmarks: RRT speed per system, OMPL's control planners on the same problems, throughput.

Run from the repository root::

    python experiments/bench.py --out bench.json            # DEFAULT_SYSTEMS whose config exists
    python experiments/bench.py --systems dubins --rrt-problems 50 --no-ompl
    python experiments/bench.py --systems dubins quadrotor_dt0.01 --no-throughput   # ours vs OMPL
    python experiments/bench.py --systems quadrotor_dt0.01 --no-throughput --rrt-metric euclidean

What it measures, per system (``SYSTEMS``; a config missing on this checkout is skipped):

- ``rrt``: our kinodynamic RRT on the first ``--rrt-problems`` test problems of the config,
  untightened, one call each: solves/s (planner calls per second of planning), iterations/s,
  success rate and mean time-to-solution over the solved calls.
- ``ompl`` (when the optional ``ompl`` package is installed, ``pip install -e ".[ompl]"``):
  each of the package's OMPL planners (:data:`cct_drake.planners.ompl.PLANNERS`: ``oc.RRT``,
  ``oc.KPIECE1``, ``oc.EST``, through :func:`~cct_drake.planners.ompl.make_ompl_planner`, the
  one OMPL wrapper) on the same problems with the same budget (``max_iterations``), control
  durations (``hold_steps``) and, for ``oc.RRT``, goal bias as ours; each plan is verified on
  the nominal numpy rollout as ours is. Only the first ``--ompl-problems`` problems (OMPL calls
  Python for every step). Per planner: success rate and median time-to-solution, both against
  ours on those same problems: OMPL's median time-to-solution over ours on the problems both
  solved (``speedup_median_time_to_solution``; also the ratio of means) and our success rate
  over theirs.
- ``throughput``: end-to-end test problems/s (tighten, plan at every alpha and true system,
  certify, execute, judge; plus the baseline) with 1 and with ``--workers`` processes, and
  the speed-up (target >= 1.8x with 2 workers).

Planner timings are CPU seconds of the calling thread (:func:`_plan_all`); timings on a
machine shared with other jobs are still noisy; rerun on a quiet machine for figures
to publish. ``cpu_share`` (CPU seconds of the tasks over elapsed seconds x workers) tells how
much of its cores a run actually got: well below 1 means other jobs took them.

Other benchmarks (trajopt solve times) live in their own scripts; a new system
joins this one by adding its config to ``SYSTEMS``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

import cct_drake
from cct_drake.config import load_config
from cct_drake.workflows import build
from cct_drake.workflows.batch.pool import run_tasks
from cct_drake.workflows.batch.seeds import task_rng
from cct_drake.workflows.calibration import calibrate_scores
from cct_drake.workflows.experiment import run_test_problem

ROOT = Path(__file__).resolve().parent
SYSTEMS = {"dubins": "dubins.yaml", "quadrotor": "quadrotor.yaml",
           "quadrotor_dt0.01": "quadrotor_dt0.01.yaml"}
"""System name -> its config file under ``--configs``; a new system joins the benchmark here."""
DEFAULT_SYSTEMS = ("dubins", "quadrotor_dt0.01")
"""Benchmarked without ``--systems``; the Δt = 0.001 s quadrotor (2,500-step plans) is asked for
by name (``--systems quadrotor``), its OMPL comparison takes minutes."""
THROUGHPUT_PROBLEMS = {"dubins": 200, "quadrotor": 16, "quadrotor_dt0.01": 16}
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


def _planner(config):
    """The config's planner on its nominal model, warmed up (``build.make_planner``)."""
    return build.make_planner(config.planner, build.nominal_model(config.system))


def _plan_all(planner, config, problems) -> list:
    """``(time_s, iterations, found)`` per problem; problem ``i`` gets the generator of test
    problem ``i``, whichever planner runs it.

    ``time_s`` is the CPU time of the calling thread over the planner call (search and the
    plan's verification; our RRT, OMPL and SNOPT all run in that thread), not wall time: on a
    machine shared with other jobs a call's wall time measures the load as much as the
    planner, and the load changes between the calls being compared; its CPU time changes far
    less."""
    results = []
    for i, problem in enumerate(problems):
        start = time.thread_time()
        r = planner.plan(problem, task_rng(config.seed, "test", i, "baseline"))
        results.append((time.thread_time() - start, r.iterations, r.found))
    return results


def bench_rrt(config, n_problems: int) -> tuple[dict, list, list]:
    """Our RRT on the first ``n_problems`` test problems of ``config``.

    Returns the summary, the problems, and ``(time_s, iterations, found)`` per problem.
    """
    planner = _planner(config)
    problems = [build.sample_problem(config, "test", i) for i in range(n_problems)]
    results = _plan_all(planner, config, problems)
    return _summary(*zip(*results, strict=True)), problems, results


def bench_ompl(config, problems, name: str) -> tuple[dict, list]:
    """OMPL planner ``name`` on ``problems``: summary and ``(time_s, iterations, found)`` each.

    The budget, control durations and (``oc.RRT`` only, the others cannot take it) goal bias
    are those of the config's RRT; each problem gets the generator our RRT got on it.
    """
    from cct_drake.planners.ompl import OMPL_DEFAULT_GOAL_BIAS, OMPLOptions, make_ompl_planner

    rrt = config.planner
    goal_bias = rrt.goal_bias if name == "ompl-rrt" else OMPL_DEFAULT_GOAL_BIAS
    options = OMPLOptions(max_iterations=rrt.max_iterations, goal_bias=goal_bias,
                          hold_steps=tuple(rrt.hold_steps))
    planner = make_ompl_planner(name, build.nominal_model(config.system), options)
    planner.warm_up()
    results = _plan_all(planner, config, problems)
    return _summary(*zip(*results, strict=True)), results


def compare_with_ompl(ours: list, theirs: list) -> dict:
    """Ratios on the same problems: time-to-solution where both solved, and success rates."""
    t_ours, _, ok_ours = (np.asarray(x) for x in zip(*ours, strict=True))
    t_theirs, _, ok_theirs = (np.asarray(x) for x in zip(*theirs, strict=True))
    both = ok_ours & ok_theirs

    def ratio(statistic):
        return float(statistic(t_theirs[both]) / statistic(t_ours[both])) if both.any() \
            else math.nan

    return {
        "n_problems": int(both.size),
        "n_solved_by_both": int(both.sum()),
        "speedup_median_time_to_solution": ratio(np.median),
        "speedup_mean_time_to_solution": ratio(np.mean),
        "success_ratio": float(ok_ours.mean() / ok_theirs.mean()) if ok_theirs.any()
        else math.inf,
    }


def bench_ompl_planners(config, problems: list, ours: list, names=None) -> dict:
    """The OMPL planners ``names`` (default: every one) against ours on ``problems`` (our
    results on them: ``ours``)."""
    from cct_drake.planners.ompl import PLANNERS

    out = {"ours_on_the_same_problems": _summary(*zip(*ours, strict=True)), "planners": {}}
    for name in names or PLANNERS:
        summary, theirs = bench_ompl(config, problems, name)
        out["planners"][name] = {**summary, **compare_with_ompl(ours, theirs)}
    return out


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
    _planner(config)  # compiled before the pools fork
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
    # DataFrame.equals: a NaN (a figure of a problem without a plan) equals a NaN
    same = [pd.DataFrame(rs).drop(columns="planning_time_s") for rs in rows.values()]
    out["identical_results"] = all(s.equals(same[0]) for s in same)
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
            same = ompl["ours_on_the_same_problems"]
            lines.append(f"{name:10} {'RRT on the OMPL problems: success':34} "
                         f"{same['success_rate']:12.2f}  (median "
                         f"{1e3 * same['median_time_to_solution_s']:.2f} ms)")
            for planner, o in ompl["planners"].items():
                lines += [
                    f"{name:10} {planner + ' success rate':34} {o['success_rate']:12.2f}",
                    f"{name:10} {planner + ' median time-to-sol. (ms)':34} "
                    f"{1e3 * o['median_time_to_solution_s']:12.2f}",
                    f"{name:10} {'ours vs ' + planner + ', median':34} "
                    f"{o['speedup_median_time_to_solution']:12.1f}x (mean "
                    f"{o['speedup_mean_time_to_solution']:.1f}x; on {o['n_solved_by_both']}/"
                    f"{o['n_problems']} solved by both; success ours / theirs "
                    f"{o['success_ratio']:.2f})",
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
    parser.add_argument("--systems", nargs="+", default=list(DEFAULT_SYSTEMS),
                        choices=list(SYSTEMS))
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
    parser.add_argument("--ompl-planners", nargs="+", metavar="NAME",
                        help="only these OMPL planners (default: ompl-rrt, ompl-kpiece, "
                             "ompl-est)")
    parser.add_argument("--rrt-metric", choices=["model", "euclidean"],
                        help="our RRT's planner.metric (default: the config's); OMPL's is "
                             "always euclidean")
    parser.add_argument("--out", type=Path, help="write the report as JSON")
    args = parser.parse_args(argv)

    report = {
        "cct_drake_version": cct_drake.__version__,
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "note": "timings are noisy on a shared machine",
        # what produced the figures, for the generated docs/speed.md (experiments/make_docs.py)
        "argv": ["experiments/bench.py", *(sys.argv[1:] if argv is None else argv)],
        "load_average": os.getloadavg()[0],
        "systems": {},
    }
    for name in args.systems:
        path = args.configs / SYSTEMS[name]
        if not path.exists():
            print(f"{name}: {path} not found, skipped", file=sys.stderr)
            continue
        config = load_config(path)
        if args.rrt_metric is not None:
            config = config.model_copy(update={"planner": dataclasses.replace(
                config.planner, metric=args.rrt_metric)})
        entry = {"config": str(path), "max_iterations": config.planner.max_iterations,
                 "rrt_metric": config.planner.metric}
        entry["rrt"], problems, results = bench_rrt(config, args.rrt_problems)
        if not args.no_ompl:
            try:
                import ompl  # noqa: F401
            except ImportError:
                entry["ompl"] = {"skipped": "ompl is not installed (pip install -e \".[ompl]\")"}
            else:
                k = min(args.ompl_problems, len(problems))
                entry["ompl"] = bench_ompl_planners(config, problems[:k], results[:k],
                                                     args.ompl_planners)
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
