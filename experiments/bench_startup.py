"""Wall time of interactive commands from a fresh process: import, --help, single solves.

Each command runs as a new process, as a user runs it: the median of ``--repeats`` runs with
a warm cache (after one untimed run that fills it), and one run with a cold cache (fresh,
empty ``CCT_DRAKE_CACHE_DIR`` and ``NUMBA_CACHE_DIR``: the first run on a machine, which
compiles every numba function). Prints a Markdown table of wall and CPU times and the load
average, since wall times mean something only on an otherwise idle machine::

    python experiments/bench_startup.py            # about 1.5 minutes on 2 cores
    python experiments/bench_startup.py --no-cold  # warm figures only
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent
CLI = str(Path(sys.executable).with_name("cct-drake"))
DUBINS = (ROOT / "configs" / "dubins_quick.yaml",
          ["--seed", "3", "--alpha", "0.2", "--beta", "0.05"])
# Seed 5: a problem where the RRT seed of rrt+trajopt (2,000 iterations, the default when the
# config names no rrt+trajopt options) finds a plan, so the trajectory optimizer runs too. The
# time-normalized score: at alpha = 0.2 the full-state radius leaves no free start.
QUADROTOR = (ROOT / "configs" / "quadrotor_quick.yaml",
             ["--seed", "5", "--alpha", "0.2", "--score", "time-normalized"])
CALIBRATION_PROBLEMS = 20
"""Calibration problems of the files the solves read (the quick configs' own number): the
radius, hence the tightened problem a solve plans on, depends on it."""


def calibration_file(folder: Path, case: tuple, planner: str) -> Path:
    """A calibration of ``case``'s config made with ``planner``'s own plans (the planner a
    solve deploys must be the one its calibration was made with), on few problems."""
    import yaml

    config_path, _ = case
    config = yaml.safe_load(config_path.read_text())
    config["calibration"]["n_problems"] = CALIBRATION_PROBLEMS
    small = folder / f"{config_path.stem}.yaml"
    small.write_text(yaml.safe_dump(config))
    out = folder / f"{config_path.stem}_{planner}.json"
    subprocess.run([CLI, "calibrate", str(small), "--planner", planner, "--out", str(out),
                    "--quiet"], check=True, stdout=subprocess.DEVNULL)
    return out


def commands(folder: Path) -> dict[str, list[str]]:
    """The timed commands; the solves' calibration files are made in ``folder`` first."""
    out = {'python -c "import cct_drake"': [sys.executable, "-c", "import cct_drake"],
           "cct-drake --help": [CLI, "--help"]}
    for name, case in (("dubins_quick", DUBINS), ("quadrotor_quick (learned model)", QUADROTOR)):
        for planner in ("rrt", "rrt+trajopt"):
            cal = calibration_file(folder, case, planner)
            out[f"solve {name} --planner {planner}"] = [
                CLI, "solve", str(case[0]), *case[1], "--planner", planner, "--calibration",
                str(cal), "--quiet"]
    return out


def timed(argv: list[str], env: dict | None = None) -> tuple[float, float]:
    """Wall and CPU seconds (user + system, the process and its children) of ``argv``.

    The CPU time is what the wall time would be on an idle machine for a process that runs
    on one core, which these do (a solve starts no pool), so it is printed beside the wall
    time as the figure that other jobs on the machine disturb least.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def cold(argv: list[str]) -> tuple[float, float]:
    """:func:`timed` with empty compiled-code caches."""
    with tempfile.TemporaryDirectory() as ours, tempfile.TemporaryDirectory() as numbas:
        return timed(argv, {**os.environ, "CCT_DRAKE_CACHE_DIR": ours,
                            "NUMBA_CACHE_DIR": numbas})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="Warm runs per command.")
    parser.add_argument("--no-cold", action="store_true", help="Skip the cold-cache runs.")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}, cores: {os.cpu_count()}")
    print(f"| command | warm: wall, median of {args.repeats} (s) | warm: CPU (s) "
          "| cold cache: wall (s) | cold cache: CPU (s) |")
    print("| --- | --- | --- | --- | --- |")
    folder = Path(tempfile.mkdtemp(prefix="cct_bench_startup_"))
    for label, argv in commands(folder).items():
        timed(argv)  # fills the cache
        runs = [timed(argv) for _ in range(args.repeats)]
        warm = [statistics.median(column) for column in zip(*runs, strict=True)]
        first = ["-", "-"] if args.no_cold else [f"{t:.2f}" for t in cold(argv)]
        print(f"| `{label}` | {warm[0]:.2f} | {warm[1]:.2f} | {first[0]} | {first[1]} |",
              flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
