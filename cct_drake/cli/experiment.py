"""``cct-drake experiment``: the paper's experiment for one config, into a result directory
(resumable); :func:`run_experiment_to` is also each case study of ``reproduce``."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from cct_drake.cli.checks import (
    check_planners_installed,
    check_run_dir,
    check_sampleable,
    run_inputs,
)
from cct_drake.cli.errors import reports_bad_input
from cct_drake.cli.options import CacheOpt, ConfigArg, ForceOpt, ResultDirOpt
from cct_drake.cli.runs import BatchRun, batch_options, store_at, warn_unplanned


@reports_bad_input
@batch_options()
def experiment(
    config_path: ConfigArg,
    out: ResultDirOpt,
    cache: CacheOpt = None,
    force: ForceOpt = False,
    *,
    run: BatchRun,
):
    """Run the paper's experiment for CONFIG: results.csv, summary.csv, figure, calibrations.

    Every finished calibration and test problem is kept in OUT/store.sqlite as it finishes;
    after an interruption (even kill -9), --resume runs only the missing problems and writes
    the same tables as an uninterrupted run.
    """
    from cct_drake.config import load_config

    config = load_config(config_path)
    check_run_dir(out, run_inputs(config_path, config, out, run.resume, cache=cache), force)
    check_planners_installed([config.planner.name])
    check_sampleable(config)
    result, elapsed = run_experiment_to(config, out, run, cache)
    from cct_drake.workflows.summary_text import EXPERIMENT_RATES, summary_text

    typer.echo(summary_text(result.summary, ["beta"], EXPERIMENT_RATES))
    typer.echo(f"finished in {elapsed:.1f} s -> {out}")


def run_experiment_to(config, out: Path, run: BatchRun, cache: Path | None = None):
    """Run (or resume) the experiment of ``config`` and write its result directory; returns
    the experiment's result and the seconds it took."""
    from cct_drake.viz import plot_summary
    from cct_drake.workflows.batch.run_directory import RunDirectory
    from cct_drake.workflows.captions import config_caption
    from cct_drake.workflows.experiment import run_experiment

    run_dir = RunDirectory(out, config, "experiment")
    started, start = time.time(), time.perf_counter()
    with store_at(cache, "--cache") as cache_store, run.running_in(run_dir) as (ex, store):
        result = run_experiment(config, run.workers, progress=run.progress, store=store,
                                executor=ex, calibration_store=cache_store)
    elapsed = time.perf_counter() - start
    warn_unplanned(result.calibrations)
    run_dir.write_table(result.results, "results.csv")
    run_dir.write_table(result.summary, "summary.csv")
    run_dir.write_figure(plot_summary(result.summary, caption=config_caption(config)), "figure",
                         ("png", "pdf"))
    run.write_record(run_dir, result.calibrations, started, elapsed)
    return result, elapsed
