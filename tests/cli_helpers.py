"""What the command-line failure tests share: small configs and the one-clean-line check."""

import re
from pathlib import Path

import yaml
from typer.testing import CliRunner

from cct_drake.cli import app

CONFIGS = Path(__file__).resolve().parents[1] / "experiments" / "configs"
QUICK = CONFIGS / "dubins_quick.yaml"
PYTHON_NOISE = re.compile(r"Traceback|[A-Z]\w*(Error|Exception):|\[Errno")
"""What must never reach a user's terminal: a traceback, an exception's name, an errno."""
TINY = {"calibration": {"n_problems": 4, "plans_per_problem": 2},
        "evaluation": {"n_problems": 3, "alphas": [0.5]}}
"""Overrides that make a run of the quick config take seconds."""


def config_file(tmp_path: Path, changes: dict, name: str = "c.yaml", base: Path = QUICK) -> Path:
    """``base`` with ``changes`` merged into its sections, written to ``tmp_path / name``."""
    data = yaml.safe_load(base.read_text())
    for section, values in changes.items():
        if isinstance(values, dict):
            data.setdefault(section, {}).update(values)
        else:
            data[section] = values
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def fails(args, code: int = 2, after_warnings: bool = False) -> str:
    """Run the CLI; assert exit ``code`` and one clean line on stderr (``after_warnings``:
    the last, after the run's calibration warnings); return that line."""
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == code, (result.exit_code, result.output)
    lines = result.stderr.strip().splitlines()
    if after_warnings:
        assert all(line.startswith("calibration ") for line in lines[:-1]), result.stderr
        lines = lines[-1:]
    assert len(lines) == 1, result.stderr
    assert not PYTHON_NOISE.search(lines[0]), lines[0]
    return lines[0]
