"""``cct-drake compare``: the config's planners on the same problems, into a result directory
(resumable), with the coverage check of each planner's calibration."""

from __future__ import annotations

import time

import typer

from cct_drake.cli.checks import (
    check_planners_installed,
    check_run_dir,
    check_sampleable,
    compared_planners,
    run_inputs,
)
from cct_drake.cli.errors import reports_bad_input
from cct_drake.cli.options import ConfigArg, ForceOpt, ResultDirOpt
from cct_drake.cli.runs import BatchRun, batch_options, warn_unplanned


@reports_bad_input
@batch_options()
def compare(
    config_path: ConfigArg,
    out: ResultDirOpt,
    force: ForceOpt = False,
    *,
    run: BatchRun,
):
    """Compare the config's planners on the same problems: compare.csv, compare.png.

    Like experiment, every finished problem is kept in OUT/store.sqlite and --resume continues
    an interrupted comparison.
    """
    from cct_drake.config import load_config
    from cct_drake.viz import plot_comparison
    from cct_drake.workflows.batch.run_directory import RunDirectory
    from cct_drake.workflows.captions import config_caption
    from cct_drake.workflows.compare import run_comparison
    from cct_drake.workflows.summary_text import COMPARE_RATES, summary_text

    config = load_config(config_path)
    check_run_dir(out, run_inputs(config_path, config, out, run.resume), force)
    check_planners_installed(compared_planners(config))
    check_sampleable(config)
    run_dir = RunDirectory(out, config, "compare")
    started, start = time.time(), time.perf_counter()
    with run.running_in(run_dir) as (ex, store):
        result = run_comparison(config, run.workers, progress=run.progress, store=store,
                                executor=ex)
    elapsed = time.perf_counter() - start
    run_dir.write_table(result.results, "results.csv")
    run_dir.write_table(result.summary, "compare.csv")
    run_dir.write_table(result.coverage, "coverage_check.csv")
    run_dir.write_figure(plot_comparison(result.summary, caption=config_caption(config)),
                         "compare")
    warn_unplanned(result.calibrations)
    run.write_record(run_dir, result.calibrations, started, elapsed)
    typer.echo(summary_text(result.summary, ["planner", "beta"], COMPARE_RATES))
    shared = config.comparison.calibration_planners
    for planner, group in result.coverage.groupby("planner", sort=False):
        sources = f"{' and '.join(shared)} plans" if shared else "its own plans"
        typer.echo(f"coverage >= 1 - alpha for {planner} plans (calibrated on {sources}, "
                   f"{config.calibration.method}): {int(group.holds.sum())}/{len(group)} "
                   "(true system, alpha) cells")
    typer.echo(f"finished in {elapsed:.1f} s -> {out}")
