"""What the map tests share: certified plans on a config's map, for an independent check."""

from __future__ import annotations

import numpy as np

from cct_drake.conformal import certify
from cct_drake.workflows import build


def certified_plans(cfg, car, n_problems: int, q: float, seed: int):
    """``(problem, certificate)`` of every plan the config's planner finds on ``n_problems``
    problems of its map distribution tightened by ``q`` (seeds from ``seed``), each certified
    by the shared certificate: a found plan that it rejects fails the calling test."""
    distribution = build.problem_distribution(cfg.problems)
    planner = build.make_planner(cfg.planner, car)
    rng = np.random.default_rng(seed + 1)
    for i in range(n_problems):
        problem = distribution.sample(rng, car.initial_state)
        result = planner.plan(problem.tightened(q), np.random.default_rng(seed + i))
        if not result.found:
            continue
        cert = certify(result.controls, problem, car, q)
        assert cert.certified, cert.reason
        yield problem, cert
