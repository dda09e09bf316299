"""Every config error is one line naming the key, with exit code 2 on the CLI."""

from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import ConfigError, load_config

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"


def _quick() -> dict:
    return yaml.safe_load((CONFIGS / "dubins_quick.yaml").read_text())


EXPERIMENT_CONFIGS = sorted(p.name for p in CONFIGS.glob("*.yaml")
                            if not p.name.startswith("train_"))


@pytest.mark.parametrize("name", EXPERIMENT_CONFIGS)
def test_shipped_configs_load(name):
    cfg = load_config(CONFIGS / name)
    assert cfg.system.name in {"dubins", "quadrotor"}
    assert cfg.evaluation.alphas and cfg.calibration.n_problems >= 1


def _mutations():
    def unknown_top(c):
        c["sead"] = 3

    def unknown_nested(c):
        c["planner"]["max_iteration"] = 10

    def alpha_one(c):
        c["evaluation"]["alphas"] = [0.1, 1.0]

    def alpha_zero(c):
        c["evaluation"]["alphas"] = [0.0]

    def negative_radius(c):
        c["problems"]["obstacle_radius"] = [-1.0, 2.0]

    def big_goal(c):
        c["problems"]["goal_radius"] = 20.0

    def far_goal(c):
        c["problems"]["min_goal_distance"] = 100.0

    def bad_beta(c):
        c["system"]["betas"] = [1.5]

    def bad_system(c):
        c["system"]["name"] = "tank"

    return [
        (unknown_top, "sead: unknown key"),
        (unknown_nested, "planner.max_iteration: unknown key"),
        (alpha_one, "evaluation.alphas.1"),
        (alpha_zero, "evaluation.alphas.0"),
        (negative_radius, "problems.obstacle_radius.0"),
        (big_goal, "goal_radius: a goal of radius 20.0 does not fit"),
        (far_goal, "min_goal_distance"),
        (bad_beta, "system"),
        (bad_system, "system"),
    ]


@pytest.mark.parametrize("mutate, expected", _mutations())
def test_config_errors_name_the_key(tmp_path, mutate, expected):
    cfg = _quick()
    mutate(cfg)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(cfg))
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert expected in message and "\n" not in message

    result = CliRunner().invoke(app, ["experiment", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and expected in lines[0]
    assert "Traceback" not in result.output


def test_missing_and_malformed_files(tmp_path):
    runner = CliRunner()
    result = runner.invoke(app, ["calibrate", str(tmp_path / "nope.yaml"), "--out", "x.json"])
    assert result.exit_code == 2 and "cannot read config" in result.output
    bad = tmp_path / "bad.yaml"
    bad.write_text("seed: [unclosed")
    result = runner.invoke(app, ["calibrate", str(bad), "--out", "x.json"])
    assert result.exit_code == 2 and "not valid YAML" in result.output


def test_config_defaults_are_the_objects_defaults():
    """Config sections repeat their objects' defaults; they must not drift apart."""
    from cct_drake.config import QuadrotorDynamicsConfig, RRTConfig, TrajoptOptionsConfig
    from cct_drake.dynamics import QuadrotorParams
    from cct_drake.planners import RRTOptions, TrajoptOptions

    assert QuadrotorParams(**QuadrotorDynamicsConfig().model_dump()) == QuadrotorParams()
    assert TrajoptOptions(**TrajoptOptionsConfig().model_dump()) == TrajoptOptions()
    rrt = RRTConfig().model_dump(exclude={"name"})
    assert RRTOptions(**{**rrt, "hold_steps": tuple(rrt["hold_steps"])}) == RRTOptions()
