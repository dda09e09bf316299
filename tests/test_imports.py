"""Imports stay light: ``import cct_drake`` loads no heavy dependency, and each loads only
where it is used (Drake for trajopt; torch for training, never for planning)."""

import ast
import subprocess
import sys
from pathlib import Path

import cct_drake

HEAVY = ("numba", "pydrake", "torch")
CONFIG = Path(__file__).resolve().parents[1] / "experiments" / "configs" / "quadrotor_quick.yaml"


def loaded_after(code: str) -> list[str]:
    """The heavy modules a fresh interpreter has loaded after running ``code``."""
    probe = f"{code}\nimport sys\nprint([m for m in {HEAVY!r} if m in sys.modules])"
    run = subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True,
                         text=True)
    return ast.literal_eval(run.stdout.splitlines()[-1])


def test_import_cct_drake_loads_no_compiler_drake_or_torch():
    assert loaded_after("import cct_drake") == []


def test_every_exported_name_is_reachable():
    for name in cct_drake.__all__:
        assert getattr(cct_drake, name) is not None
    assert cct_drake.__version__ == "0.1.0"
    assert "RRTPlanner" in dir(cct_drake) and cct_drake.geometry.__name__ == "cct_drake.geometry"


def test_planning_on_the_learned_model_loads_neither_drake_nor_torch():
    code = f"""
from cct_drake.config import load_config
from cct_drake.workflows import build
config = load_config({str(CONFIG)!r})
build.make_planner(config.planner, build.nominal_model(config.system))
"""
    assert loaded_after(code) == ["numba"]
    assert "pydrake" in loaded_after("from cct_drake import TrajoptPlanner")
