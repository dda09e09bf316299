"""True systems plugged in by import path (``true_systems: [{name: python, ...}]``): the same
calibration as the package's own system when the plug-in is that system (a slowdown, and a
noisy car with a gain error), usable by experiment and by solve --calibration, recorded in
the identity, and one-line errors for a bad entry."""

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake import load_config
from cct_drake.cli import app
from cct_drake.config import ConfigError, parse_config
from cct_drake.dynamics import Dubins, Simulator
from cct_drake.workflows.calibration import calibrate_scores
from cct_drake.workflows.systems import true_systems

BASE = {
    "seed": 1,
    "system": {"name": "dubins", "dt": 0.1},
    "problems": {"workspace": [0.0, 0.0, 25.0, 25.0], "n_obstacles": 5,
                 "obstacle_radius": [1.0, 3.0], "goal_radius": 5.0, "min_goal_distance": 15.0,
                 "horizon": 500},
    "planner": {"name": "rrt", "max_iterations": 2000, "hold_steps": [1, 20]},
    "calibration": {"n_problems": 8, "plans_per_problem": 2,
                    "score": ["full-state", "displacement-normalized"]},
    "evaluation": {"n_problems": 3, "alphas": [0.5]},
}


def _config(system: dict) -> dict:
    return {**BASE, "system": {**BASE["system"], **system}}


def test_a_dynamics_model_is_a_simulator():
    assert isinstance(Dubins(), Simulator)


@pytest.mark.parametrize("own, options", [
    ({"betas": [0.1]}, {"beta": 0.1}),
    ({"true_systems": [{"turn_gain": 0.8, "noise_std": 0.05}], "noise_draws_per_plan": 2},
     {"turn_gain": 0.8, "noise_std": 0.05}),
])
def test_the_plugged_in_system_calibrates_as_the_packages_own(own, options):
    plugged = {"true_systems": [{"name": "python", "entry": "tests.sim_plugin:make",
                                 "options": options, "label": "mine"}],
               "noise_draws_per_plan": own.get("noise_draws_per_plan", 1)}
    reference = calibrate_scores(parse_config(_config(own)), workers=1, progress=False)
    config = parse_config(_config(plugged))
    assert [s.label for s in true_systems(config.system)] == ["mine"]
    calibrations = calibrate_scores(config, workers=1, progress=False)
    for (_, score), cal in reference.items():
        mine = calibrations[("mine", score)]
        assert np.array_equal(mine.scores, cal.scores)
        assert mine.identity["true_system"] == {"name": "python",
                                                "entry": "tests.sim_plugin:make",
                                                "options": options}


@pytest.mark.slow
def test_experiment_and_solve_execute_on_the_plugged_in_system(tmp_path):
    config = _config({"true_systems": [{"name": "python", "entry": "tests.sim_plugin:make",
                                        "options": {"beta": 0.15}}]})
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    runner = CliRunner()
    result = runner.invoke(app, ["experiment", str(path), "--out", str(tmp_path / "run"),
                                 "--workers", "1", "--quiet"])
    assert result.exit_code == 0, result.output
    assert "python=tests.sim_plugin:make" in (tmp_path / "run" / "results.csv").read_text()
    cal = tmp_path / "cal.json"
    result = runner.invoke(app, ["calibrate", str(path), "--out", str(cal), "--quiet",
                                 "--workers", "1"])
    assert result.exit_code == 0, result.output
    for index in range(8):
        out = tmp_path / f"solve{index}.json"
        result = runner.invoke(app, ["solve", str(path), "--problem", str(index), "--alpha",
                                     "0.5", "--calibration", str(cal), "--score",
                                     "displacement-normalized", "--json", str(out)])
        assert result.exit_code == 0, result.output
        report = json.loads(out.read_text())
        if report["found"]:
            assert report["true_states"] is not None and report["covered"] in (True, False)
            break
    else:
        pytest.fail("no test problem of 8 had a plan")


def test_bad_entries_are_one_line_errors(tmp_path):
    with pytest.raises(ConfigError, match="entry"):
        parse_config(_config({"true_systems": [{"name": "python", "entry": "no colon"}]}))
    for entry, options, message in [
        ("tests.nowhere:make", {}, "cannot import"),
        ("tests.sim_plugin:absent", {}, "has no function"),
        ("tests.sim_plugin:make", {"wheels": 3}, "options do not fit"),
    ]:
        config = parse_config(_config({"true_systems": [
            {"name": "python", "entry": entry, "options": options}]}))
        with pytest.raises(ValueError, match=message):
            true_systems(config.system)
    short = parse_config(_config({"true_systems": [
        {"name": "python", "entry": "tests.sim_plugin:short"}]}))
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(short.model_dump(mode="json")))
    result = CliRunner().invoke(app, ["calibrate", str(path), "--out", str(tmp_path / "c.json"),
                                      "--workers", "1", "--quiet"])
    assert result.exit_code == 2 and "execute returned states of shape" in result.stderr
    assert not (tmp_path / "c.json").exists()
    assert load_config(path).system.true_systems[0].entry == "tests.sim_plugin:short"
