import numpy as np
import pytest

from cct_drake.problems import Circle, PlanningProblem, Workspace


def _problem(**kw):
    args = dict(workspace=Workspace(0, 0, 10, 10), obstacles=(Circle((5.0, 5.0), 1.0),),
                x_init=np.array([1.0, 1.0, 0.0]), goal=Circle((8.0, 8.0), 1.5), horizon=20)
    args.update(kw)
    return PlanningProblem(**args)


def test_tightening_inflates_obstacles_erodes_walls_and_contracts_goal():
    p = _problem().tightened(0.5)
    # Obstacle inflated to radius 1.5: a point 1.4 from the centre is not free, 1.6 is.
    assert p.free_clearance([[5.0, 6.4]], steps=0)[0] < 0 <= p.free_clearance([[5.0, 6.6]], 0)[0]
    # Workspace eroded by 0.5.
    assert p.free_clearance([[0.4, 3.0]], steps=0)[0] < 0 <= p.free_clearance([[0.6, 3.0]], 0)[0]
    # Goal contracted to radius 1.
    assert p.goal_clearance([[8.0, 9.1]], steps=0)[0] < 0 <= p.goal_clearance([[8.0, 8.9]], 0)[0]
    # Original problem unchanged; margins add up.
    assert p.original().free_clearance([[5.0, 6.4]], steps=0)[0] > 0
    assert np.allclose(p.tightened(0.25).tube.offsets, 0.75)


def test_per_step_margins_apply_by_time_index():
    margins = np.linspace(0.0, 2.0, 21)
    p = _problem().tightened(margins)
    pts = np.tile([[5.0, 7.5]], (21, 1))  # 1.5 from the obstacle surface
    clearance = p.free_clearance(pts)  # default: consecutive steps 0..20
    np.testing.assert_allclose(clearance, 1.5 - margins)


def test_a_single_time_step_of_any_integer_type_reads_as_its_index():
    # a Python bool is an int (True is step 1), never a mask; numpy integers alike; one
    # trajectory of 3 points and of H + 1 points, and steps outside [0, H] refused
    p = _problem().tightened(np.linspace(0.0, 2.0, 21))
    for n in (3, 21):
        pts = np.tile([[5.0, 7.5]], (n, 1))
        for step in (True, np.int8(1), np.uint8(1)):
            np.testing.assert_array_equal(p.margin_at(pts, step), p.margin_at(pts, 1))
            np.testing.assert_array_equal(p.free_clearance(pts, step), p.free_clearance(pts, 1))
        np.testing.assert_array_equal(p.margin_at(pts, False), np.zeros(n))
        for step in (-1, 21, np.int64(-1)):
            with pytest.raises(ValueError, match=r"time steps must lie in \[0, 20\]"):
                p.margin_at(pts, step)


@pytest.mark.parametrize(
    "q, reason",
    [(1.2, "start is not free"), (1.6, "start is not free"), (0.5, None)],
)
def test_infeasible_after_tightening_is_reported(q, reason):
    got = _problem().tightened(q).infeasibility_reason()
    assert (got is None) if reason is None else reason in got


def test_empty_goal_is_reported():
    p = _problem(x_init=np.array([3.0, 3.0, 0.0])).tightened(1.6)
    assert "goal region is empty" in p.infeasibility_reason()


def test_negative_or_infinite_margins_are_refused():
    with pytest.raises(ValueError):
        _problem().tightened(-0.1)
    with pytest.raises(ValueError):
        _problem().tightened(np.inf)
    with pytest.raises(ValueError, match="per-step"):
        _problem().tightened(np.zeros(5))


def test_solved_by_checks_every_state_and_the_end():
    p = _problem()
    through_obstacle = np.array([[1.0, 1.0, 0], [5.0, 5.0, 0], [8.0, 8.0, 0]])
    around = np.array([[1.0, 1.0, 0], [3.0, 7.0, 0], [8.0, 8.0, 0]])
    short = np.array([[1.0, 1.0, 0], [3.0, 7.0, 0]])
    assert not p.solved_by(through_obstacle)
    assert p.solved_by(around)
    assert not p.solved_by(short)


def test_dict_round_trip():
    p = _problem()
    q = PlanningProblem.from_dict(p.to_dict())
    assert q.to_dict() == p.to_dict()


def test_sampler_follows_the_paper_distribution(paper_distribution, car):
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = paper_distribution.sample(rng, car.initial_state)
        assert len(p.obstacles) == 5
        assert all(1.0 <= o.radius <= 3.0 for o in p.obstacles)
        start = p.positions(p.x_init)
        assert p.free_clearance(start[None], steps=0)[0] > 0
        assert p.free_clearance(np.array([p.goal.center]), steps=0)[0] > 0
        assert np.linalg.norm(np.array(p.goal.center) - start) >= 15.0
        assert p.goal.radius == 5.0 and p.horizon == 500
        assert -np.pi <= p.x_init[2] <= np.pi


def test_sampler_is_seeded(paper_distribution, car):
    a = paper_distribution.sample(np.random.default_rng(7), car.initial_state)
    b = paper_distribution.sample(np.random.default_rng(7), car.initial_state)
    assert a.to_dict() == b.to_dict()
