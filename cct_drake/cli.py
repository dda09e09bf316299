"""The cct-drake command line: calibrate, solve, run experiments, compare planners.

Every failure ends with one line on stderr: bad input (a config error, an unknown option
value, an unreadable calibration, an output path that cannot be written or that is one of the
command's inputs, a damaged store, a full disk) with exit code 2, an interruption with what
the run kept and exit code 130 (Ctrl-C) or 143 (SIGTERM). Result directories carry the
resolved config, the seed and the package version, so every run can be replayed
(:mod:`cct_drake.workflows.run_directory`); how failures are reported is
:mod:`cct_drake.cli_errors`, the checks made before any work :mod:`cct_drake.cli_checks`,
where the shipped configs are :mod:`cct_drake.cli_configs`.

Why one module of about 650 lines: typer registers every command on the one ``app`` by
decorator, and a command's signature is its options' help text; what the commands do lives
in the workflows, so what is left here is the options, their checks and the printed output.
"""

from __future__ import annotations

import json
import logging
import math
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

import cct_drake
from cct_drake import cli_recorded
from cct_drake.cli_checks import (
    PLANNER_NAMES,
    check_certifiable,
    check_planners_installed,
    check_run_dir,
    check_torch_installed,
    compared_planners,
    config_inputs,
    run_inputs,
)
from cct_drake.cli_configs import describe, shipped_configs, shown_path
from cct_drake.cli_errors import (
    HELP_OPTIONS,
    OneLineErrors,
    PlainUsage,
    UsageError,
    catch_sigterm,
    reports_bad_input,
)
from cct_drake.outputs import check_output_file

if TYPE_CHECKING:  # the commands import the config module: --help stays fast without it
    from cct_drake.config import ExperimentConfig
    from cct_drake.workflows.run_directory import RunDirectory



app = typer.Typer(cls=OneLineErrors, add_completion=False, no_args_is_help=True,
                  pretty_exceptions_enable=False, rich_markup_mode="markdown",
                  context_settings=HELP_OPTIONS)

BETA_DEFAULT = "the config's first true system; with --calibration, the file's only one"
"""--beta's default, said the same way in --help and in the README."""

ConfigArg = Annotated[
    Path, typer.Argument(metavar="CONFIG", help="YAML experiment config.", show_default=False)
]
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
                 "(reused when seed, system, problems, planner and calibration are unchanged)."),
]
PlannerOpt = Annotated[
    str | None,
    typer.Option("--planner", help=f"The planner: {PLANNER_NAMES}; its options come from the "
                 "config's planners list or planner section, else defaults (default: the "
                 "config's planner)."),
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="Continue the run stored in --out (same config).")
]
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Write into an --out that holds files which are not a "
                       "run's (files bearing the run's names are replaced).")
]



def _version(value: bool) -> None:
    if value:
        typer.echo(f"cct-drake {cct_drake.__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool | None, typer.Option("--version", callback=_version, is_eager=True,
                                  help="Print the version and exit.")
    ] = None,
    plugin: Annotated[
        list[str] | None, typer.Option("--plugin", metavar="MODULE", help="Import a plug-in "
                                       "that is not installed (a module name or a .py file) "
                                       "before the command; repeatable.")
    ] = None,
):
    """Conformal constraint tightening for motion planning: calibrate, solve, run experiments,
    compare planners."""
    from cct_drake.plugins import PluginError, load_module

    for module in plugin or ():
        try:
            load_module(module)
        except PluginError as err:
            raise typer.BadParameter(str(err), param_hint="'--plugin'") from None


def _write_record(run_dir: RunDirectory, calibrations: dict, started: float, elapsed: float,
                  executor: str, address: str | None, workers: int | None,
                  resume: bool) -> None:
    """What a batch command leaves in its run directory beside its tables: config.yaml, the
    calibrations and run.json."""
    from cct_drake.workflows.executors import default_workers
    from cct_drake.workflows.run_directory import provenance

    run = provenance(run_dir.config, run_dir.command, started, executor=executor,
                     address=address,
                     workers=(workers or default_workers()) if executor == "local" else None,
                     resumed=resume, elapsed_s=round(elapsed, 2))
    run_dir.write_record(calibrations, run)


def _warn_unplanned(calibrations: dict) -> None:
    """Say on stderr which calibrations had more than 5 % of problems without a plan."""
    from cct_drake.conformal import unplanned_warning

    for label, cal in calibrations.items():
        warning = unplanned_warning(cal)
        if warning:
            typer.echo(f"calibration {label}: {warning}", err=True)


def _executor(name: str, workers: int | None, address: str | None):
    from cct_drake.workflows.executors import make_executor

    try:
        return make_executor(name, workers, address)
    except ValueError as err:
        raise UsageError(str(err)) from None
    except OSError as err:  # no scheduler at --address
        raise UsageError(f"--address {address}: cannot connect ({err})") from None


def _check_sampleable(config: ExperimentConfig) -> None:
    """Draw the first calibration and test problems, so that a distribution with no free
    start or goal is refused before any work (and before a store exists)."""
    from cct_drake.workflows import build

    for role in ("calibration", "test"):
        build.sample_problem(config, role, 0)


def _open_store(path: Path, option: str):
    """The store at ``path`` given by ``option`` (``--cache``, ``--store``)."""
    from cct_drake.workflows.run_directory import open_store

    return open_store(path, option)


@contextmanager
def _run_in(run_dir: RunDirectory, resume: bool, executor: str, workers, address):
    """The executor and the bound result store of a run in ``run_dir``, closed afterwards.

    The executor comes first: a bad ``--executor``/``--address`` must not leave a bound store
    behind.
    """
    with (_executor(executor, workers, address) as ex,
          run_dir.running(resume, say=lambda line: typer.echo(line, err=True)) as store):
        yield ex, store


def _planner_config(config: ExperimentConfig, name: str):
    """The options of planner ``name`` as the config gives them (``--planner``)."""
    from cct_drake.config import ConfigError

    try:
        return config.planner_named(name)
    except ConfigError as err:
        raise UsageError(f"--planner: {err}") from None


def _check_calibrated_level(config: ExperimentConfig, alpha: float) -> None:
    """Refuse, before calibrating, an ``--alpha`` that the config's calibration will not hold:
    a deployment-matched or ``auto`` calibration exists at the config's levels only."""
    from cct_drake.config import AutoScoreConfig
    from cct_drake.conformal.levels import level_key
    from cct_drake.workflows.calibration import METHODS

    by_level = (METHODS[config.calibration.method].per_level
                or config.calibration.score[0].name == AutoScoreConfig.name)
    levels = {level_key(a) for a in config.evaluation.alphas}
    if by_level and level_key(alpha) not in levels:
        known = ", ".join(f"{a:g}" for a in sorted(levels))
        raise UsageError(f"--alpha {alpha:g}: this config calibrates per level, at alphas "
                         f"{known} only (evaluation.alphas)")


def _solve_calibration(path: Path | None, config: ExperimentConfig, planner_config,
                       beta: float | None, score: str | None, workers, quiet,
                       label: str | None = None):
    """The calibration ``solve`` certifies with, and its true system.

    From ``path`` (the true system is the file's; ``--beta`` or ``--true-system``, its
    ``label``, chooses or checks it), else calibrated here with the deployed planner's own
    plans.
    """
    from cct_drake.conformal import unplanned_warning
    from cct_drake.workflows.calibration import calibrate
    from cct_drake.workflows.solve import calibration_for_solve, select_system

    if path is None:
        try:
            system = select_system(config, beta, label)
        except ValueError as err:
            raise UsageError(f"--true-system: {err}" if label else str(err)) from None
        cal = calibrate(config.model_copy(update={"planner": planner_config}), workers,
                        progress=not quiet)[system.label]
    else:
        try:
            cal, system = calibration_for_solve(path, config, planner_config, beta, score,
                                                label)
        except OSError as err:
            raise UsageError(f"--calibration {path}: cannot read ({err.strerror})") from None
        except ValueError as err:
            raise UsageError(f"--calibration {path}: {err}") from None
        typer.echo(f"loaded calibration {path} ({cal.label}, {cal.score_name}, {cal.method})",
                   err=True)
    warning = unplanned_warning(cal)
    if warning:
        typer.echo(warning, err=True)
    return cal, system


@app.command(cls=PlainUsage)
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
    plans: cli_recorded.PlansOpt = None,
    executions: cli_recorded.ExecutionsOpt = None,
    missing: cli_recorded.MissingOpt = "error",
    start_tolerance: cli_recorded.StartTolOpt = 0.05,
):
    """Build the calibration set of CONFIG and write it to OUT, one JSON file.

    The file holds one calibration per true system and score, each with the identity it is
    bound to (true system, nominal model, problems, planner, score, method); solve
    --calibration OUT reads it (--beta chooses among several true systems). The plans come
    from --planner (default: the config's planner): calibrate with the planner you deploy.
    With --store every finished problem is kept there, so a killed calibration resumes and a
    finished one is reused.

    With --plans and --executions the true system is the robot that executed the plans of
    cct-drake export-plans (docs/recorded-executions.md).
    """
    from cct_drake.config import load_config
    from cct_drake.conformal import save_calibrations, unplanned_warning
    from cct_drake.workflows.calibration import calibrate_scores
    from cct_drake.workflows.run_directory import interrupted, is_interrupt, provenance

    config = load_config(config_path)
    check_output_file(out, "--out", "cal.json",
                      {**config_inputs(config_path, config), "--store": store_path,
                       "--executions": executions})
    _check_sampleable(config)
    if planner is not None:
        config = config.model_copy(update={"planner": _planner_config(config, planner)})
    check_planners_installed([config.planner.name])
    cli_recorded.check_record_options(plans, executions, store_path)
    started, start = time.time(), time.perf_counter()
    store = None if store_path is None else _open_store(store_path, "--store")
    try:
        with _executor(executor, workers, address) as ex:
            if plans is not None or executions is not None:
                calibrations = cli_recorded.recorded_calibrations(
                    config, plans, executions, missing, start_tolerance, workers, quiet, ex)
            else:
                calibrations = calibrate_scores(config, workers, progress=not quiet,
                                                store=store, executor=ex)
    except BaseException as err:
        if store is not None and is_interrupt(err):
            raise interrupted(store, "the same --store") from None
        raise
    finally:
        if store is not None:
            store.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    for (label, score), cal in calibrations.items():
        cal.metadata["provenance"] = provenance(config, "calibrate", started)
        alpha = config.evaluation.alphas[-1]
        typer.echo(f"{label} ({score}, {cal.method}): q at 1-alpha={1 - alpha:g} is "
                   f"{cal.q(alpha):.4g} (n={cal.n_scores(alpha)})")
        warning = unplanned_warning(cal)
        if warning:
            typer.echo(f"{label} ({score}): {warning}", err=True)
    save_calibrations(out, list(calibrations.values()))
    typer.echo(f"calibrated in {time.perf_counter() - start:.1f} s -> {out}")


@app.command(cls=PlainUsage)
@reports_bad_input
def solve(
    config_path: ConfigArg,
    problem: Annotated[
        int, typer.Option("--problem", "--seed", min=0, help="Index of the test problem "
                          "(--seed is its former name, kept as an alias; the RNG seed is the "
                          "config's seed).")
    ],
    alpha: Annotated[float, typer.Option("--alpha", help="Failure level in (0, 1).")],
    planner: PlannerOpt = None,
    calibration: Annotated[
        Path | None, typer.Option("--calibration", help="Calibration JSON from cct-drake "
                                  "calibrate; its true system is the one executed (default: "
                                  "calibrate here with the planner's own plans).")
    ] = None,
    beta: Annotated[
        float | None, typer.Option("--beta", help="Which true system, by its slowdown β "
                                   "(Dubins): chooses among the calibration file's, or checks "
                                   f"its one (default: {BETA_DEFAULT}).")
    ] = None,
    true_system: Annotated[
        str | None, typer.Option("--true-system", metavar="LABEL", help="Which true system, "
                                 "by its label (beta=0.05, gain=0.97, quadrotor: the "
                                 "true_system column of the result tables); instead of --beta.")
    ] = None,
    score: Annotated[
        str | None, typer.Option("--score", help="Which score of the calibration file "
                                 "(default: the config's first).")
    ] = None,
    json_path: Annotated[Path | None, typer.Option("--json", help="Write the report.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a picture (PNG, PDF).")] = None,
    animate: Annotated[
        Path | None, typer.Option("--animate", help="Write the execution as an animated GIF.")
    ] = None,
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
):
    """Solve test problem PROBLEM of CONFIG at level ALPHA and report the outcome."""
    from cct_drake.config import load_config
    from cct_drake.workflows import build
    from cct_drake.workflows.solve import solve_problem

    if not 0 < alpha < 1:
        raise UsageError(f"--alpha must lie in (0, 1), got {alpha}")
    if beta is not None and true_system is not None:
        raise UsageError("--beta and --true-system both choose the true system: give one")
    config = load_config(config_path)
    if calibration is None:
        check_certifiable(config, alpha)
    inputs = {**config_inputs(config_path, config), "--calibration": calibration}
    check_output_file(json_path, "--json", "solve.json", inputs)
    check_output_file(plot, "--plot", "solve.png", {**inputs, "--json": json_path})
    check_output_file(animate, "--animate", "solve.gif",
                      {**inputs, "--json": json_path, "--plot": plot})
    _check_sampleable(config)
    planner_config = config.planner if planner is None else _planner_config(config, planner)
    check_planners_installed([planner_config.name])
    if calibration is None:
        _check_calibrated_level(config, alpha)
    cal, system = _solve_calibration(calibration, config, planner_config, beta, score, workers,
                                     quiet, true_system)
    report = solve_problem(config, problem, alpha, cal, system,
                           build.make_planner(planner_config, build.nominal_model(config.system)))
    report = cli_recorded.with_tube_radii(report, calibration, cal, config)
    typer.echo(report.summary())
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps(report.to_dict(), indent=1))
    if plot is not None:
        from cct_drake.viz import plot_solve
        from cct_drake.workflows.captions import calibration_caption

        plot.parent.mkdir(parents=True, exist_ok=True)
        plot_solve(report, index=problem, caption=calibration_caption(cal, alpha)).savefig(
            plot, dpi=150, bbox_inches="tight")
    if animate is not None:
        _animate(report, animate, cal)


ANIMATION_FRAMES = 60


def _animate(report, path: Path, calibration) -> None:
    """Write the animation of ``report``'s execution, or say why there is none."""
    from cct_drake.viz import animate_execution
    from cct_drake.workflows.captions import calibration_caption

    ev = report.evaluation
    if ev is None:
        typer.echo(f"--animate: no plan was found, so {path} is not written", err=True)
        return
    if ev.true_states is None:
        typer.echo(f"--animate: a recorded calibration executes nothing, so {path} is not "
                   "written", err=True)
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    cert = ev.certificate
    # At most ANIMATION_FRAMES frames: a long plan would otherwise take tens of seconds to
    # render and megabytes to store, for no more to see.
    every = max(1, math.ceil(len(cert.nominal_states) / ANIMATION_FRAMES))
    animate_execution(report.problem, cert.nominal_states, cert.radii, ev.true_states,
                      every=every, dt=report.dt,
                      caption=calibration_caption(calibration, report.alpha)).save(
        path, writer="pillow")


@app.command(cls=PlainUsage)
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
    force: ForceOpt = False,
):
    """Run the paper's experiment for CONFIG: results.csv, summary.csv, figure, calibrations.

    Every finished calibration and test problem is kept in OUT/store.sqlite as it finishes;
    after an interruption (even kill -9), --resume runs only the missing problems and writes
    the same tables as an uninterrupted run.
    """
    from cct_drake.config import load_config

    config = load_config(config_path)
    check_run_dir(out, run_inputs(config_path, config, out, resume, cache=cache), force)
    check_planners_installed([config.planner.name])
    _check_sampleable(config)
    result, elapsed = _run_experiment_to(config, out, workers, quiet, executor, address, resume,
                                         cache)
    from cct_drake.workflows.summary_text import EXPERIMENT_RATES, summary_text

    typer.echo(summary_text(result.summary, ["beta"], EXPERIMENT_RATES))
    typer.echo(f"finished in {elapsed:.1f} s -> {out}")


def _run_experiment_to(config, out: Path, workers, quiet, executor, address, resume,
                       cache: Path | None = None):
    """Run (or resume) the experiment of ``config`` and write its result directory."""
    from cct_drake.viz import plot_summary
    from cct_drake.workflows.captions import config_caption
    from cct_drake.workflows.experiment import run_experiment
    from cct_drake.workflows.run_directory import RunDirectory

    run_dir = RunDirectory(out, config, "experiment")
    started, start = time.time(), time.perf_counter()
    cache_store = None if cache is None else _open_store(cache, "--cache")
    try:
        with _run_in(run_dir, resume, executor, workers, address) as (ex, store):
            result = run_experiment(config, workers, progress=not quiet, store=store,
                                    executor=ex, calibration_store=cache_store)
    finally:
        if cache_store is not None:
            cache_store.close()
    elapsed = time.perf_counter() - start
    _warn_unplanned(result.calibrations)
    run_dir.write_table(result.results, "results.csv")
    run_dir.write_table(result.summary, "summary.csv")
    run_dir.write_figure(plot_summary(result.summary, caption=config_caption(config)), "figure",
                         ("png", "pdf"))
    _write_record(run_dir, result.calibrations, started, elapsed, executor, address, workers,
                  resume)
    return result, elapsed


@app.command(cls=PlainUsage)
@reports_bad_input
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="Result directory.")],
    configs: Annotated[
        Path | None, typer.Option("--configs", help="Folder holding dubins.yaml and "
                                  "quadrotor.yaml.", show_default="the shipped configs")
    ] = None,
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    resume: ResumeOpt = False,
    cache: CacheOpt = None,
    draws: Annotated[
        int, typer.Option("--draws", min=1, help="Independent calibration draws per case study "
                          "(seeds seed, seed + 1, ...): report.md and summary_draws.csv give "
                          "the mean and spread of every cell over them.")
    ] = 1,
    force: ForceOpt = False,
):
    """Run the paper's case studies and write its Figure, summary.csv and report.md.

    Each case study whose config exists in CONFIGS runs with its first score (the paper's)
    into OUT/NAME/ (resumable like experiment); a missing one is skipped with a message and
    marked in the outputs. With
    --draws K each runs K times with seeds seed .. seed + K - 1 (new calibration and test
    problems each time) into OUT/NAME/draw_K/; the Figure and the claims are then judged on
    the mean over the draws, and summary_draws.csv holds each cell's mean and spread.
    """
    import pandas as pd

    from cct_drake.config import load_config
    from cct_drake.workflows.reproduce import (
        draws_table,
        find_case_studies,
        mean_over_draws,
        paper_setting,
        report_markdown,
        reproduction_figure,
    )

    configs = configs or shipped_configs()
    found, missing = find_case_studies(configs)
    if not found:
        raise UsageError(f"--configs {configs}: none of the case-study configs exists")
    check_run_dir(out, {"--configs": configs, "--cache": cache,
                        **{f"the case-study config {name}": path for name, path in found}},
                  force, runs=("*/store.sqlite", "*/draw_*/store.sqlite"))
    for name, path in missing:
        typer.echo(f"{name}: {path} not found, skipped", err=True)
    configs_loaded = [(name, path, paper_setting(load_config(path))) for name, path in found]
    for _, _, config in configs_loaded:
        check_planners_installed([config.planner.name])
        _check_sampleable(config)
    out.mkdir(parents=True, exist_ok=True)
    summaries, runs, spreads = {}, {}, {}
    for name, path, config in configs_loaded:
        per_draw, elapsed = [], 0.0
        for draw in range(draws):
            typer.echo(f"{name}: running {path}" + (f", draw {draw + 1}/{draws}" if draws > 1
                                                      else ""), err=True)
            target = out / name if draws == 1 else out / name / f"draw_{draw}"
            result, seconds = _run_experiment_to(
                config.updated({"seed": config.seed + draw}), target, workers, quiet, executor,
                address, resume, cache)
            per_draw.append(result.summary.assign(draw=draw) if draws > 1 else result.summary)
            elapsed += seconds
        summaries[name] = per_draw[0] if draws == 1 else mean_over_draws(per_draw)
        if draws > 1:
            spreads[name] = pd.concat(per_draw, ignore_index=True)
        runs[name] = {"config": str(path), "elapsed_s": elapsed, "resumed": resume,
                      "draws": draws}
    pd.concat(summaries.values(), ignore_index=True).to_csv(out / "summary.csv", index=False)
    if spreads:
        draws_table(spreads).to_csv(out / "summary_draws.csv", index=False)
    from cct_drake.workflows.captions import config_caption

    fig = reproduction_figure(summaries, {name: config_caption(config)
                                          for name, _, config in configs_loaded})
    fig.savefig(out / "figure.png", dpi=150)
    fig.savefig(out / "figure.pdf")
    (out / "report.md").write_text(report_markdown(summaries, missing, runs,
                                                   draws_table(spreads) if spreads else None))
    total = sum(r["elapsed_s"] for r in runs.values())
    typer.echo(f"reproduced {', '.join(summaries)} in {total:.0f} s -> {out}/report.md")


@app.command("train-nominal", cls=PlainUsage)
@reports_bad_input
def train_nominal(
    config_path: Annotated[Path, typer.Argument(metavar="CONFIG", help="YAML training config.",
                                                show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="Checkpoint to write (.pt).")],
    quiet: QuietOpt = False,
):
    """Train the quadrotor's learned nominal model from CONFIG and write it to OUT."""
    from cct_drake.config import TrainConfig, load_config
    from cct_drake.workflows.train_nominal import train_nominal as train

    config = load_config(config_path, TrainConfig)
    check_output_file(out, "--out", "model.pt", {"the config (CONFIG)": config_path})
    check_torch_installed()
    started = time.time()
    network = train(config, progress=not quiet)
    from cct_drake.workflows.run_directory import provenance

    network.metadata["provenance"] = provenance(config, "train-nominal", started)
    out.parent.mkdir(parents=True, exist_ok=True)
    network.save(out)
    val = network.metadata["validation"]
    typer.echo(f"validation on {val['n_transitions']} held-out transitions: relative RMSE "
               + ", ".join(f"{e:.2e}" for e in val["relative_rmse"]))
    typer.echo(f"trained in {network.metadata['training_time_s']:.1f} s -> {out}")


@app.command(cls=PlainUsage)
@reports_bad_input
def compare(
    config_path: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Result directory.")],
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    resume: ResumeOpt = False,
    force: ForceOpt = False,
):
    """Compare the config's planners on the same problems: compare.csv, compare.png.

    Like experiment, every finished problem is kept in OUT/store.sqlite and --resume continues
    an interrupted comparison.
    """
    from cct_drake.config import load_config
    from cct_drake.viz import plot_comparison
    from cct_drake.workflows.captions import config_caption
    from cct_drake.workflows.compare import run_comparison
    from cct_drake.workflows.run_directory import RunDirectory
    from cct_drake.workflows.summary_text import COMPARE_RATES, summary_text

    config = load_config(config_path)
    check_run_dir(out, run_inputs(config_path, config, out, resume), force)
    check_planners_installed(compared_planners(config))
    _check_sampleable(config)
    run_dir = RunDirectory(out, config, "compare")
    started, start = time.time(), time.perf_counter()
    with _run_in(run_dir, resume, executor, workers, address) as (ex, store):
        result = run_comparison(config, workers, progress=not quiet, store=store, executor=ex)
    elapsed = time.perf_counter() - start
    run_dir.write_table(result.results, "results.csv")
    run_dir.write_table(result.summary, "compare.csv")
    run_dir.write_table(result.coverage, "coverage_check.csv")
    run_dir.write_figure(plot_comparison(result.summary, caption=config_caption(config)),
                         "compare")
    _warn_unplanned(result.calibrations)
    _write_record(run_dir, result.calibrations, started, elapsed, executor, address, workers,
                  resume)
    typer.echo(summary_text(result.summary, ["planner", "beta"], COMPARE_RATES))
    shared = config.comparison.calibration_planners
    for planner, group in result.coverage.groupby("planner", sort=False):
        sources = f"{' and '.join(shared)} plans" if shared else "its own plans"
        typer.echo(f"coverage >= 1 - alpha for {planner} plans (calibrated on {sources}, "
                   f"{config.calibration.method}): {int(group.holds.sum())}/{len(group)} "
                   "(true system, alpha) cells")
    typer.echo(f"finished in {elapsed:.1f} s -> {out}")


@app.command(cls=PlainUsage)
@reports_bad_input
def configs(
    folder: Annotated[
        Path | None, typer.Argument(help="Folder of YAML configs.",
                                    show_default="the shipped configs")
    ] = None,
):
    """List the configs in FOLDER, each as a path a command takes (relative to the working
    directory when below it), with its one-line description (the first comment line)."""
    folder = folder or shipped_configs()
    paths = sorted(folder.glob("*.yaml"))
    if not paths:
        raise UsageError(f"{folder}: no .yaml configs there")
    shown = [shown_path(path) for path in paths]
    width = max(map(len, shown))
    for text, path in zip(shown, paths, strict=True):
        typer.echo(f"{text:<{width}}  {describe(path)}")


cli_recorded.register(app)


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
    catch_sigterm()
    app()


if __name__ == "__main__":
    main()
