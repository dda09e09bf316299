"""Nothing a user gives is lost, and every failure is one true line (issue 22, "Data loss and
wrong advice"): each test below failed on the code before the fix."""

import re
import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from cct_drake.cli import app
from cct_drake.conformal.quantile import conformal_rank, min_calibration_size

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
QUICK = CONFIGS / "dubins_quick.yaml"
PYTHON_NOISE = re.compile(r"Traceback|[A-Z]\w*(Error|Exception):|\[Errno")
TINY = {"calibration": {"n_problems": 4, "plans_per_problem": 2},
        "evaluation": {"n_problems": 3, "alphas": [0.5]}}


def _yaml(tmp_path: Path, changes: dict, name: str = "c.yaml", base: Path = QUICK) -> Path:
    data = yaml.safe_load(base.read_text())
    for section, values in changes.items():
        if isinstance(values, dict):
            data.setdefault(section, {}).update(values)
        else:
            data[section] = values
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def fails(args, code: int = 2) -> str:
    """Run the CLI; assert exit ``code`` and one clean line on stderr; return that line."""
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == code, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert not PYTHON_NOISE.search(lines[0]), lines[0]
    return lines[0]


# ----------------------------------------------------------------- A5: --alpha 1e-30


def _by_search(alpha, delta=None):
    n = 0
    while conformal_rank(n, alpha, delta) > n:
        n += 1
    return n


@pytest.mark.parametrize("delta", [None, 0.5, 0.1, 0.01])
def test_min_calibration_size_in_closed_form_agrees_with_the_rank(delta):
    for alpha in [*(i / 200 for i in range(1, 200)), 1 / 3, 1 / 7, 0.001]:
        assert min_calibration_size(alpha, delta) == _by_search(alpha, delta), alpha


def test_a_tiny_alpha_answers_at_once():
    start = time.perf_counter()
    n = min_calibration_size(1e-30)
    assert time.perf_counter() - start < 0.1
    assert 0.99e30 < n < 1.01e30
    assert min_calibration_size(1e-30, 0.1) > n


def test_solve_at_a_tiny_alpha_is_one_line_in_under_a_second(tmp_path):
    config = _yaml(tmp_path, TINY)
    start = time.perf_counter()
    line = fails(["solve", config, "--problem", "0", "--alpha", "1e-30", "--quiet"])
    assert time.perf_counter() - start < 1.0
    assert "--alpha 1e-30: q would be infinite" in line
    assert "(calibration.n_problems); choose --alpha of at least 0.2" in line


# ----------------------------------------------------------------- A6: n_problems: 1e12


@pytest.mark.parametrize("section", ["calibration", "evaluation"])
def test_a_huge_problem_count_is_refused_at_load_with_the_bound(tmp_path, section):
    config = _yaml(tmp_path, {section: {"n_problems": 10**12}})
    start = time.perf_counter()
    line = fails(["calibrate", config, "--out", tmp_path / "cal.json", "--quiet"])
    assert time.perf_counter() - start < 5
    assert f"{section}.n_problems: Input should be less than or equal to 100000" in line
    assert not (tmp_path / "cal.json").exists()
