"""``cct-drake calibrate``: build a config's calibration set and write it to one JSON file."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from cct_drake.cli import recorded
from cct_drake.cli.checks import (
    check_planners_installed,
    check_sampleable,
    chosen_planner,
    config_inputs,
)
from cct_drake.cli.errors import reports_bad_input
from cct_drake.cli.options import ConfigArg, PlannerOpt
from cct_drake.cli.runs import BatchRun, batch_options, store_at
from cct_drake.outputs import check_output_file


@reports_bad_input
@batch_options(resume=False)
def calibrate(
    config_path: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Calibration JSON to write.")],
    store_path: Annotated[
        Path | None,
        typer.Option("--store", help="SQLite result store: resumes and reuses calibrations."),
    ] = None,
    planner: PlannerOpt = None,
    plans: recorded.PlansOpt = None,
    executions: recorded.ExecutionsOpt = None,
    missing: recorded.MissingOpt = "error",
    start_tolerance: recorded.StartTolOpt = 0.05,
    *,
    run: BatchRun,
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

    config = load_config(config_path)
    check_output_file(out, "--out", "cal.json",
                      {**config_inputs(config_path, config), "--store": store_path,
                       **recorded.record_inputs(plans, executions)})
    check_sampleable(config)
    if planner is not None:
        config = config.model_copy(update={"planner": chosen_planner(config, planner)})
    check_planners_installed([config.planner.name])
    recorded.check_record_options(plans, executions, store_path)
    started, start = time.time(), time.perf_counter()
    if plans is not None:
        with run.executor_pool() as ex:
            calibrations = recorded.recorded_calibrations(
                config, plans, executions, missing, start_tolerance, run, ex)
    else:
        calibrations = _simulated_calibrations(config, store_path, run)
    _save(out, config, calibrations, started)
    typer.echo(f"calibrated in {time.perf_counter() - start:.1f} s -> {out}")


def _simulated_calibrations(config, store_path: Path | None, run: BatchRun) -> dict:
    """The calibrations of ``config``'s true systems and scores, keyed by ``(label, score)``;
    with ``--store`` every finished problem is kept there, and an interruption says so."""
    from cct_drake.workflows.batch.run_directory import interrupted, is_interrupt
    from cct_drake.workflows.calibration import calibrate_scores

    with store_at(store_path, "--store") as store:
        try:
            with run.executor_pool() as ex:
                return calibrate_scores(config, run.workers, progress=run.progress,
                                        store=store, executor=ex)
        except BaseException as err:
            if store is not None and is_interrupt(err):
                raise interrupted(store, "the same --store") from None
            raise


def _save(out: Path, config, calibrations: dict, started: float) -> None:
    """Write ``calibrations`` to ``out``, each with its provenance, and say each one's radius
    at the config's strictest level (and, on stderr, any with too many unplanned problems)."""
    from cct_drake.conformal import save_calibrations, unplanned_warning
    from cct_drake.workflows.batch.run_directory import provenance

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
