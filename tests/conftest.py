"""Shared fixtures: small hand-made problems and the paper's Dubins distribution."""

import matplotlib
import numpy as np
import pytest

from cct_drake.dynamics import Dubins
from cct_drake.problems import Circle, PlanningProblem, ProblemDistribution, Workspace

matplotlib.use("Agg")  # tests draw off-screen


@pytest.fixture
def car():
    return Dubins()


@pytest.fixture
def paper_distribution():
    return ProblemDistribution(Workspace(0, 0, 25, 25), 5, (1.0, 3.0), 5.0, 15.0, 500)


@pytest.fixture
def open_problem():
    """No obstacles; the goal lies straight ahead of the start."""
    return PlanningProblem(Workspace(0, 0, 25, 25), (), np.array([3.0, 12.5, 0.0]),
                           Circle((20.0, 12.5), 3.0), horizon=400)


@pytest.fixture
def blocked_problem():
    """An obstacle sits on the straight line from the start to the goal."""
    return PlanningProblem(Workspace(0, 0, 25, 25), (Circle((12.0, 12.5), 2.5),),
                           np.array([3.0, 12.5, 0.0]), Circle((21.0, 12.5), 3.0), horizon=400)
