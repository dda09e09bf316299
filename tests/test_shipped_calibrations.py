"""Every shipped calibration (experiments/calibrations) still loads and names the planner of
the config it was made with, given as its section, as the planner built from it and as that
planner's ``describe()``, and passes ``solve``'s whole identity check."""

from __future__ import annotations

from pathlib import Path

import pytest

from cct_drake.config import load_config
from cct_drake.conformal import load_calibrations
from cct_drake.planners import RRTOptions
from cct_drake.workflows import build
from cct_drake.workflows.calibration import planner_form
from cct_drake.workflows.solve import calibration_for_solve

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
MADE_WITH = {"dubins_beta=": "dubins.yaml"}
"""File-name prefix -> the config the file was made with (experiments/calibrations/README.md)."""
FILES = sorted((EXPERIMENTS / "calibrations").glob("*.json"))


def _config_of(path: Path) -> Path:
    prefixes = [p for p in MADE_WITH if path.name.startswith(p)]
    assert prefixes, f"{path.name}: add the config it was made with to MADE_WITH"
    return EXPERIMENTS / "configs" / MADE_WITH[prefixes[0]]


def test_there_are_shipped_calibrations():
    assert len(FILES) >= 4


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_a_shipped_calibration_matches_its_configs_planner(path):
    config = load_config(_config_of(path))
    built = build.make_planner(config.planner, build.nominal_model(config.system))
    for cal in load_calibrations(path):
        for planner in (config.planner, built, built.describe()):
            cal.check_planner(planner_form(planner))
        with pytest.raises(ValueError, match=r"planner\.max_iterations"):
            more = RRTOptions(max_iterations=config.planner.max_iterations + 1)
            cal.check_planner(planner_form(more))
    cal, _ = calibration_for_solve(path, config, config.planner, None)
    assert len(cal.scores) > 0
