"""Scores beyond the paper's: position-only and time-normalized, and per-step margins."""

import math

import numpy as np
import pytest

from cct_drake.config import ConfigError, parse_config
from cct_drake.conformal import (
    Calibration,
    CapsuleComponents,
    DisplacementCapsuleScore,
    DisplacementNormalizedScore,
    FullStateScore,
    PositionScore,
    PowerProfile,
    TimeNormalizedScore,
    calibration_from_json,
    calibrations_to_json,
    certify,
    fit_capsule,
    fit_profile,
)
from cct_drake.dynamics import Dubins
from cct_drake.planners import (
    PlanStatus,
    RRTOptions,
    RRTPlanner,
    SeededPlanner,
    TrajoptPlanner,
)
from cct_drake.problems import Circle, PlanningProblem, Tube, Workspace
from cct_drake.scores import score_from_dict
from cct_drake.workflows import build
from cct_drake.workflows.calibration import calibrate_scores

DT = 0.1


# ---------------------------------------------------------------- synthetic trajectories
def draw(rng, n, n_plans=3, t_max=40):
    """Nominal and true trajectories ``(n, plans, t_max + 1, 4)`` of ``n`` synthetic problems.

    State ``(x, y, vx, vy)``. Each problem has its own drift rate, so position deviations grow
    linearly in time at a problem-dependent speed, plus a random walk; velocities deviate a
    lot (which the position score ignores). Plans end at random steps; after its end a plan's
    true state equals its nominal one (zero deviation, like the padding of envelopes).
    """
    shape = (n, n_plans)
    rate = rng.gamma(4.0, 0.05, size=(n, 1, 1, 1))
    nominal = rng.normal(size=(*shape, t_max + 1, 4)).cumsum(axis=2)
    dev = np.zeros_like(nominal)
    t = np.arange(1, t_max + 1)[:, None] * DT
    direction = rng.normal(size=(*shape, 1, 2))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    walk = rng.normal(scale=0.02, size=(*shape, t_max, 2)).cumsum(axis=2)
    dev[..., 1:, :2] = rate * t * direction + walk
    dev[..., 1:, 2:] = rng.normal(scale=1.0, size=(*shape, t_max, 2))
    ends = rng.integers(10, t_max + 1, size=(*shape, 1))
    dev[np.arange(t_max + 1) > ends] = 0.0
    return list(zip(nominal, nominal + dev, strict=True))


def calibration_for(kind, problems):
    """A calibration of ``kind`` on synthetic problems (a fitted profile uses the first 10)."""
    position = PositionScore((0, 1))
    if kind == "position":
        score, used = position, range(len(problems))
    elif kind == "time-normalized-power":
        score, used = TimeNormalizedScore(PowerProfile(DT, 1.0, 1e-3), position), range(
            len(problems))
    elif kind == "displacement-normalized":
        score, used = DisplacementNormalizedScore(position, (0, 1), 0.1), range(len(problems))
    elif kind == "displacement-capsule":
        measure = CapsuleComponents(floor=0.1)
        fit = range(10)
        components = [measure.normalized_deviations(*problems[i]).max(axis=0) for i in fit]
        score = fit_capsule(components, list(fit), floor=0.1)
        used = range(10, len(problems))
    else:
        fit = range(10)
        envelopes = [position.normalized_deviations(*problems[i]).max(axis=0) for i in fit]
        score = TimeNormalizedScore(fit_profile(envelopes, list(fit)), position)
        used = range(10, len(problems))
    scores = [score.score(*problems[i]) for i in used]
    return Calibration(scores, "synthetic", score, problem_indices=list(used))


@pytest.mark.parametrize("kind", ["position", "time-normalized-power", "time-normalized-fitted",
                                  "displacement-normalized", "displacement-capsule"])
def test_coverage_holds_over_fresh_calibration_draws(kind):
    # Marginal coverage over M independent calibration/test draws must lie within
    # [1 - α, k/(n + 1)] up to 4 standard deviations of the mean (normal approximation):
    # each side fails by chance with probability ~3e-5, so this test with ~6e-5.
    rng = np.random.default_rng(7)
    alpha, n_cal, n_test, reps = 0.2, 40, 40, 150
    covered = []
    for _ in range(reps):
        cal = calibration_for(kind, draw(rng, n_cal))
        covered.append(np.mean([cal.covered(nom, true, alpha) for nom, true in draw(rng, n_test)]))
    n, k = cal.n, cal.rank(alpha)
    var_c = k * (n + 1 - k) / ((n + 1) ** 2 * (n + 2))  # Var of Beta(k, n + 1 - k)
    mean_c = k / (n + 1)
    sd = math.sqrt((var_c + mean_c * (1 - mean_c) / n_test) / reps)
    assert np.mean(covered) >= 1 - alpha - 4 * sd
    assert np.mean(covered) <= mean_c + 4 * sd


def test_a_profile_fitted_on_the_quantile_problems_is_refused():
    position = PositionScore((0, 1))
    problems = draw(np.random.default_rng(0), 12)
    envelopes = [position.normalized_deviations(*p).max(axis=0) for p in problems[:4]]
    score = TimeNormalizedScore(fit_profile(envelopes, [0, 1, 2, 3]), position)
    scores = [score.score(*p) for p in problems]
    with pytest.raises(ValueError, match=r"fitted on calibration problems \[0, 1, 2, 3\]"):
        Calibration(scores, "synthetic", score)  # default indices 0..11 include the fit split
    with pytest.raises(ValueError, match="fitted on calibration problems"):
        Calibration(scores[3:], "synthetic", score, problem_indices=range(3, 12))
    cal = Calibration(scores[4:], "synthetic", score, problem_indices=range(4, 12))
    # Reloading re-runs the check, and a file edited to overlap is refused too.
    back = calibration_from_json(calibrations_to_json([cal]))
    assert back.problem_indices.tolist() == list(range(4, 12))
    data = cal.to_dict()
    data["problem_indices"] = list(range(8))
    with pytest.raises(ValueError, match="fitted on calibration problems"):
        Calibration.from_dict(data)


def test_every_score_round_trips_through_json():
    fitted = fit_profile(np.array([[0, 0.1, 0.3, 0.2], [0, 0.2, 0.1, 0.0]]), [5, 6], floor=0.01)
    scores = [
        FullStateScore(),
        PositionScore((0, 2)),
        TimeNormalizedScore(PowerProfile(0.1, 0.5, 1e-3)),
        TimeNormalizedScore(fitted, PositionScore((1, 2))),
        DisplacementNormalizedScore(PositionScore((0, 1)), (0, 1), 0.05),
        DisplacementCapsuleScore(0.2, 0.01, 0.003, (5, 6), (0, 1), 0.01),
    ]
    np.testing.assert_allclose(fitted.values(6), [0.01, 0.2, 0.3, 0.3, 0.3, 0.3])
    for score in scores:
        assert score_from_dict(score.to_dict()).to_dict() == score.to_dict()
        cal = Calibration([0.5, 1.5, 1.0], "dubins", score, problem_indices=[0, 1, 2])
        back = calibration_from_json(calibrations_to_json([cal]))
        assert type(back.score) is type(score)
        assert back.score.to_dict() == score.to_dict()
        for got, want in zip(back.tube(0.5, 7), cal.tube(0.5, 7), strict=True):
            np.testing.assert_array_equal(got, want)


def _inside(tube, nominal, true):
    """Whether each true position lies in its step's tube, computed from the tube's definition
    (balls of radius ``offsets + slopes·||δ||`` on the segment from ``p̂ - back·δ`` to
    ``p̂ + front·δ``, ``δ`` the nominal displacement from the start), ``(T + 1,)``."""
    p_nom, p = nominal[:, :2], true[:, :2]
    delta = p_nom - p_nom[0]
    n = len(p_nom)
    off, slope, back, front = (np.broadcast_to(np.asarray(v, dtype=float), (n,))[:, None]
                               for v in tube)
    a, b = p_nom - back * delta, p_nom + front * delta
    v = b - a
    vv = np.sum(v * v, axis=-1)
    t = np.clip(np.sum((p - a) * v, axis=-1) / np.where(vv > 0, vv, 1.0), 0.0, 1.0)
    gap = np.linalg.norm(p - (a + t[:, None] * v), axis=-1)
    return gap <= (off + slope * np.linalg.norm(delta, axis=-1, keepdims=True))[:, 0]


def test_a_score_is_at_most_q_exactly_when_the_true_positions_are_in_its_tube():
    # Measure and shape composed: R <= q iff every true position lies in the tube at q,
    # checked against the tube's geometric definition on synthetic trajectories.
    problems = draw(np.random.default_rng(3), 12, n_plans=1)
    position = PositionScore((0, 1))
    fitted = fit_profile([position.normalized_deviations(*problems[i])[0] for i in range(4)],
                         [0, 1, 2, 3])
    measure = CapsuleComponents(floor=0.1)
    scores = [position, TimeNormalizedScore(PowerProfile(DT, 1.0, 1e-3), position),
              TimeNormalizedScore(fitted, position),
              DisplacementNormalizedScore(position, (0, 1), 0.1),
              fit_capsule([measure.normalized_deviations(*problems[i])[0] for i in range(4)],
                          [0, 1, 2, 3], floor=0.1)]
    for score in scores:
        for nominal, true in problems[4:]:
            nominal, true = nominal[0], true[0]
            r = score.score(nominal, true)
            assert r > 0, score
            n = len(nominal)
            assert _inside(score.tube(r * (1 + 1e-9), n), nominal, true).all(), score
            assert not _inside(score.tube(r * (1 - 1e-6), n), nominal, true).all(), score


def test_scores_refuse_bases_they_cannot_compose_with():
    capsule = DisplacementCapsuleScore(0.1, 0.0, 0.01, (0,))
    power = TimeNormalizedScore(PowerProfile(DT))
    for base in (capsule, power):
        with pytest.raises(ValueError, match="base of a time-normalized score must be a plain"):
            TimeNormalizedScore(PowerProfile(DT), base)
    for base in (capsule, power, DisplacementNormalizedScore()):
        with pytest.raises(ValueError, match="displacement-normalized score must be a plain"):
            DisplacementNormalizedScore(base)
    # a displacement-normalized base is a plain maximum: its profile divides the normalized
    # deviation and its tube keeps the displacement slope
    tn = TimeNormalizedScore(PowerProfile(DT), DisplacementNormalizedScore(floor=0.5))
    tube = tn.tube(2.0, 3)
    np.testing.assert_allclose(tube.offsets, [1e-3, 0.1, 0.2])
    np.testing.assert_allclose(tube.slopes, [2e-3, 0.2, 0.4])
    assert score_from_dict(tn.to_dict()).to_dict() == tn.to_dict()
    with pytest.raises(ValueError, match="unknown score 'bogus'"):
        score_from_dict({"name": "bogus"})


def test_position_score_ignores_other_coordinates_and_profiles_scale_radii():
    nominal = np.zeros((3, 3))
    true = np.array([[0, 0, 0], [0.3, 0.4, 5.0], [0.6, 0.8, -2.0]])
    assert PositionScore((0, 1)).score(nominal, true) == pytest.approx(1.0)
    assert FullStateScore().score(nominal, true) > 5
    power = TimeNormalizedScore(PowerProfile(0.5, 1.0, 1e-3), PositionScore((0, 1)))
    assert power.score(nominal, true) == pytest.approx(1.0)  # 0.5 / 0.5 and 1.0 / 1.0
    np.testing.assert_allclose(power.tube(2.0, 3).offsets, [2e-3, 1.0, 2.0])
    with pytest.raises(ValueError, match="positive"):
        PowerProfile(0.1, 1.0, 0.0)


# ---------------------------------------------------------------- per-step margins
@pytest.fixture
def straight_problem():
    """A straight run from (3, 12.5) heading +x passes 1.5 under an obstacle at x = 12."""
    return PlanningProblem(Workspace(0, 0, 25, 25), (Circle((12.0, 15.5), 1.5),),
                           np.array([3.0, 12.5, 0.0]), Circle((20.0, 12.5), 3.0), horizon=200)


def test_rrt_validity_view_and_certificate_agree_on_per_step_margins(straight_problem):
    car = Dubins()
    controls = np.zeros((150, 1))  # ends at x = 18: goal clearance 1
    states = car.rollout(straight_problem.x_init, controls)
    score = TimeNormalizedScore(PowerProfile(car.dt, 1.0, 1e-3))
    # q = 1/15 makes the terminal ball touch the goal's boundary (radius 15 q at t = 150).
    verdicts = set()
    for q in np.linspace(0.0, 0.2, 81):
        radii = score.tube(q, straight_problem.horizon + 1).offsets
        tight = straight_problem.tightened(radii)
        cert = certify(controls, straight_problem, car, radii)
        assert cert.certified == tight.solved_by(states), q
        np.testing.assert_allclose(cert.radii, tight.tube.offsets[:151])
        free = tight.free_clearance(tight.positions(states))
        assert cert.free_margin == pytest.approx(free.min())
        if cert.failed_step is not None and cert.failed_step < 150:
            assert cert.failed_step == int(np.argmax(free < 0))
        verdicts.add(cert.certified)
        assert cert.certified == (q <= 1 / 15 + 1e-12)
    assert verdicts == {True, False}


def test_rrt_plans_under_per_step_margins_are_certified():
    # The start is 0.4 from an obstacle: a constant radius 1 makes the tightened problem
    # infeasible, a tube r_t = 0.1 t Δt (radius ~0 at the start) does not, and whatever the
    # RRT returns under those margins passes the certificate with the same radii.
    car = Dubins()
    problem = PlanningProblem(Workspace(0, 0, 25, 25), (Circle((3.0, 10.9), 1.5),),
                              np.array([3.0, 12.8, 0.0]), Circle((19.0, 12.5), 5.0), horizon=400)
    planner = RRTPlanner(car, RRTOptions(max_iterations=2000))
    constant = planner.plan(problem.tightened(1.0), np.random.default_rng(0))
    assert constant.status is PlanStatus.INFEASIBLE
    score = TimeNormalizedScore(PowerProfile(car.dt, 1.0, 1e-3))
    radii = score.tube(0.1, problem.horizon + 1).offsets
    found = 0
    for seed in range(5):
        plan = planner.plan(problem.tightened(radii), np.random.default_rng(seed))
        if plan.found:
            found += 1
            assert certify(plan.controls, problem, car, radii).certified
    assert found >= 1


def test_rrt_trajopt_and_certificate_agree_on_displacement_tubes(straight_problem):
    # Tubes that grow with the distance from the start, as balls and as capsules reaching
    # back towards the start: the tightened problem's verdict on a hand-made straight plan is
    # the certificate's, and the plans the RRT and trajopt return under a tube are certified.
    car = Dubins()
    controls = np.zeros((150, 1))
    states = car.rollout(straight_problem.x_init, controls)
    for tube in [Tube(0.0, 0.1), Tube(0.0, 0.02, 0.2), Tube(0.01, 0.05, 0.1, 0.02)]:
        tight = straight_problem.tightened(tube)
        cert = certify(controls, straight_problem, car, tube)
        assert cert.certified == tight.solved_by(states)
        free = tight.free_clearance(tight.positions(states))
        assert cert.free_margin == pytest.approx(free.min())
    # The straight run ends 15 from the start, at x = 18, 2 short of the goal's centre: a ball
    # of slope 0.2 (radius 3 there) does not fit in the radius-3 goal; a capsule of slope 0.01
    # reaching back 0.2 of the displacement (to x = 15) does not either; one reaching back
    # 0.04 (to x = 17.4) does.
    assert not certify(controls, straight_problem, car, Tube(0.0, 0.2)).certified
    assert not certify(controls, straight_problem, car, Tube(0.0, 0.01, 0.2)).certified
    assert certify(controls, straight_problem, car, Tube(0.0, 0.01, 0.04)).certified

    problem = PlanningProblem(Workspace(0, 0, 25, 25), (Circle((11.0, 16.0), 2.0),),
                              np.array([3.0, 12.5, 0.0]), Circle((20.0, 12.5), 4.0), horizon=400)
    tube = Tube(1e-3, 0.01, 0.2, 0.0)
    tight = problem.tightened(tube)
    planners = [RRTPlanner(car, RRTOptions(max_iterations=4000)),
                SeededPlanner(RRTPlanner(car), TrajoptPlanner(car))]
    for planner in planners:
        plan = planner.plan(tight, np.random.default_rng(3))
        assert plan.found, planner.name
        assert tight.solved_by(car.rollout(problem.x_init, plan.controls))
        assert certify(plan.controls, problem, car, tube).certified


# ---------------------------------------------------------------- config and workflow
BASE = {"system": {"name": "dubins", "betas": [0.1]}}


def test_config_scores_are_strict():
    cfg = parse_config({**BASE, "calibration": {"score": "position"}})
    assert [s.name for s in cfg.calibration.score] == ["position"]
    many = parse_config({**BASE, "calibration": {"score": [
        "full-state", "position", {"name": "time-normalized", "profile": "power", "power": 0.5}]}})
    assert [s.name for s in many.calibration.score] == ["full-state", "position",
                                                        "time-normalized"]
    assert parse_config(many.model_dump(mode="json")) == many  # the dumped config reloads
    bad = [
        ({"score": "bogus"}, "calibration.score.0.name"),
        ({"score": ["position", "position"]}, "each score may appear once"),
        ({"score": {"name": "position", "power": 2}}, "power: only a time-normalized score"),
        ({"score": {"name": "time-normalized", "profile": "power", "fit_fraction": 0.2}},
         "fit_fraction: only the fitted profile"),
        ({"score": {"name": "time-normalized", "fit_fraction": 0.001}}, "leaves 0 to fit"),
        ({"score": {"name": "time-normalized", "flor": 1}}, "flor: unknown key"),
    ]
    for section, message in bad:
        with pytest.raises(ConfigError, match=message):
            parse_config({**BASE, "calibration": section})


def test_make_score_builds_each_score():
    car = Dubins()
    cfg = parse_config({**BASE, "calibration": {"score": [
        "full-state", "position", {"name": "time-normalized", "profile": "power"}]}})
    full, pos, power = (build.make_score(s, car) for s in cfg.calibration.score)
    assert isinstance(full, FullStateScore) and isinstance(pos, PositionScore)
    assert pos.to_dict()["position_indices"] == list(car.position_indices)
    np.testing.assert_allclose(power.tube(1.0, 3).offsets, [1e-3, 0.1, 0.2])
    fitted = parse_config({**BASE, "calibration": {"score": "time-normalized"}})
    fitted = fitted.calibration.score[0]
    with pytest.raises(ValueError, match="fit deviations are needed"):
        build.make_score(fitted, car)


def test_calibrate_scores_shares_plans_and_splits_the_fitted_profile():
    cfg = parse_config({
        **BASE, "planner": {"max_iterations": 500},
        "problems": {"horizon": 300},
        "calibration": {"n_problems": 5, "plans_per_problem": 2, "score": [
            "full-state", "position", {"name": "time-normalized", "fit_fraction": 0.4},
            "displacement-normalized", {"name": "displacement-capsule", "fit_fraction": 0.4}]},
    })
    cals = calibrate_scores(cfg, workers=1, progress=False)
    names = ["full-state", "position", "time-normalized", "displacement-normalized",
             "displacement-capsule"]
    assert set(cals) == {("beta=0.1", s) for s in names}
    # The slowdown drags the car back along its displacement by exactly beta of it: the
    # displacement-normalized score is beta (up to the floor) and the fitted capsule reaches
    # back beta, with no forward reach (a problem where the planner found no plan is left out).
    displacement = cals["beta=0.1", "displacement-normalized"].scores
    assert displacement.size >= 3
    np.testing.assert_allclose(displacement, 0.1, rtol=1e-2)
    planned = [i for i, k in enumerate(cals["beta=0.1", "full-state"].metadata[
        "plans_per_problem"]) if k > 0]
    capsule = cals["beta=0.1", "displacement-capsule"]
    assert capsule.score.shape.back == pytest.approx(0.1, rel=1e-2)
    assert capsule.score.shape.front < 1e-9
    assert capsule.problem_indices.tolist() == [i for i in planned if i >= 2]
    assert capsule.score.fit_indices == (0, 1)
    full, pos, tn = (cals["beta=0.1", s] for s in ["full-state", "position", "time-normalized"])
    assert full.problem_indices.tolist() == pos.problem_indices.tolist() == planned
    assert tn.problem_indices.tolist() == [i for i in planned if i >= 2]
    assert tn.score.fit_indices == (0, 1)
    # Same plans: the slowdown leaves the heading alone, so position and full state agree.
    np.testing.assert_allclose(pos.scores, full.scores)
    assert tn.score.profile.values(301)[0] == pytest.approx(1e-3)


def test_a_score_tightens_the_original_problem_by_its_tube(open_problem):
    """``Score.tightened``: the problem's own sets shrunk by the tube at ``q`` (an earlier
    tightening is replaced, not added to), the same problem a calibration's ``tighten`` gives."""
    score = score_from_dict({"name": "position", "position_indices": [0, 1]})
    tube = score.tube(0.5, open_problem.horizon + 1)
    tightened = score.tightened(open_problem.tightened(2.0), 0.5)
    expected = open_problem.tightened(tube)
    for part, want in zip(tightened.tube, expected.tube, strict=True):
        np.testing.assert_array_equal(part, want)
    cal = Calibration(np.full(20, 0.5), "dubins", score)
    for part, want in zip(cal.tighten(open_problem.tightened(2.0), 0.1).tube, expected.tube,
                          strict=True):
        np.testing.assert_array_equal(part, want)
