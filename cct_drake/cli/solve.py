"""``cct-drake solve``: plan one test problem at one level, certify and execute the plan, and
report the outcome (with ``--json``, ``--plot`` and ``--animate`` as files)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cct_drake.cli import recorded
from cct_drake.cli.checks import (
    check_alpha,
    check_calibrated_level,
    check_certifiable,
    check_planners_installed,
    check_sampleable,
    chosen_planner,
    config_inputs,
)
from cct_drake.cli.errors import UsageError, reports_bad_input
from cct_drake.cli.options import (
    AlphaOpt,
    ConfigArg,
    JsonOpt,
    PlannerOpt,
    QuietOpt,
    WorkersOpt,
    write_json_report,
)
from cct_drake.outputs import check_output_file

if TYPE_CHECKING:  # the command imports the config module: --help stays fast without it
    from cct_drake.config import ExperimentConfig

BETA_DEFAULT = "the config's first true system; with --calibration, the file's only one"
"""--beta's default, said the same way in --help and in the README."""

ANIMATION_FRAMES = 60
"""The most frames ``--animate`` writes."""

ProblemOpt = Annotated[
    int, typer.Option("--problem", "--seed", min=0, help="Index of the test problem "
                      "(--seed is its former name, kept as an alias; the RNG seed is the "
                      "config's seed).")
]
CalibrationOpt = Annotated[
    Path | None, typer.Option("--calibration", help="Calibration JSON from cct-drake "
                              "calibrate; its true system is the one executed (default: "
                              "calibrate here with the planner's own plans).")
]


@reports_bad_input
def solve(
    config_path: ConfigArg,
    problem: ProblemOpt,
    alpha: AlphaOpt,
    planner: PlannerOpt = None,
    calibration: CalibrationOpt = None,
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
    json_path: JsonOpt = None,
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

    check_alpha(alpha)
    if beta is not None and true_system is not None:
        raise UsageError("--beta and --true-system both choose the true system: give one")
    config = load_config(config_path)
    if calibration is None:
        check_certifiable(config, alpha)
    _check_outputs(config_path, config, calibration, json_path, plot, animate)
    check_sampleable(config)
    planner_config = config.planner if planner is None else chosen_planner(config, planner)
    check_planners_installed([planner_config.name])
    if calibration is None:
        check_calibrated_level(config, alpha)
    cal, system = _solve_calibration(calibration, config, planner_config, beta, score, workers,
                                     quiet, true_system)
    report = solve_problem(config, problem, alpha, cal, system,
                           build.make_planner(planner_config, build.nominal_model(config.system)))
    report = recorded.with_tube_radii(report, calibration, cal, config)
    typer.echo(report.summary())
    write_json_report(json_path, report)
    if plot is not None:
        _plot(report, plot, problem, cal)
    if animate is not None:
        _animate(report, animate, cal)


def _check_outputs(config_path: Path, config: ExperimentConfig, calibration: Path | None,
                   json_path: Path | None, plot: Path | None, animate: Path | None) -> None:
    """Refuse an output (``--json``, ``--plot``, ``--animate``) that would overwrite an input
    or an output named before it."""
    inputs = {**config_inputs(config_path, config), "--calibration": calibration}
    check_output_file(json_path, "--json", "solve.json", inputs)
    check_output_file(plot, "--plot", "solve.png", {**inputs, "--json": json_path})
    check_output_file(animate, "--animate", "solve.gif",
                      {**inputs, "--json": json_path, "--plot": plot})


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


def _plot(report, path: Path, problem: int, calibration) -> None:
    """Write the picture of ``report`` (``--plot``)."""
    from cct_drake.viz import plot_solve
    from cct_drake.workflows.captions import calibration_caption

    path.parent.mkdir(parents=True, exist_ok=True)
    plot_solve(report, index=problem, caption=calibration_caption(calibration, report.alpha)
               ).savefig(path, dpi=150, bbox_inches="tight")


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
