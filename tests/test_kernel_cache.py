"""The RRT kernel compiles once per machine, for the shipped models and for a user's own."""

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import numba as nb
import numpy as np
import pytest
from toy_models import Point, point_step

from cct_drake.planners import RRTPlanner
from cct_drake.planners._kernel_cache import CACHE_ENV, _not_importable, rrt_kernel_for
from cct_drake.problems import Circle, PlanningProblem, Workspace

TESTS = Path(__file__).resolve().parent


PROBLEM = PlanningProblem(Workspace(0, 0, 10, 10), (Circle((5.0, 5.0), 1.5),),
                          np.array([1.0, 1.0]), Circle((9.0, 9.0), 0.8), horizon=300)

PLAN_IN_A_PROCESS = f"""
import json, logging, sys
logging.basicConfig(level=logging.INFO, format="%(message)s")
sys.path.insert(0, {str(TESTS)!r})
import numpy as np
from test_kernel_cache import PROBLEM
from toy_models import Point, point_step
from cct_drake.planners import RRTPlanner
from cct_drake.planners._kernel_cache import rrt_kernel_for

result = RRTPlanner(Point()).plan(PROBLEM, np.random.default_rng(0))
stats = rrt_kernel_for(point_step).stats
print(json.dumps({{"compiled": sum(stats.cache_misses.values()),
                  "loaded": sum(stats.cache_hits.values()),
                  "controls": result.controls.tolist()}}))
"""


@pytest.mark.slow  # compiles the RRT kernel into an empty cache: about 7 s of CPU
def test_a_model_in_a_test_file_compiles_once_and_later_processes_reuse_it(
        monkeypatch, tmp_path):
    env = {**os.environ, CACHE_ENV: str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", PLAN_IN_A_PROCESS], env=env, check=True,
                           capture_output=True, text=True) for _ in range(2)]
    first, second = (json.loads(run.stdout) for run in runs)
    assert (first["compiled"], first["loaded"]) == (1, 0)
    assert "compiling the RRT for point (first run on this machine" in runs[0].stderr
    assert (second["compiled"], second["loaded"]) == (0, 1)
    assert "compiling" not in runs[1].stderr
    assert first["controls"] == second["controls"]
    assert (tmp_path / ".gitignore").read_text().splitlines()[-1] == "*"
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    result = RRTPlanner(Point()).plan(PROBLEM, np.random.default_rng(0))
    stats = rrt_kernel_for(point_step).stats
    assert (sum(stats.cache_misses.values()), sum(stats.cache_hits.values())) == (0, 1)
    assert result.found and PROBLEM.solved_by(result.nominal_states)
    np.testing.assert_array_equal(result.controls, first["controls"])


def test_a_step_that_cannot_be_imported_or_cached_falls_back_with_a_notice(
        monkeypatch, tmp_path, caplog):
    @nb.njit
    def local_step(x, u, params, out):
        out[0] = x[0]

    assert "cannot be imported by name" in _not_importable(local_step)
    assert _not_importable(point_step) is None
    (tmp_path / "file").write_text("")
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "file" / "cache"))
    with caplog.at_level(logging.WARNING):
        kernel = rrt_kernel_for.__wrapped__(point_step)
    assert kernel.args == (point_step,)  # the uncached template, bound to the step
    assert len(caplog.records) == 1 and "cannot write the cache" in caplog.records[0].message
