"""Every config error is one line naming the key, with exit code 2 on the CLI."""

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import ConfigError, ExperimentConfig, TrainConfig, load_config, parse_config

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


DUMPS = json.loads((Path(__file__).parent / "data" / "config_dumps.json").read_text())
"""Dumps computed on main before the configs became the objects' dataclasses."""


@pytest.mark.parametrize("name", sorted(p.name for p in CONFIGS.glob("*.yaml")))
def test_shipped_config_dumps_are_unchanged(name):
    """Calibration identities and store hashes are built from these dumps."""
    model = TrainConfig if name.startswith("train_") else ExperimentConfig
    dump = load_config(CONFIGS / name, model).model_dump(mode="json")
    assert name in DUMPS["shipped"], f"{name} is new: python tests/data/make_config_dumps.py"
    assert json.loads(json.dumps(dump)) == DUMPS["shipped"][name]


@pytest.mark.parametrize("case", sorted(DUMPS["sections"]["inputs"]))
def test_section_dumps_are_unchanged_and_reload(case):
    """Planner sections with and without ``name``, nested ones, every score and system."""
    data = {"system": {"name": "dubins", "betas": [0.1]}, **DUMPS["sections"]["inputs"][case]}
    config = parse_config(data)
    dump = config.model_dump(mode="json")
    assert json.loads(json.dumps(dump)) == DUMPS["sections"]["dumps"][case]
    assert parse_config(dump) == config


def test_sections_are_the_objects_options():
    from dataclasses import asdict

    from cct_drake.config import QuadrotorDynamicsConfig, TrajoptConfig
    from cct_drake.dynamics import QuadrotorParams
    from cct_drake.planners import RRTOptions, TrajoptOptions

    config = parse_config({"system": {"name": "dubins", "betas": [0.1]},
                           "planner": {"hold_steps": [2, 4]},
                           "planners": [{"name": "trajopt", "eps": 0.01},
                                        {"name": "rrt+trajopt", "rrt": {"goal_bias": 0.1}}]})
    assert config.planner == RRTOptions(hold_steps=(2, 4))
    trajopt, seeded = config.planners
    assert isinstance(trajopt, TrajoptConfig) and trajopt.options() == TrajoptOptions(eps=0.01)
    assert seeded.rrt == RRTOptions(goal_bias=0.1) and seeded.trajopt == TrajoptOptions()
    # the quadrotor's section has the parameters' fields and defaults, but ``stochastic``
    params = asdict(QuadrotorDynamicsConfig())
    assert QuadrotorParams(**params, stochastic=True) == QuadrotorParams()


@pytest.mark.parametrize("planner, expected", [
    ({"name": "rrt", "goal_bias": 1.5}, "planner.goal_bias: Input should be less than or equal"),
    ({"max_iterations": True}, "planner.max_iterations: expected a number or text, got a bool"),
    ({"hold_steps": [5, 2]}, "planner.hold_steps: must be [min, max] with min <= max"),
    ({"solver": "ipopt"}, "planner.solver: only a trajopt planner takes this option"),
    ({"name": "teleport"}, "planner.name: unknown planner 'teleport'; known: ["),
    ({"name": "rrt+trajopt", "rrt": {"name": "trajopt"}}, "planner.rrt.name: must be 'rrt'"),
    ({"name": "rrt+trajopt", "trajopt": {"seed": "rrt"}}, "planner.trajopt.seed: unknown key"),
    ({"name": "trajopt", "eps": -1}, "planner.eps: Input should be greater than or equal to 0"),
])
def test_registered_sections_are_strict(planner, expected):
    with pytest.raises(ConfigError) as err:
        parse_config({"system": {"name": "dubins", "betas": [0.1]}, "planner": planner})
    assert expected in str(err.value) and "\n" not in str(err.value)


def test_unknown_system_and_missing_name_are_one_line():
    with pytest.raises(ConfigError, match=r"system\.name: unknown system 'tank'; known: "
                                          r"\['dubins', 'quadrotor'"):
        parse_config({"system": {"name": "tank"}})
    with pytest.raises(ConfigError, match=r"system: name missing: one of \['dubins', "):
        parse_config({"system": {"betas": [0.1]}})


def test_a_kind_is_registered_once():
    from cct_drake.planners import RRTOptions
    from cct_drake.registry import PLANNERS, Kind

    with pytest.raises(ValueError, match="planner 'rrt' is already registered"):
        PLANNERS.register(Kind(RRTOptions))


@pytest.mark.parametrize("config, entries, message", [
    ("quadrotor_quick", [{"label": ""}], r"true_systems\.0\.label: String should have at least 1"),
    ("dubins_quick", [{"label": "", "turn_gain": 0.9}], r"true_systems\.0\.label: String should"),
    ("dubins_quick", [{"name": "python", "entry": "a:b", "label": ""}],
     r"true_systems\.0\.label: String should"),
    ("quadrotor_quick", [{"label": "a"}, {"label": "a"}],
     r"labels must be unique, got \['a', 'a'\]"),
    ("dubins_quick", [{"turn_gain": 0.9}, {"label": "gain=0.9", "heading_drift": 0.0}],
     r"labels must be unique, got \[.*'beta=0.2', 'gain=0.9', 'gain=0.9'\]"),
])
def test_true_system_labels_are_non_empty_and_unique(config, entries, message):
    # an empty label was a traceback for the quadrotor and silently the default for Dubins
    cfg = load_config(f"experiments/configs/{config}.yaml")
    with pytest.raises(ConfigError, match=message) as err:
        cfg.updated({"system": {"true_systems": entries}})
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("calibration, message", [
    ({"n_problems": 4, "score": {"name": "auto", "fit_fraction": 0.3}},
     "score: auto's fit_fraction 0.3 of 4 problems leaves 1 to choose the score on; it needs "
     "at least 2"),
    ({"n_problems": 10, "method": "deployment-matched", "pilot_fraction": 0.1,
      "score": "auto"},
     "score: auto's pilot_fraction 0.1 of 10 problems leaves 1 to choose the score on; it "
     "needs at least 2"),
])
def test_auto_needs_two_problems_to_halve_its_fit_split(calibration, message):
    """``auto`` fits the candidates' shapes on one half of its fit split and judges them on
    the other: with one problem it fitted and judged on the same one."""
    with pytest.raises(ConfigError) as err:
        parse_config({"system": {"name": "dubins", "betas": [0.1]}, "calibration": calibration})
    assert message in str(err.value) and len(str(err.value).splitlines()) == 1
    # two problems are enough
    if "pilot_fraction" in calibration:
        calibration = {**calibration, "pilot_fraction": 0.2}
    else:
        calibration = {**calibration, "score": {"name": "auto", "fit_fraction": 0.5}}
    parse_config({"system": {"name": "dubins", "betas": [0.1]}, "calibration": calibration})


def test_the_method_field_takes_exactly_the_calibration_methods():
    from typing import get_args

    from cct_drake.config import CALIBRATION_METHODS, CalibrationConfig

    assert get_args(CalibrationConfig.model_fields["method"].annotation) == CALIBRATION_METHODS
