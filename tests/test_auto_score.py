"""The ``auto`` score: a choice per level on the fit split, the quantile on the rest."""

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.config import ConfigError, auto_candidates, parse_config
from cct_drake.conformal import (
    Calibration,
    CalibrationMismatch,
    LevelwiseCalibration,
    PositionScore,
    calibrations_to_json,
    load_calibrations,
    max_certified_level,
    save_calibrations,
)
from cct_drake.dynamics import Dubins
from cct_drake.problems import Circle, PlanningProblem, Workspace
from cct_drake.workflows import build
from cct_drake.workflows.calibration import calibrate_scores

ALONE = [{"name": "full-state"}, {"name": "position"},
         {"name": "time-normalized", "norm": "position", "fit_fraction": 0.5},
         {"name": "displacement-normalized", "norm": "position"},
         {"name": "displacement-capsule", "fit_fraction": 0.5}]
NAMES = [spec["name"] for spec in ALONE]


def _config(choose_by: str, alphas=(0.7, 0.5, 0.1)):
    return parse_config({
        "system": {"name": "dubins", "betas": [0.1]},
        "planner": {"max_iterations": 500}, "problems": {"horizon": 300},
        "calibration": {"n_problems": 24, "plans_per_problem": 2, "score": [
            {"name": "auto", "fit_fraction": 0.5, "choose_by": choose_by}, *ALONE]},
        "evaluation": {"alphas": list(alphas)}})


@pytest.fixture(scope="module")
def calibrations():
    return {by: calibrate_scores(_config(by), workers=1, progress=False)
            for by in ("success", "room")}


@pytest.mark.parametrize("choose_by", ["success", "room"])
def test_auto_chooses_per_level_on_the_fit_split_and_keeps_the_quantile_split(
        calibrations, choose_by):
    """At each level the choice is the best candidate on the selection problems (the first on a
    tie); the level's scores are then exactly the chosen score's own on the quantile split,
    problems the choice never saw."""
    cals = calibrations[choose_by]
    auto = cals["beta=0.1", "auto"]
    assert isinstance(auto, LevelwiseCalibration) and auto.alphas == [0.1, 0.5, 0.7]
    info = auto.metadata["auto"]
    assert info["choose_by"] == choose_by and info["fit_quantile_split"] == [6, 12]
    for level in info["levels"]:
        merit = level["merit"]
        assert list(merit) == NAMES and all(0 <= m <= 1 for m in merit.values())
        assert level["chosen"] == next(n for n in NAMES if merit[n] == max(merit.values()))
        chosen = auto.level(level["alpha"])
        assert chosen.score.name == level["chosen"] == auto.chosen(level["alpha"])
        assert chosen.problem_indices.min() >= 12
        assert set(chosen.score.fit_indices) <= set(range(12))
        own = cals["beta=0.1", level["chosen"]]
        keep = np.isin(own.problem_indices, chosen.problem_indices)
        assert keep.sum() == chosen.n
        np.testing.assert_allclose(chosen.scores, own.scores[keep])
        assert auto.q(level["alpha"]) == chosen.q(level["alpha"])


def test_a_solved_problem_is_one_left_non_empty(calibrations):
    """``success`` counts plans the tube certifies, which needs a non-empty tightened
    problem: per candidate and level it is at most ``room``'s fraction, and the planner
    fails somewhere (else the two criteria would be the same)."""
    judged = {by: calibrations[by]["beta=0.1", "auto"].metadata["auto"]["levels"]
              for by in ("success", "room")}
    gaps = []
    for success, room in zip(judged["success"], judged["room"], strict=True):
        assert success["q_fit"] == room["q_fit"]
        for name in NAMES:
            assert success["merit"][name] <= room["merit"][name]
            gaps.append(room["merit"][name] - success["merit"][name])
    assert max(gaps) > 0


def test_choose_by_is_checked():
    with pytest.raises(ConfigError, match="choose_by"):
        _config("luck")


def _levelwise():
    low = Calibration(np.arange(1.0, 20.0), system="dubins")
    position = Calibration(np.arange(1.0, 20.0) / 10, system="dubins", score=PositionScore())
    return LevelwiseCalibration({0.5: position, 0.1: low}, system="dubins",
                                metadata={"label": "beta=0.1"})


def test_a_levelwise_calibration_round_trips_and_refuses_other_levels(tmp_path):
    cal = _levelwise()
    save_calibrations(tmp_path / "cal.json", [cal])
    (back,) = load_calibrations(tmp_path / "cal.json")
    assert isinstance(back, LevelwiseCalibration) and back.score_name == "auto"
    assert back.chosen(0.5) == "position" and back.chosen(0.1) == "full-state"
    for alpha in (0.5, 0.1):
        assert back.q(alpha) == cal.q(alpha)
        np.testing.assert_array_equal(back.level(alpha).scores, cal.level(alpha).scores)
    with pytest.raises(CalibrationMismatch, match=r"alpha=0.3 was not calibrated.*0.1, 0.5"):
        back.q(0.3)


def test_the_highest_certified_level_is_searched_over_the_calibrated_levels():
    """A straight plan with 3 units of clearance: the position tube at 1 - α = 0.5 (radius
    1.0) certifies it, the full-state one at 0.9 (radius 18) does not."""
    nominal = Dubins()
    problem = PlanningProblem(Workspace(0, 0, 30, 10), (), np.array([2.0, 5.0, 0.0]),
                              Circle((12.0, 5.0), 3.5), horizon=120)
    controls = np.zeros((100, 1))
    assert max_certified_level(_levelwise(), controls, problem, nominal) == 0.5
    assert max_certified_level(_levelwise(), np.zeros((10, 1)), problem, nominal) is None
    # Tubes of two scores are not nested: certified at 0.9 but not at 0.5 is no level at all.
    low = Calibration(np.arange(1.0, 20.0), system="dubins")
    swapped = LevelwiseCalibration({0.5: low, 0.1: _levelwise().level(0.5)}, system="dubins")
    assert swapped.q(0.1) < swapped.q(0.5)
    assert max_certified_level(swapped, controls, problem, nominal) is None


def test_solve_reads_an_auto_calibration_file(tmp_path):
    """``calibrate --out`` writes what ``solve --calibration`` reads; a level auto did not
    choose at is refused in one line, exit 2."""
    cfg = _config("success").model_dump(mode="json")
    cfg["calibration"]["score"] = [cfg["calibration"]["score"][0]]
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = tmp_path / "cal.json"
    run = CliRunner().invoke(app, ["calibrate", str(path), "--out", str(out), "--quiet",
                                   "--workers", "1"])
    assert run.exit_code == 0, run.output
    assert json.loads(out.read_text())["calibrations"][0]["score_name"] == "auto"
    solved = CliRunner().invoke(app, ["solve", str(path), "--problem", "0", "--alpha", "0.5",
                                      "--calibration", str(out)])
    assert solved.exit_code == 0, solved.output
    assert "(beta=0.1, auto, sup-over-plans)" in solved.output
    refused = CliRunner().invoke(app, ["solve", str(path), "--problem", "0", "--alpha", "0.3",
                                       "--calibration", str(out)])
    assert refused.exit_code == 2
    errors = [line for line in refused.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "alpha=0.3 was not calibrated" in errors[0]


def test_auto_with_the_deployment_matched_method_is_each_chosen_candidates_own():
    """With the deployment-matched method, auto chooses on the pilot split (and the selection
    problems); each level is then exactly the matched calibration of the chosen candidate
    alone at that level (same pilot, same matched plans and scores), so its guarantee is
    that method's. It needs the planner to certify, like any matched calibration."""
    from cct_drake.conformal import MatchedCalibration
    from cct_drake.sections import dump_registered

    base = {"seed": 2, "system": {"name": "dubins", "betas": [0.1]},
            "planner": {"max_iterations": 500}, "problems": {"horizon": 300},
            "calibration": {"n_problems": 20, "plans_per_problem": 2,
                            "method": "deployment-matched", "pilot_iterations": 1},
            "evaluation": {"alphas": [0.7, 0.5, 0.2]}}

    def calibration(score):
        cfg = parse_config({**base, "calibration": {**base["calibration"], "score": [score]}})
        return cfg, calibrate_scores(cfg, workers=1, progress=False)

    cfg, cals = calibration({"name": "auto", "judge_problems": 20})
    auto = cals["beta=0.1", "auto"]
    assert isinstance(auto, LevelwiseCalibration) and auto.method == "deployment-matched"
    info = auto.metadata["auto"]
    assert info["shape_split"] == [0, 4] and info["fit_quantile_split"] == [4, 8]  # A = 0..7
    for level in info["levels"]:
        alpha, inner = level["alpha"], auto.level(level["alpha"])
        assert isinstance(inner, MatchedCalibration) and inner.alphas == [alpha]
        candidate = next(c for c in auto_candidates(cfg.calibration.score[0])
                         if c.name == level["chosen"])
        _, alone = calibration(dump_registered(candidate))
        own = alone["beta=0.1", candidate.name].level(alpha)
        assert inner.level(alpha).pilot == own.pilot
        np.testing.assert_array_equal(inner.level(alpha).scores, own.scores)
        assert inner.level(alpha).problem_indices.min() >= 8
    path_text = calibrations_to_json([auto])
    (back,) = load_calibrations_text(path_text)
    assert back.method == "deployment-matched" and back.alphas == auto.alphas
    assert back.level(0.5).metadata["pilot_split"] == [0, 8]
    with pytest.raises(CalibrationMismatch, match="certifies only plans of its planner"):
        back.certify(np.zeros((1, 1)), build.sample_problem(cfg, "test", 0),
                     build.nominal_model(cfg.system), 0.5)


def test_a_chosen_candidate_that_is_a_listed_score_is_that_scores_matched_level():
    """Listed beside the five candidates, auto plans nothing twice: each of its levels is the
    listed chosen score's matched level itself (same pilot, plans and scores)."""
    listed = [{"name": "full-state"}, {"name": "position"},
              {"name": "time-normalized", "norm": "position", "profile": "fitted"},
              {"name": "displacement-normalized", "norm": "position"},
              {"name": "displacement-capsule"}]
    cfg = parse_config({
        "seed": 2, "system": {"name": "dubins", "betas": [0.1]},
        "planner": {"max_iterations": 500}, "problems": {"horizon": 300},
        "calibration": {"n_problems": 20, "plans_per_problem": 2,
                        "method": "deployment-matched", "pilot_iterations": 1,
                        "score": [*listed, {"name": "auto", "judge_problems": 10}]},
        "evaluation": {"alphas": [0.7, 0.2]}})
    cals = calibrate_scores(cfg, workers=1, progress=False)
    assert set(cals) == {("beta=0.1", s["name"]) for s in listed} | {("beta=0.1", "auto")}
    auto = cals["beta=0.1", "auto"]
    for level in auto.metadata["auto"]["levels"]:
        alpha = level["alpha"]
        own = cals["beta=0.1", level["chosen"]].level(alpha)
        assert auto.level(alpha).level(alpha) is own


def load_calibrations_text(text):
    from cct_drake.conformal import calibrations_from_json

    return calibrations_from_json(text)


def test_with_a_pac_quantile_auto_judges_at_the_level_the_final_rank_targets():
    """With ``pac_delta``, the PAC rank among the few scores of the fit split would be far
    higher than the final quantile's (or infinite); the candidates are judged at the level
    the final PAC rank targets instead, capped at the highest the fit split resolves, so each
    level whose final quantile is finite was judged on every candidate's finite tube."""
    cfg = parse_config({
        "system": {"name": "dubins", "betas": [0.1]}, "planner": {"max_iterations": 500},
        "problems": {"horizon": 300},
        "calibration": {"n_problems": 40, "plans_per_problem": 2, "pac_delta": 0.1,
                        "score": [{"name": "auto", "fit_fraction": 0.2,
                                   "judge_problems": 10}]},
        "evaluation": {"alphas": [0.5, 0.3, 0.1]}})
    auto = calibrate_scores(cfg, workers=1, progress=False)["beta=0.1", "auto"]
    assert auto.pac_delta == 0.1
    finite = 0
    for level in auto.metadata["auto"]["levels"]:
        if np.isfinite(auto.q(level["alpha"])):
            finite += 1
            assert all(q is not None for q in level["q_fit"].values())
    assert finite >= 2


def test_solve_refuses_a_level_auto_will_not_calibrate_before_calibrating(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(_config("success").model_dump(mode="json")))
    run = CliRunner().invoke(app, ["solve", str(path), "--problem", "0", "--alpha", "0.3"])
    assert run.exit_code == 2
    assert run.output.strip().splitlines() == [
        "error: --alpha 0.3: this config calibrates per level, at alphas 0.1, 0.5, 0.7 only "
        "(evaluation.alphas)"]


def test_selection_runs_on_the_pool_and_resumes_from_the_store(tmp_path, monkeypatch):
    """Each selection problem is a pool task kept in the result store as it finishes: a second
    calibration with the same store plans none of them again and chooses the same."""
    from cct_drake.workflows.batch.store import ResultStore
    from cct_drake.workflows.calibration import auto_score

    cfg = _config("success")
    with ResultStore(tmp_path / "store.sqlite") as store:
        first = calibrate_scores(cfg, workers=2, progress=False, store=store)
        assert store.counts()["selection"] == 50  # one row per selection problem
    monkeypatch.setattr(auto_score, "_judge_problem", _never)
    with ResultStore(tmp_path / "store.sqlite") as store:
        again = calibrate_scores(cfg, workers=1, progress=False, store=store)
    assert again["beta=0.1", "auto"].metadata["auto"] == first["beta=0.1", "auto"].metadata["auto"]


def _never(*args):
    raise AssertionError("a stored selection problem was judged again")


def _problem_scores(n_problems, aborted_index, horizon=20):
    """Hand-made envelopes of every ``auto`` candidate on ``n_problems`` problems, all
    planned, the problem ``aborted_index`` with an aborted recorded execution (its envelope
    cut short: small, as a real one is)."""
    from cct_drake.config import AutoScoreConfig, candidate_key
    from cct_drake.workflows.calibration.problem_scores import ProblemScores

    nominal = Dubins()
    candidates = auto_candidates(AutoScoreConfig())
    results = []
    for index in range(n_problems):
        envelopes = {}
        for candidate in candidates:
            env = build.deviation_score(candidate, nominal).empty_envelope(horizon + 1)
            steps = np.arange(horizon + 1) + 1.0
            env[...] = 0.01 * (index + 1) * steps if index != aborted_index else 1e-6
            envelopes[candidate_key(candidate)] = env
        results.append(ProblemScores(index, 2, {"recorded": envelopes},
                                     aborted=index == aborted_index))
    return nominal, candidates, results


def test_an_aborted_problem_scores_infinity_for_every_candidate():
    """The recorded route's rule (an aborted execution's problem scores ``+inf``) holds for
    ``auto``'s candidates as for a listed score: its cut-short envelope scored small and
    finite there, pulling the candidates' fit quantiles down."""
    from cct_drake.config import candidate_key
    from cct_drake.workflows.calibration.auto_score import _candidate_scores

    nominal, candidates, results = _problem_scores(8, aborted_index=5)
    scores = _candidate_scores(results, "recorded", candidates, nominal, np.arange(4),
                               np.arange(4, 8))
    for candidate in candidates:
        score, judged = scores[candidate.name]
        assert len(judged) == 4  # the aborted problem is kept, not dropped
        assert np.isinf(judged[1]), candidate.name
        envelope = results[4].envelopes["recorded"][candidate_key(candidate)]
        assert judged[0] == score.from_deviations(envelope) < np.inf, candidate.name


def test_problem_scores_keep_aborted_through_the_store():
    from cct_drake.workflows.calibration.problem_scores import ProblemScores

    _, _, results = _problem_scores(2, aborted_index=1)
    for result in results:
        data = json.loads(json.dumps(result.to_json()))
        back = ProblemScores.from_json(data)
        assert back.aborted == result.aborted
        assert back.envelopes.keys() == result.envelopes.keys()
    old = results[0].to_json()
    del old["aborted"]  # a record stored before the key was written
    assert ProblemScores.from_json(old).aborted is False
