"""The command line of the recorded-executions workflow: ``export-plans`` and ``certify``,
and the options ``calibrate`` takes to calibrate from a record (``--plans``,
``--executions``, ``--missing``, ``--start-tolerance``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cct_drake.cli.checks import PLANNER_NAMES, check_alpha, chosen_planner, config_inputs
from cct_drake.cli.errors import UsageError, reports_bad_input
from cct_drake.cli.options import (
    AlphaOpt,
    ConfigArg,
    JsonOpt,
    QuietOpt,
    WorkersOpt,
    write_json_report,
)
from cct_drake.outputs import check_output_dir, check_output_file

if TYPE_CHECKING:
    from cct_drake.cli.runs import BatchRun

PlansOpt = Annotated[
    Path | None, typer.Option("--plans", help="Plan export of cct-drake export-plans whose "
                              "executions --executions records: calibrate on that robot.")
]
ExecutionsOpt = Annotated[
    Path | None, typer.Option("--executions", help="The recorded executions (.jsonl or .csv; "
                              "see docs/recorded-executions.md).")
]
MissingOpt = Annotated[
    str, typer.Option("--missing", help="A planned plan without an execution: 'error' or "
                      "'infinite' (scored +inf).")
]
StartTolOpt = Annotated[
    float, typer.Option("--start-tolerance", min=0.0, help="Largest gap, in any state "
                        "coordinate, between an execution's first state and its x_init.")
]


def check_record_options(plans: Path | None, executions: Path | None, store) -> None:
    """Refuse, before anything is opened, ``--plans`` without ``--executions`` (or the
    reverse), and ``--store`` with them."""
    if (plans is None) != (executions is None):
        raise UsageError("--plans and --executions go together (the export and what the "
                         "robot did with it)")
    if plans is not None and store is not None:
        raise UsageError("--store is not used with --executions (nothing is simulated)")


def record_inputs(plans: Path | None, executions: Path | None) -> dict[str, Path | None]:
    """The files ``calibrate --plans DIR --executions FILE`` reads, by role: every file of the
    export in ``DIR`` and the executions, which its ``--out`` must not overwrite."""
    from cct_drake.workflows.plan_export import EXPORT_FILES

    exported = {} if plans is None else {f"--plans ({name})": Path(plans) / name
                                         for name in EXPORT_FILES}
    return {**exported, "--executions": executions}


def recorded_calibrations(config, plans: Path, executions: Path, missing: str,
                          start_tolerance: float, run: BatchRun, executor) -> dict:
    """``calibrate --plans DIR --executions FILE``: one calibration per score, keyed by
    ``("recorded", score)``."""
    from cct_drake.workflows.recorded_calibration import calibrate_recorded

    return calibrate_recorded(config, plans, executions, missing, start_tolerance, run.workers,
                              progress=run.progress, executor=executor)


@reports_bad_input
def export_plans(
    config_path: ConfigArg,
    out: Annotated[Path, typer.Option("--out", help="Directory for plans.jsonl and "
                                      "manifest.json (new, empty, or an earlier export).")],
    planner: Annotated[str | None, typer.Option("--planner", help=f"The planner: "
                                                f"{PLANNER_NAMES}; whose plans the calibration "
                                                "is made of (default: the config's).")] = None,
    workers: WorkersOpt = None,
    quiet: QuietOpt = False,
):
    """Plan CONFIG's calibration problems as calibrate does and write them for a robot.

    OUT/plans.jsonl holds one plan per line (controls, nominal states, start, problem);
    execute each on the robot, record the states, and calibrate with cct-drake calibrate
    CONFIG --plans OUT --executions FILE.
    """
    from cct_drake.config import load_config
    from cct_drake.workflows.plan_export import (
        EXPORT_FILES,
        check_export_dir,
        export_plans,
        write_export,
    )

    config = load_config(config_path)
    check_output_dir(out, "--out", config_inputs(config_path, config), writes=EXPORT_FILES)
    if planner is not None:
        config = config.model_copy(update={"planner": chosen_planner(config, planner)})
    check_export_dir(out)
    start = time.perf_counter()
    lines = export_plans(config, workers, progress=not quiet)
    write_export(out, config, lines)
    solved = sum(line["controls"] is not None for line in lines)
    unsolved = len(lines) - solved
    typer.echo(f"{solved} plans of {config.calibration.n_problems} problems ({unsolved} "
               f"without a plan) in {time.perf_counter() - start:.1f} s -> {out}")


@reports_bad_input
def certify(
    config_path: ConfigArg,
    calibration: Annotated[Path, typer.Option("--calibration", help="Calibration JSON "
                                              "(cct-drake calibrate).")],
    plan: Annotated[Path, typer.Option("--plan", help="A JSON file: one plans.jsonl line, or "
                                       "an object with problem, x_init and controls.")],
    alpha: AlphaOpt,
    beta: Annotated[float | None, typer.Option("--beta", help="Which true system of the "
                                               "file (default: its one).")] = None,
    score: Annotated[str | None, typer.Option("--score", help="Which score of the file "
                                              "(default: the config's first).")] = None,
    json_path: JsonOpt = None,
):
    """Certify a plan made by any planner: re-roll its controls through CONFIG's nominal
    model and check the tube of the calibration at ALPHA.

    Exit code 0 when certified, 1 when not, 2 on bad input.
    """
    from cct_drake.config import load_config
    from cct_drake.workflows.plan_certificate import certify_plan, read_plan

    check_alpha(alpha)
    config = load_config(config_path)
    check_output_file(json_path, "--json", "certify.json",
                      {**config_inputs(config_path, config), "--calibration": calibration,
                       "--plan": plan})
    problem, controls = read_plan(plan, config)
    report = certify_plan(config, calibration, problem, controls, alpha, beta, score)
    typer.echo(report.summary())
    write_json_report(json_path, report)
    raise typer.Exit(0 if report.certificate.certified else 1)


def with_tube_radii(report, path: Path | None, calibration, config):
    """``solve``'s report with ``tube_radii`` of every score of the calibration file on its
    true system (of the one calibration made here without a file), when a plan was found."""
    from dataclasses import replace

    from cct_drake.workflows import build
    from cct_drake.workflows.plan_certificate import same_system, tube_radii

    if not report.plan.found:
        return report
    calibrations = (same_system(path, calibration) if path is not None
                    else {calibration.score_name: calibration})
    radii, _ = tube_radii(calibrations, report.plan.controls, report.problem,
                          build.nominal_model(config.system), report.alpha)
    return replace(report, tube_radii=radii)
