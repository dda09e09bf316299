"""``cct-drake reproduce``: the paper's case studies, each an experiment (resumable), and its
Figure, summary.csv and report.md from them; with ``--draws K`` each case study runs K times
and the outputs give the mean (and spread) over the draws."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cct_drake.cli.checks import check_planners_installed, check_run_dir, check_sampleable
from cct_drake.cli.configs import shipped_configs
from cct_drake.cli.errors import UsageError, reports_bad_input
from cct_drake.cli.experiment import run_experiment_to
from cct_drake.cli.options import CacheOpt, ForceOpt, ResultDirOpt
from cct_drake.cli.runs import BatchRun, batch_options


@reports_bad_input
@batch_options()
def reproduce(
    out: ResultDirOpt,
    configs: Annotated[
        Path | None, typer.Option("--configs", help="Folder holding dubins.yaml and "
                                  "quadrotor.yaml.", show_default="the shipped configs")
    ] = None,
    cache: CacheOpt = None,
    draws: Annotated[
        int, typer.Option("--draws", min=1, help="Independent calibration draws per case study "
                          "(seeds seed, seed + 1, ...): report.md and summary_draws.csv give "
                          "the mean and spread of every cell over them.")
    ] = 1,
    force: ForceOpt = False,
    *,
    run: BatchRun,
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

    from cct_drake.workflows.reproduction import mean_over_draws

    case_studies, missing = _case_studies(configs or shipped_configs(), out, cache, force)
    out.mkdir(parents=True, exist_ok=True)
    summaries, runs, spreads = {}, {}, {}
    for name, path, config in case_studies:
        per_draw, elapsed = [], 0.0
        for draw in range(draws):
            typer.echo(f"{name}: running {path}" + (f", draw {draw + 1}/{draws}" if draws > 1
                                                      else ""), err=True)
            target = out / name if draws == 1 else out / name / f"draw_{draw}"
            result, seconds = run_experiment_to(config.updated({"seed": config.seed + draw}),
                                                target, run, cache)
            per_draw.append(result.summary.assign(draw=draw) if draws > 1 else result.summary)
            elapsed += seconds
        summaries[name] = per_draw[0] if draws == 1 else mean_over_draws(per_draw)
        if draws > 1:
            spreads[name] = pd.concat(per_draw, ignore_index=True)
        runs[name] = {"config": str(path), "elapsed_s": elapsed, "resumed": run.resume,
                      "draws": draws}
    _write_reproduction(out, case_studies, summaries, spreads, runs, missing)


def _case_studies(configs: Path, out: Path, cache: Path | None, force: bool):
    """The case studies found in ``configs``, each ``(name, path, config)`` in the paper's
    setting and checked before any work, and the missing ones ``(name, path)`` (each said on
    stderr)."""
    from cct_drake.config import load_config
    from cct_drake.workflows.reproduction import find_case_studies, paper_setting

    found, missing = find_case_studies(configs)
    if not found:
        raise UsageError(f"--configs {configs}: none of the case-study configs exists")
    check_run_dir(out, {"--configs": configs, "--cache": cache,
                        **{f"the case-study config {name}": path for name, path in found}},
                  force, runs=("*/store.sqlite", "*/draw_*/store.sqlite"))
    for name, path in missing:
        typer.echo(f"{name}: {path} not found, skipped", err=True)
    case_studies = [(name, path, paper_setting(load_config(path))) for name, path in found]
    for _, _, config in case_studies:
        check_planners_installed([config.planner.name])
        check_sampleable(config)
    return case_studies, missing


def _write_reproduction(out: Path, case_studies: list, summaries: dict, spreads: dict,
                        runs: dict, missing: list) -> None:
    """Write summary.csv (summary_draws.csv with draws), the Figure and report.md into
    ``out``, and say how long it took."""
    import pandas as pd

    from cct_drake.workflows.captions import config_caption
    from cct_drake.workflows.reproduction import draws_table, report_markdown, reproduction_figure

    pd.concat(summaries.values(), ignore_index=True).to_csv(out / "summary.csv", index=False)
    if spreads:
        draws_table(spreads).to_csv(out / "summary_draws.csv", index=False)
    fig = reproduction_figure(summaries, {name: config_caption(config)
                                          for name, _, config in case_studies})
    fig.savefig(out / "figure.png", dpi=150)
    fig.savefig(out / "figure.pdf")
    (out / "report.md").write_text(report_markdown(summaries, missing, runs,
                                                   draws_table(spreads) if spreads else None))
    total = sum(r["elapsed_s"] for r in runs.values())
    typer.echo(f"reproduced {', '.join(summaries)} in {total:.0f} s -> {out}/report.md")
