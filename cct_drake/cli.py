"""The ``cct-drake`` command line: calibrate, solve, run experiments, compare planners.

Bad input (a config error, an unknown option value, an unreadable calibration) ends with a
one-line message on stderr and exit code 2. Result directories carry the resolved config, the
seed and the package version, so every run can be replayed.
"""

from __future__ import annotations

import json
import logging
import platform
import sys
import time
from contextlib import contextmanager
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
import yaml

import cct_drake

if TYPE_CHECKING:  # the commands import the config module: --help stays fast without it
    from cct_drake.config import ExperimentConfig

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help=__doc__.splitlines()[0])

ConfigArg = Annotated[Path, typer.Argument(help="YAML experiment config.")]
WorkersOpt = Annotated[
    int | None, typer.Option("--workers", min=1, help="Processes to use (default: all cores).")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", help="No progress bars.")]
ExecutorOpt = Annotated[
    str, typer.Option("--executor", help="Where tasks run: 'local' (process pool) or 'dask'.")
]
AddressOpt = Annotated[
    str | None,
    typer.Option("--address", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786."),
]
CacheOpt = Annotated[
    Path | None,
    typer.Option("--cache", help="SQLite calibration cache shared between runs "
                 "(reused when seed/system/problems/planner/calibration are unchanged)."),
]
PlannerOpt = Annotated[
    str | None,
    typer.Option("--planner", help="rrt, trajopt or rrt+trajopt: options from the config's "
                 "planners list or planner section, else defaults (default: the config's)."),
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="Continue the run stored in --out (same config).")
]
STORE_NAME = "store.sqlite"


class UsageError(Exception):
    """Bad input from the command line: reported in one line, exit code 2."""


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def reports_bad_input(fn):
    """Turn config and input errors into a one-line message and exit code 2."""

    @wraps(fn)
    def wrapper(*args, **kwargs):
        from cct_drake.config import ConfigError

        try:
            return fn(*args, **kwargs)
        except (ConfigError, UsageError) as err:
            _fail(str(err))
        except (ValueError, OSError) as err:
            _fail(f"{type(err).__name__}: {err}")

    return wrapper


def _provenance(config: ExperimentConfig, command: str, started: float, **extra) -> dict:
    """Who made a result and when (``started``: the ``time.time()`` the command began)."""
    return {
        "command": command,
        "cct_drake_version": cct_drake.__version__,
        "python": platform.python_version(),
        "seed": config.seed,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        **extra,
    }


def _write_run(out: Path, config: ExperimentConfig, command: str, calibrations: dict,
               started: float, elapsed: float, executor: str, address: str | None,
               workers: int | None, resume: bool) -> None:
    """What a batch command leaves in OUT beside its tables: config.yaml, the calibrations
    and run.json."""
    from cct_drake.workflows.executors import default_workers

    _write_config(config, out)
    for label, cal in calibrations.items():
        cal.save(out / f"calibration_{label}.json")
    run = _provenance(config, command, started, executor=executor, address=address,
                      workers=(workers or default_workers()) if executor == "local" else None,
                      resumed=resume, elapsed_s=round(elapsed, 2))
    (out / "run.json").write_text(json.dumps(run, indent=1))


def _warn_unplanned(calibrations: dict) -> None:
    """Say on stderr which calibrations had more than 5 % of problems without a plan."""
    from cct_drake.conformal import unplanned_warning

    for label, cal in calibrations.items():
        warning = unplanned_warning(cal)
        if warning:
            typer.echo(f"calibration {label}: {warning}", err=True)


def _write_config(config: ExperimentConfig, out: Path) -> None:
    (out / "config.yaml").write_text(yaml.safe_dump(config.model_dump(mode="json"),
                                                    sort_keys=False))


def _executor(name: str, workers: int | None, address: str | None):
    from cct_drake.workflows.executors import make_executor

    try:
        return make_executor(name, workers, address)
    except ValueError as err:
        raise UsageError(str(err)) from None
    except OSError as err:  # no scheduler at --address
        raise UsageError(f"--address {address}: cannot connect ({err})") from None


def _open_run_store(out: Path, config: ExperimentConfig, resume: bool):
    """The result store of the run in ``out``, bound to ``config``."""
    from cct_drake.workflows.store import ResultStore, StoreBusy, StoreMismatch

    path = out / STORE_NAME
    if path.exists() and not resume:
        raise UsageError(
            f"--out {out} already holds a run ({STORE_NAME}); pass --resume to continue it "
            "or choose another --out"
        )
    store = ResultStore(path)
    try:
        resumed = store.bind_run(config)
    except StoreMismatch as err:
        store.close()
        raise UsageError(f"--resume: {err}") from None
    except StoreBusy as err:
        store.close()
        raise UsageError(f"--out {out}: {err}") from None
    if resume:
        counts = store.counts()
        typer.echo(f"resuming {out}: {counts.get('calibration', 0)} calibration and "
                   f"{counts.get('test', 0)} test problems already finished"
                   if resumed else f"nothing to resume in {out}; starting", err=True)
    return store


@contextmanager
def _run_in(out: Path, config: ExperimentConfig, resume: bool, executor: str, workers,
            address):
    """The executor and the bound result store of a run in ``out``, closed afterwards.

    The executor comes first: a bad ``--executor``/``--address`` must not leave a bound store
    behind.
    """
    with _executor(executor, workers, address) as ex:
        out.mkdir(parents=True, exist_ok=True)
        store = _open_run_store(out, config, resume)
        try:
            yield ex, store
        finally:
            store.close()


def _planner_config(config: ExperimentConfig, name: str):
    """The options of planner ``name`` as the config gives them (``--planner``)."""
    from cct_drake.config import ConfigError

    try:
        return config.planner_named(name)
    except ConfigError as err:
        raise UsageError(f"--planner: {err}") from None


def _solve_calibration(path: Path | None, config: ExperimentConfig, planner_config,
                       beta: float | None, score: str | None, workers, quiet):
    """The calibration ``solve`` certifies with, and its true system.

    From ``path`` (the true system is the file's; ``--beta`` chooses or checks it), else
    calibrated here with the deployed planner's own plans.
    """
    from cct_drake.conformal import unplanned_warning
    from cct_drake.workflows.calibrate import calibrate
    from cct_drake.workflows.solve import calibration_for_solve, select_system

    if path is None:
        system = select_system(config, beta)
        cal = calibrate(config.model_copy(update={"planner": planner_config}), workers,
                        progress=not quiet)[system.label]
    else:
        try:
            cal, system = calibration_for_solve(path, config, planner_config, beta, score)
        except OSError as err:
            raise UsageError(f"--calibration {path}: cannot read ({err.strerror})") from None
        except ValueError as err:
            raise UsageError(f"--calibration {path}: {err}") from None
        typer.echo(f"loaded calibration {path} ({cal.label}, {cal.score.name}, {cal.method})",
                   err=True)
    warning = unplanned_warning(cal)
    if warning:
        typer.echo(warning, err=True)
    return cal, system


@app.command()
@reports_bad_input
def calibrate(
    config_path: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Calibration JSON to write.")],
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    store_path: Annotated[
        Path | None,
        typer.Option("--store", help="SQLite result store: resumes and reuses calibrations."),
    ] = None,
    planner: PlannerOpt = None,
):
    """Build the calibration set of CONFIG and write it to OUT, one JSON file.

    The file holds one calibration per true system and score, each with the identity it is
    bound to (true system, nominal model, problems, planner, score, method); ``solve
    --calibration OUT`` reads it (``--beta`` chooses among several true systems). The plans
    come from ``--planner`` (default: the config's planner): calibrate with the planner you
    deploy. With ``--store`` every finished problem is kept there, so a killed calibration
    resumes and a finished one is reused.
    """
    from cct_drake.config import load_config
    from cct_drake.conformal import save_calibrations, unplanned_warning
    from cct_drake.workflows.calibrate import calibrate_scores
    from cct_drake.workflows.store import ResultStore

    config = load_config(config_path)
    if planner is not None:
        config = config.model_copy(update={"planner": _planner_config(config, planner)})
    started, start = time.time(), time.perf_counter()
    store = None if store_path is None else ResultStore(store_path)
    try:
        with _executor(executor, workers, address) as ex:
            calibrations = calibrate_scores(config, workers, progress=not quiet, store=store,
                                            executor=ex)
    finally:
        if store is not None:
            store.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    for (label, score), cal in calibrations.items():
        cal.metadata["provenance"] = _provenance(config, "calibrate", started)
        alpha = config.evaluation.alphas[-1]
        typer.echo(f"{label} ({score}, {cal.method}): q at 1-alpha={1 - alpha:g} is "
                   f"{cal.q(alpha):.4g} (n={cal.n_scores(alpha)})")
        warning = unplanned_warning(cal)
        if warning:
            typer.echo(f"{label} ({score}): {warning}", err=True)
    save_calibrations(out, list(calibrations.values()))
    typer.echo(f"calibrated in {time.perf_counter() - start:.1f} s -> {out}")


@app.command()
@reports_bad_input
def solve(
    config_path: ConfigArg,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Index of the test problem.")],
    alpha: Annotated[float, typer.Option("--alpha", help="Failure level in (0, 1).")],
    planner: PlannerOpt = None,
    calibration: Annotated[
        Path | None, typer.Option("--calibration", help="Calibration JSON from cct-drake "
                                  "calibrate; its true system is the one executed (default: "
                                  "calibrate here with the planner's own plans).")
    ] = None,
    beta: Annotated[
        float | None, typer.Option("--beta", help="Which true system: chooses among the "
                                   "calibration file's, or checks its one (default: the "
                                   "config's first).")
    ] = None,
    score: Annotated[
        str | None, typer.Option("--score", help="Which score of the calibration file "
                                 "(default: the config's first).")
    ] = None,
    json_path: Annotated[Path | None, typer.Option("--json", help="Write the report.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a picture.")] = None,
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
):
    """Solve test problem SEED of CONFIG at level ALPHA and report the outcome."""
    from cct_drake.config import load_config
    from cct_drake.workflows import build
    from cct_drake.workflows.solve import solve_problem

    if not 0 < alpha < 1:
        raise UsageError(f"--alpha must lie in (0, 1), got {alpha}")
    config = load_config(config_path)
    planner_config = config.planner if planner is None else _planner_config(config, planner)
    cal, system = _solve_calibration(calibration, config, planner_config, beta, score, workers,
                                     quiet)
    report = solve_problem(config, seed, alpha, cal, system,
                           build.make_planner(planner_config, build.nominal_model(config.system)))
    typer.echo(report.summary())
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(report.to_dict(), indent=1))
    if plot is not None:
        from cct_drake.viz import plot_solve

        plot.parent.mkdir(parents=True, exist_ok=True)
        plot_solve(report).savefig(plot, dpi=150, bbox_inches="tight")


@app.command()
@reports_bad_input
def experiment(
    config_path: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Result directory.")],
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    resume: ResumeOpt = False,
    cache: CacheOpt = None,
):
    """Run the paper's experiment for CONFIG: results.csv, summary.csv, figure, calibrations.

    Every finished calibration and test problem is kept in OUT/store.sqlite as it finishes;
    after an interruption (even kill -9), ``--resume`` runs only the missing problems and
    writes the same tables as an uninterrupted run.
    """
    from cct_drake.config import load_config

    config = load_config(config_path)
    result, elapsed = _run_experiment_to(config, out, workers, quiet, executor, address, resume,
                                         cache)
    cols = ["beta", "level", "q", "coverage", "planner_success_rate", "task_completion_rate",
            "baseline_task_completion_rate"]
    if result.summary.score.nunique() > 1:
        cols.insert(1, "score")
    typer.echo(result.summary[cols].round(3).to_string(index=False))
    typer.echo(f"finished in {elapsed:.1f} s -> {out}")


def _run_experiment_to(config, out: Path, workers, quiet, executor, address, resume,
                       cache: Path | None = None):
    """Run (or resume) the experiment of ``config`` and write its result directory."""
    from cct_drake.viz import plot_summary
    from cct_drake.workflows.experiment import run_experiment
    from cct_drake.workflows.store import ResultStore

    started, start = time.time(), time.perf_counter()
    with _run_in(out, config, resume, executor, workers, address) as (ex, store):
        cache_store = None if cache is None else ResultStore(cache)
        try:
            result = run_experiment(config, workers, progress=not quiet, store=store,
                                    executor=ex, calibration_store=cache_store)
        finally:
            if cache_store is not None:
                cache_store.close()
    elapsed = time.perf_counter() - start
    _warn_unplanned(result.calibrations)
    result.results.to_csv(out / "results.csv", index=False)
    result.summary.to_csv(out / "summary.csv", index=False)
    fig = plot_summary(result.summary)
    fig.savefig(out / "figure.png", dpi=150)
    fig.savefig(out / "figure.pdf")
    _write_run(out, config, "experiment", result.calibrations, started, elapsed, executor,
               address, workers, resume)
    return result, elapsed


DEFAULT_CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"


@app.command()
@reports_bad_input
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="Result directory.")],
    configs: Annotated[
        Path, typer.Option("--configs", help="Folder holding dubins.yaml and quadrotor.yaml.")
    ] = DEFAULT_CONFIGS,
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    resume: ResumeOpt = False,
    cache: CacheOpt = None,
):
    """Run the paper's case studies and write its Figure, summary.csv and report.md.

    Each case study whose config exists in CONFIGS runs into OUT/<name>/ (resumable like
    ``experiment``); a missing one is skipped with a message and marked in the outputs.
    """
    import pandas as pd

    from cct_drake.config import load_config
    from cct_drake.workflows.reproduce import (
        find_case_studies,
        report_markdown,
        reproduction_figure,
    )

    found, missing = find_case_studies(configs)
    if not found:
        raise UsageError(f"--configs {configs}: none of the case-study configs exists")
    for name, path in missing:
        typer.echo(f"{name}: {path} not found, skipped", err=True)
    configs_loaded = [(name, path, load_config(path)) for name, path in found]
    out.mkdir(parents=True, exist_ok=True)
    summaries, runs = {}, {}
    for name, path, config in configs_loaded:
        typer.echo(f"{name}: running {path}", err=True)
        result, elapsed = _run_experiment_to(config, out / name, workers, quiet, executor,
                                             address, resume, cache)
        summaries[name] = result.summary
        runs[name] = {"config": str(path), "elapsed_s": elapsed, "resumed": resume}
    pd.concat(summaries.values(), ignore_index=True).to_csv(out / "summary.csv", index=False)
    fig = reproduction_figure(summaries)
    fig.savefig(out / "figure.png", dpi=150)
    fig.savefig(out / "figure.pdf")
    (out / "report.md").write_text(report_markdown(summaries, missing, runs))
    total = sum(r["elapsed_s"] for r in runs.values())
    typer.echo(f"reproduced {', '.join(summaries)} in {total:.0f} s -> {out}/report.md")


@app.command("train-nominal")
@reports_bad_input
def train_nominal(
    config_path: Annotated[Path, typer.Argument(help="YAML training config.")],
    out: Annotated[Path, typer.Option("--out", help="Checkpoint to write (.pt).")],
    quiet: QuietOpt = False,
):
    """Train the quadrotor's learned nominal model from CONFIG and write it to OUT."""
    from cct_drake.config import TrainConfig, load_config
    from cct_drake.workflows.train_nominal import train_nominal as train

    config = load_config(config_path, TrainConfig)
    started = time.time()
    network = train(config, progress=not quiet)
    network.metadata["provenance"] = _provenance(config, "train-nominal", started)
    out.parent.mkdir(parents=True, exist_ok=True)
    network.save(out)
    val = network.metadata["validation"]
    typer.echo(f"validation on {val['n_transitions']} held-out transitions: relative RMSE "
               + ", ".join(f"{e:.2e}" for e in val["relative_rmse"]))
    typer.echo(f"trained in {network.metadata['training_time_s']:.1f} s -> {out}")


@app.command()
@reports_bad_input
def compare(
    config_path: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Result directory.")],
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    resume: ResumeOpt = False,
):
    """Compare the config's planners on the same problems: compare.csv, compare.png.

    Like ``experiment``, every finished problem is kept in OUT/store.sqlite and ``--resume``
    continues an interrupted comparison.
    """
    from cct_drake.config import load_config
    from cct_drake.viz import plot_comparison
    from cct_drake.workflows.compare import run_comparison

    config = load_config(config_path)
    started, start = time.time(), time.perf_counter()
    with _run_in(out, config, resume, executor, workers, address) as (ex, store):
        result = run_comparison(config, workers, progress=not quiet, store=store, executor=ex)
    elapsed = time.perf_counter() - start
    result.results.to_csv(out / "results.csv", index=False)
    result.summary.to_csv(out / "compare.csv", index=False)
    result.coverage.to_csv(out / "coverage_check.csv", index=False)
    plot_comparison(result.summary).savefig(out / "compare.png", dpi=150)
    _write_run(out, config, "compare", result.calibrations, started, elapsed, executor,
               address, workers, resume)
    cols = ["planner", "beta", "alpha", "planner_success_rate", "task_completion_rate",
            "coverage", "median_planning_time_s", "mean_control_effort", "fallback_count"]
    typer.echo(result.summary[cols].round(3).to_string(index=False))
    shared = config.comparison.calibration_planners
    for planner, group in result.coverage.groupby("planner", sort=False):
        sources = f"{' and '.join(shared)} plans" if shared else "its own plans"
        typer.echo(f"coverage >= 1 - alpha for {planner} plans (calibrated on {sources}, "
                   f"{config.calibration.method}): {int(group.holds.sum())}/{len(group)} "
                   "(true system, alpha) cells")
    typer.echo(f"finished in {elapsed:.1f} s -> {out}")


def _show_notices() -> None:
    """Print the package's notices (``logging``, INFO and up) on stderr as they happen.

    The library says what a long step is doing through its loggers ("compiling the RRT for
    dubins ..."); the command line is where they are shown, before the first result.
    """
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    logger = logging.getLogger("cct_drake")
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)


def main() -> None:
    """Console-script entry point."""
    _show_notices()
    try:
        app()
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)


if __name__ == "__main__":
    main()
