"""Every script under experiments/ runs end to end, as a user runs it, on the smallest inputs
that still take it through its whole path.

The benchmark and analysis scripts import the package's internals (workflows, kernels,
calibration and export formats) but no other test runs them, so a refactoring of the package
breaks them silently (two benchmark scripts once did). Each case here runs one script in a
fresh process (``sys.executable``, from the repository root, one BLAS thread) with tiny problem
counts and repeats, its outputs in pytest's ``tmp_path``, and asserts that it exits 0, prints
no traceback and prints its characteristic result lines (and, where it writes files, what
they hold). Every case also checks that the repository's working tree is unchanged after the
run: a script writes only where it is told to.

Setup steps that are not the script under test (a run directory, a plan export) go through
the ``cct-drake`` CLI on small configs made in ``tmp_path`` (:func:`cli_helpers.config_file`).
A new script joins :data:`CASES` (a function named after it) or :data:`LEFT_OUT` (with the
reason); :func:`test_every_script_is_run_or_left_out` fails otherwise.
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from cli_helpers import CONFIGS, QUICK, config_file

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"
TIME_LIMIT_S = 600
"""A hung script fails its test instead of blocking the suite."""
LEFT_OUT = {
    "bench_startup.py": "times fresh processes: four calibrations, then six commands run "
                        "twice each even with --repeats 1 --no-cold; about 50 s on 2 cores and "
                        "no flag shrinks it (the commands it times, import, --help and solve, "
                        "are run by test_imports.py, test_cli_surface.py and test_cli.py)",
    "make_docs.py": "run through its main() by test_docs.py, which also checks that the "
                    "generated pages are what it writes",
}
"""Scripts not run here, and why."""


def _run(argv: list, tmp_path: Path, returncode: int = 0) -> str:
    """Run ``argv`` from the repository root; assert its exit code and a stderr without a
    traceback; return its stdout."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "TMPDIR": str(tmp_path)}
    done = subprocess.run([str(a) for a in argv], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=TIME_LIMIT_S)
    shown = f"stdout:\n{done.stdout}\nstderr:\n{done.stderr}"
    assert done.returncode == returncode, shown
    assert "Traceback" not in done.stderr, shown
    return done.stdout


def script(tmp_path: Path, name: str, *args, returncode: int = 0) -> str:
    """Run ``experiments/name`` with ``args`` (:func:`_run`); return its stdout."""
    return _run([sys.executable, EXPERIMENTS / name, *args], tmp_path, returncode)


def cli(tmp_path: Path, *args) -> str:
    """Run ``cct-drake args`` (:func:`_run`); return its stdout."""
    return _run([sys.executable, "-m", "cct_drake.cli", *args], tmp_path)


def expect(stdout: str, *patterns: str) -> None:
    """Every regular expression of ``patterns`` matches a line of ``stdout``."""
    for pattern in patterns:
        assert re.search(pattern, stdout, flags=re.M), f"{pattern!r} not in:\n{stdout}"


# --- benchmarks -------------------------------------------------------------------------------

def bench(tmp_path):
    out = tmp_path / "bench.json"
    stdout = script(tmp_path, "bench.py", "--systems", "dubins", "--rrt-problems", "3",
                    "--ompl-problems", "2", "--throughput-problems", "2",
                    "--calibration-problems", "2", "--workers", "2", "--out", out)
    expect(stdout, r"^dubins +RRT solves/s +\d", r"ours vs ompl-rrt, median +\S+x",
           r"test problems/s, 2 worker\(s\)", r"speedup 2 vs 1 +\d")
    dubins = json.loads(out.read_text())["systems"]["dubins"]
    assert dubins["rrt"]["n_calls"] == 3
    assert set(dubins["ompl"]["planners"]) == {"ompl-rrt", "ompl-kpiece", "ompl-est"}
    # one child seed per test problem: the rows do not depend on the number of workers
    assert dubins["throughput"]["identical_results"] is True


def bench_closed_loop(tmp_path):
    # the Δt = 0.01 s quadrotor under the closed-loop config's LQR law: the same path as the
    # default Δt = 0.001 s config at a tenth of the plan length
    law = yaml.safe_load((CONFIGS / "quadrotor_closed_loop.yaml").read_text())["execution"]
    config = config_file(tmp_path, {"execution": law, "calibration": {
        "plans_per_problem": 2, "score": "full-state"}}, base=CONFIGS / "quadrotor_dt0.01.yaml")
    stdout = script(tmp_path, "bench_closed_loop.py", config, "--problems", "1",
                    "--repeats", "1")
    expect(stdout, r"lqr gains for a 250-step plan on LearnedModel: .* ms wall",
           r"^tracking along 1 RRT plans", r"^ +\d+ +\d+\.\d+ +\d+\.\d+ +\d+\.\d+",
           r"^calibration of 1 problems, 1 process: open loop .* lqr .*x CPU")


def bench_maps(tmp_path):
    stdout = script(tmp_path, "bench_maps.py", "--problems", "3", "--ompl-problems", "2",
                    "--repeat", "1")
    expect(stdout, r"^free area: polygons \d+\.\d+, circles \d+\.\d+",
           r"^rrt: polygons median .*; ratio \d+\.\d+", r"^ompl-rrt on polygons: median .*x",
           r"^rrt\+trajopt: polygons median \d+\.\d+ s")


def bench_nearest(tmp_path):
    stdout = script(tmp_path, "bench_nearest.py", "--nodes", "50", "--trees", "1",
                    "--repeats", "1")
    expect(stdout, r"^50 queries on a growing tree .*\(same nodes returned\)",
           r"^plain scan .* ms, bounded scan .* ms \(\d+\.\dx\)")


def profile_rrt_call(tmp_path):
    stdout = script(tmp_path, "profile_rrt_call.py", "--problems", "3", "--repeat", "1")
    expect(stdout, r"^\d of 3 problems solved; median iterations \d+",
           r"^  search +\d+\.\d{3} ms$", r"^  whole call +\d+\.\d{3} ms$")


def bench_occupancy_map(tmp_path):
    stdout = script(tmp_path, "bench_occupancy_map.py")
    expect(stdout, r"^100 x 100 cells, tolerance 0 cell: .* s per load",
           r"^1000 x 1000 cells, tolerance 1 cell: .* s per load; workspace \d+ vertices, "
           r"\d+ obstacles")


def bench_polygon_routes(tmp_path):
    stdout = script(tmp_path, "bench_polygon_routes.py", "--problems", "2", "--points", "50",
                    "--group-points", "10")
    expect(stdout, r"^world: 20 polygons, \d+ Drake prisms",
           r"^one evaluation of 10 points x 20 polygons: ours .* ms, drake .* ms "
           r"\(\d+x\), drake with threshold 3 .* ms", r"^rrt\+trajopt, ours terms: .* solved \d/2",
           r"^rrt\+trajopt, drake \(threshold 3\) terms: .* solved \d/2",
           r"^drake over ours, median: .*x")
    # both routes compute the same function
    values, gradients = re.search(r"agreement at 50 free points: values (\S+), gradients (\S+)",
                                  stdout).groups()
    assert float(values) < 1e-9 and float(gradients) < 1e-9, stdout


def bench_quadrotor(tmp_path):
    # not quadrotor.yaml: its rrt+trajopt solve alone takes about 35 s
    stdout = script(tmp_path, "bench_quadrotor.py", CONFIGS / "quadrotor_dt0.01.yaml",
                    "--problems", "1")
    expect(stdout, r"quadrotor_dt0\.01\.yaml: N = 75000, H = 250",
           r"^LearnedModel rrt +\d/1", r"^PlanarQuadrotor rrt +\d/1",
           r"^LearnedModel rrt\+trajopt +\d/1")


def bench_recorded(tmp_path):
    stdout = script(tmp_path, "bench_recorded.py", "--problems", "2", "--plans", "2",
                    "--steps", "20")
    for name in ("JSON Lines", "CSV"):
        expect(stdout, rf"^{name}: calibrating from 4 recorded executions of 20 steps with "
                       r"5 scores: .* s elapsed")


def bench_trajopt(tmp_path):
    stdout = script(tmp_path, "bench_trajopt.py", "--problems", "2")
    expect(stdout, r"^2 problems, q=0\.5", *(rf"^{name} +\d/2 " for name in
                                              ("rrt", r"rrt\+trajopt", "trajopt")))


# --- analysis ---------------------------------------------------------------------------------

TINY_SETS = ["--set", "calibration.n_problems=4", "--set", "calibration.plans_per_problem=2",
             "--set", "evaluation.n_problems=3"]
"""calibration_draws.py's overrides that make a draw of the quick config take a second."""


def calibration_draws(tmp_path):
    csv = tmp_path / "draws.csv"
    stdout = script(tmp_path, "calibration_draws.py", QUICK, "--draws", "2", "--betas", "0.05",
                    "--alphas", "0.5", *TINY_SETS, "--workers", "1", "--csv", csv)
    expect(stdout, r"^draw 2/2 \(seed 2\) done", r"^mean over the draws:",
           r"^minimum over the draws:", r"^beta=0.05 +full-state +0.5 ")
    frame = pd.read_csv(csv)
    assert sorted(frame.seed.unique()) == [1, 2] and set(frame.score) == {"full-state"}


def guarantee_table(tmp_path):
    csv = tmp_path / "draws.csv"
    script(tmp_path, "calibration_draws.py", QUICK, "--draws", "1", "--alphas", "0.5", "0.1",
           *TINY_SETS, "--workers", "1", "--csv", csv)
    stdout = script(tmp_path, "guarantee_table.py", csv)
    expect(stdout, r"^ *score +system +1-alpha +n ", r"^ *full-state +beta=0.2 +0.9 ",
           r"^\d+/\d+ cells with plans hold coverage and completion >= 1 - alpha - 2 SE")
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(csv, run / "summary.csv")  # a run directory's summary
    stdout = script(tmp_path, "guarantee_table.py", run, "--markdown",
                    "--calibration-size", "3")
    expect(stdout, r"^\| score \| system \| 1-alpha \| n \|", r"^\|---\|",
           r"^\d+/\d+ cells with plans hold coverage and completion >= 1 - alpha - 3 SE")


def closed_loop_table(tmp_path):
    changes = {"system": {"true_systems": [{"label": "gain=0.97", "turn_gain": 0.97}]},
               "calibration": {"n_problems": 4, "plans_per_problem": 2,
                               "score": ["full-state", {"name": "auto", "fit_fraction": 0.5}]},
               "evaluation": {"n_problems": 3, "alphas": [0.5, 0.1]}}
    closed = config_file(tmp_path, changes, "closed.yaml",
                         CONFIGS / "dubins_mismatches_closed_loop.yaml")
    data = yaml.safe_load(closed.read_text())
    del data["execution"]
    opened = tmp_path / "open.yaml"
    opened.write_text(yaml.safe_dump(data))
    for config in (closed, opened):
        cli(tmp_path, "experiment", config, "--out", tmp_path / config.stem, "--workers", "1",
            "--quiet")
    stdout = script(tmp_path, "closed_loop_table.py", tmp_path / "closed", "--open",
                    tmp_path / "open", "--levels", "0.5")
    expect(stdout, r"^\| true system \| score \| 1-α \| n \| k \|",
           r"^\| gain=0.97 \| auto \| 0.500 \| \d+ \|",
           r"^\d+ of \d+ cells with plans hold .*; \d+ without plans",
           r"^\| true system \| score \| q @0.5 open / closed \| success @0.5 open / closed \|",
           r"^\| beta=0.05 \| full-state \| \S+ / \S+ \|")


def map_guarantee(tmp_path):
    # the map's path made absolute: the copy of the config lives elsewhere
    config = config_file(tmp_path, {
        "problems": {"map": str(EXPERIMENTS / "maps" / "corridor.wkt")},
        "calibration": {"n_problems": 7, "plans_per_problem": 2},  # auto fits on 0.3 x 7 -> 2
        "evaluation": {"n_problems": 3, "alphas": [0.5]}},
        "map_corridor.yaml", CONFIGS / "map_corridor.yaml")
    out = tmp_path / "out"
    stdout = script(tmp_path, "map_guarantee.py", config, "--out", out, "--workers", "1")
    expect(stdout, r"^## map_corridor$", r"^ *drift=0.003 +auto +0.5 ",
           r"^\d+/\d+ cells with plans hold coverage and completion >= 1 - alpha - 3 SE; "
           r"\d+ cells without plans")
    table = pd.read_csv(out / "map_corridor" / "guarantee.csv")
    assert set(table.score) == {"full-state", "position", "displacement-normalized", "auto"}
    assert (out / "map_corridor" / "summary.csv").is_file()


def noise_scaling(tmp_path):
    stdout = script(tmp_path, "noise_scaling.py")
    for dt in ("0.01", "0.005", "0.0025", "0.001"):
        expect(stdout, rf"^dt = {dt}: q0.9 full-state \[.*exponent in T at 2-2.5 s: full "
                       r"\d+\.\d+")


def tightened_success(tmp_path):
    stdout = script(tmp_path, "tightened_success.py", CONFIGS / "dubins.yaml",
                    EXPERIMENTS / "calibrations" / "dubins_beta=0.05.json", "--problems", "2")
    expect(stdout, r"^q = \d+\.\d+: \d of 2 tightened problems feasible at the start",
           r"^as configured: \d/\d solved", r"^\{'goal_bias': 0.2\}: \d/\d solved",
           r"^\{'max_iterations': 8000\}: \d/\d solved")


def time_weight(tmp_path):
    stdout = script(tmp_path, "time_weight.py", QUICK, "--weights", "0", "8", "--problems", "2")
    expect(stdout, r"^time_weight 0: solved \d/2, median plan", r"^time_weight 8: solved \d/2",
           r"^one compiled step of dubins: \d+\.\d+ us")


def make_occupancy_map(tmp_path):
    # It rewrites the shipped map beside itself: run a copy, whose maps/ is in tmp_path.
    copy = tmp_path / "make_occupancy_map.py"
    shutil.copy(EXPERIMENTS / "make_occupancy_map.py", copy)
    (tmp_path / "maps").mkdir()
    _run([sys.executable, copy], tmp_path)
    for name in ("office.pgm", "office.yaml"):  # the shipped map is what the script draws
        assert (tmp_path / "maps" / name).read_bytes() == \
            (EXPERIMENTS / "maps" / name).read_bytes(), name


def robot_standin(tmp_path):
    config = config_file(tmp_path, {"calibration": {"n_problems": 3, "plans_per_problem": 2}},
                         base=EXPERIMENTS / "recorded_standin.yaml")
    export, executions = tmp_path / "export", tmp_path / "executions.jsonl"
    cli(tmp_path, "export-plans", config, "--out", export, "--workers", "1", "--quiet")
    plans = [json.loads(line) for line in (export / "plans.jsonl").read_text().splitlines()]
    solved = sum(plan["controls"] is not None for plan in plans)
    assert solved
    stdout = script(tmp_path, "robot_standin.py", export / "plans.jsonl", "--out", executions)
    expect(stdout, rf"^{solved} executions -> ")
    records = [json.loads(line) for line in executions.read_text().splitlines()]
    assert all(-math.pi <= s[2] <= math.pi for r in records for s in r["states"])  # wrapped
    # the package reads what the stand-in recorded
    expect(cli(tmp_path, "calibrate", config, "--plans", export, "--executions", executions,
               "--out", tmp_path / "cal.json", "--quiet"), r"^calibrated in ")


def recorded_guarantee(tmp_path):
    # 6 test problems: the fewest that give certified plans to execute on the stand-in
    out = tmp_path / "out"
    stdout = script(tmp_path, "recorded_guarantee.py", "--out", out, "--draws", "1",
                    "--test-problems", "6", "--workers", "1")
    expect(stdout, r"^draw 0:", r"^ *level +n +m +coverage", r"^\d/3 levels hold$")
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["1-alpha"]) == [0.5, 0.7, 0.9]
    assert summary["certified plans (mean)"].max() > 0, summary
    assert len(pd.read_csv(out / "draw_0" / "test_plans.csv")) == 6 * 3


def record_output(tmp_path):
    record = tmp_path / "record.json"
    stdout = script(tmp_path, "record_output.py", record, "--", sys.executable,
                    EXPERIMENTS / "bench_nearest.py", "--nodes", "20", "--trees", "1",
                    "--repeats", "1")
    expect(stdout, r"\(same nodes returned\)")  # the command's output, passed through
    kept = json.loads(record.read_text())
    assert kept["kind"] == "cct_drake.output_record/1" and kept["returncode"] == 0
    assert kept["command"].startswith("OPENBLAS_NUM_THREADS=1 ")
    assert kept["stdout"] == stdout
    assert kept["commit"]  # which code it measured (this checkout's HEAD)
    # a failing command leaves the record as it was
    before = record.read_text()
    _run([sys.executable, EXPERIMENTS / "record_output.py", record, "--", sys.executable,
          EXPERIMENTS / "bench_nearest.py", "--nodes", "0"], tmp_path, returncode=2)
    assert record.read_text() == before


def check_tables(tmp_path):
    # the suite's quickest case; compare must find a run identical to itself and a changed
    # cell in a copy
    before, after = tmp_path / "before", tmp_path / "after"
    expect(script(tmp_path, "check_tables.py", "run", "--out", before, "--workers", "1",
                  "--cases", "matched"), r"^matched: results, summary -> ")
    expect(script(tmp_path, "check_tables.py", "compare", before, before),
           r"^matched/summary\.csv: identical$", r"^all tables identical$")
    shutil.copytree(before, after)
    summary = pd.read_csv(after / "matched" / "summary.csv")
    summary.loc[0, "coverage"] = 2.0
    summary.to_csv(after / "matched" / "summary.csv", index=False)
    expect(script(tmp_path, "check_tables.py", "compare", before, after, returncode=1),
           r"^matched/summary\.csv: DIFFERENT in 1 cells; row 0 coverage",
           r"^matched/results\.csv: identical$", r"^1 tables differ$")


CASES = [bench, bench_closed_loop, bench_maps, bench_nearest, profile_rrt_call,
         bench_occupancy_map,
         bench_polygon_routes, bench_quadrotor, bench_recorded, bench_trajopt,
         calibration_draws, guarantee_table, closed_loop_table, map_guarantee, noise_scaling,
         tightened_success, time_weight, make_occupancy_map, robot_standin, recorded_guarantee,
         record_output, check_tables]
"""One function per script, named after it: it runs the script and checks what it printed."""


def _working_tree() -> dict[str, int]:
    """Every file git would see as part of the repository (tracked, or untracked and not
    ignored; caches are ignored) and its modification time (ns)."""
    names = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                            "--exclude-standard"], cwd=ROOT, capture_output=True, check=True,
                           text=True).stdout.split("\0")
    return {name: (ROOT / name).stat().st_mtime_ns for name in names
            if name and (ROOT / name).exists()}


def test_every_script_is_run_or_left_out():
    scripts = {path.name for path in EXPERIMENTS.glob("*.py")}
    covered = {f"{case.__name__}.py" for case in CASES}
    assert scripts == covered | set(LEFT_OUT), scripts ^ (covered | set(LEFT_OUT))
    assert not covered & set(LEFT_OUT)


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=[case.__name__ for case in CASES])
def test_script_runs_end_to_end(case, tmp_path):
    tree = _working_tree()
    case(tmp_path)
    assert _working_tree() == tree, "the script changed files of the repository"
