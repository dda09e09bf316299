"""Checks the command line makes before any work, so that a run that cannot succeed (or
would overwrite an input) fails in one line at once, not after minutes of computing.

- :func:`config_inputs`, :func:`run_inputs`: the files a command reads (the config, a learned
  model's checkpoint, the map and an occupancy grid's image, ``--cache``), which no output
  may overwrite (:func:`cct_drake.outputs.check_output_file`); :func:`check_run_dir`: a
  result directory that would overwrite one, or that holds files of the user's but no run
  (unless ``--force``).
- :func:`check_planners_installed`, :func:`check_torch_installed`: an optional dependency
  that is missing (OMPL's planners, torch for training), with the install command.
- :func:`check_alpha`, :func:`check_certifiable`, :func:`check_calibrated_level`: a level
  outside ``(0, 1)``, one so strict that no calibration of the config's size can give a finite
  radius (``--alpha 1e-30``), one at which a per-level calibration is not made.
- :func:`check_sampleable`: a problem distribution with no free start or goal;
  :func:`chosen_planner`: a ``--planner`` the config cannot give options for.
"""

from __future__ import annotations

import importlib
import math
import os
from collections.abc import Iterable
from pathlib import Path

from cct_drake.cli.errors import UsageError
from cct_drake.outputs import check_output_dir

PLANNER_NAMES = ("rrt, trajopt, rrt+trajopt, ompl-rrt, ompl-kpiece or ompl-est (the ompl-* "
                 "need the ompl extra)")
"""The registered planners, as --planner's help names them (a test compares the registry)."""
OMPL_INSTALL = 'pip install "cct_drake[ompl]" (from a checkout: pip install -e ".[ompl]")'
"""How to install the OMPL planners' optional dependency."""
TORCH_INSTALL = ('pip install "cct_drake[train]" --extra-index-url '
                 "https://download.pytorch.org/whl/cpu (from a checkout: pip install -e "
                 '".[train]" with the same index)')
"""How to install torch, which only training needs (the CPU build)."""


def config_inputs(config_path: Path, config) -> dict[str, Path | None]:
    """The files that ``config`` (read from ``config_path``) makes a command read, by role:
    the config, a learned model's checkpoint, the map (``problems.map``) and an occupancy
    grid's image."""
    from cct_drake.maps import is_occupancy_map
    from cct_drake.occupancy_grid import image_file

    checkpoint = getattr(config.system, "nominal_model", None)
    map_file = config.problems.map_file()
    return {
        "the config (CONFIG)": config_path,
        "the nominal model's checkpoint (system.nominal_model)":
            None if checkpoint in (None, "analytic") else Path(checkpoint),
        "the map (problems.map)": None if map_file is None else Path(map_file),
        "the map's image (the image of problems.map)":
            Path(image_file(map_file)) if map_file and is_occupancy_map(map_file) else None,
    }


def run_inputs(config_path: Path, config, out: Path, resume: bool,
               **options: Path | None) -> dict[str, Path | None]:
    """The inputs of a batch command writing into ``out``: the config's (:func:`config_inputs`)
    and ``options`` (``--cache``), keyed by role.

    Resuming from the run's own ``config.yaml`` is allowed: the run rewrites it with the same
    resolved config (the store refuses any other).
    """
    inputs = {**config_inputs(config_path, config),
              **{f"--{name}": path for name, path in options.items()}}
    own_record = Path(out) / "config.yaml"
    if resume and own_record.exists() and Path(config_path).exists() and os.path.samefile(
            config_path, own_record):
        del inputs["the config (CONFIG)"]
    return inputs


def check_run_dir(out: Path, inputs: dict, force: bool, runs: tuple[str, ...] = ()) -> None:
    """Refuse a result directory ``out`` that would overwrite one of ``inputs`` or that holds
    files of the user's but no run (unless ``force``); ``runs``: where a run's store lies
    inside it (default: ``out/store.sqlite``)."""
    from cct_drake.workflows.batch.run_directory import RUN_FILES, STORE_NAME

    check_output_dir(out, "--out", inputs, writes=RUN_FILES, runs=runs or (STORE_NAME,),
                     force=force)


def check_planners_installed(names: Iterable[str]) -> None:
    """Refuse planners whose optional dependency is missing: one line with the install
    command."""
    from cct_drake.planners.ompl import PLANNERS as OMPL_PLANNERS

    wanted = sorted({name for name in names if name in OMPL_PLANNERS})
    if not wanted:
        return
    try:
        importlib.import_module("ompl")
    except ImportError:
        planners = f"planner {wanted[0]} needs" if len(wanted) == 1 else (
            f"planners {', '.join(wanted)} need")
        raise UsageError(f"{planners} the optional 'ompl' package, which is not installed: "
                         f"{OMPL_INSTALL}") from None


def check_torch_installed() -> None:
    """Refuse training without torch (an optional dependency): one line with the install
    command."""
    try:
        importlib.import_module("torch")
    except ImportError:
        raise UsageError("train-nominal needs torch, which is not installed (planning and "
                         f"certifying do not): {TORCH_INSTALL}") from None


def compared_planners(config) -> list[str]:
    """The planners ``cct-drake compare`` runs or calibrates with."""
    return [p.name for p in config.planners] + list(config.comparison.calibration_planners or ())


def check_certifiable(config, alpha: float) -> None:
    """Refuse a level ``alpha`` at which the config's calibration size cannot give a finite
    radius (the quantile's rank exceeds every possible number of scores)."""
    from cct_drake.conformal.quantile import min_calibration_size

    n_max, delta = config.calibration.n_problems, config.calibration.pac_delta
    needed = min_calibration_size(alpha, delta)
    if needed > n_max:
        smallest = 1 / (n_max + 1) if delta is None else max(1 / (n_max + 1),
                                                             -math.expm1(math.log(delta) / n_max))
        step = 10.0 ** (math.floor(math.log10(smallest)) - 2)  # up to 3 significant digits
        smallest = math.ceil(smallest / step) * step
        raise UsageError(
            f"--alpha {alpha:g}: q would be infinite (nothing certifiable): the level needs at "
            f"least {needed:.3g} calibration scores and the config has {n_max} "
            f"(calibration.n_problems); choose --alpha of at least {smallest:.3g}")


def check_alpha(alpha: float) -> None:
    """Refuse a level ``alpha`` (``--alpha``) outside ``(0, 1)``."""
    if not 0 < alpha < 1:
        raise UsageError(f"--alpha must lie in (0, 1), got {alpha}")


def check_calibrated_level(config, alpha: float) -> None:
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


def check_sampleable(config) -> None:
    """Draw the first calibration and test problems, so that a distribution with no free
    start or goal is refused before any work (and before a store exists)."""
    from cct_drake.workflows import build

    for role in ("calibration", "test"):
        build.sample_problem(config, role, 0)


def chosen_planner(config, name: str):
    """The options of planner ``name`` as the config gives them (``--planner``)."""
    from cct_drake.config import ConfigError

    try:
        return config.planner_named(name)
    except ConfigError as err:
        raise UsageError(f"--planner: {err}") from None
