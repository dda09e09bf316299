"""``cct-drake train-nominal``: train the quadrotor's learned nominal model and write its
checkpoint (needs the optional torch)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from cct_drake.cli.checks import check_torch_installed
from cct_drake.cli.errors import reports_bad_input
from cct_drake.cli.options import QuietOpt
from cct_drake.outputs import check_output_file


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
    from cct_drake.workflows.batch.run_directory import provenance

    network.metadata["provenance"] = provenance(config, "train-nominal", started)
    out.parent.mkdir(parents=True, exist_ok=True)
    network.save(out)
    val = network.metadata["validation"]
    typer.echo(f"validation on {val['n_transitions']} held-out transitions: relative RMSE "
               + ", ".join(f"{e:.2e}" for e in val["relative_rmse"]))
    typer.echo(f"trained in {network.metadata['training_time_s']:.1f} s -> {out}")
