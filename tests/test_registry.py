"""Every kind is registered in the module that defines it, and the registries find the
built-ins by walking their packages: a new system, planner or score is one new file in the
package, with no edit elsewhere."""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from cct_drake.registry import PLANNERS, SCORES, SYSTEMS, Registry, registering_modules

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
PLUGIN = TESTS / "plugin_pkg" / "cct_drake_example_plugin"
REGISTRIES = [(SYSTEMS, "cct_drake.dynamics"), (PLANNERS, "cct_drake.planners"),
              (SCORES, "cct_drake.scores")]


def _builtins(registry: Registry):
    return [registry.get(n) for n in registry.names()
            if registry.get(n).config.__module__.startswith("cct_drake.")]


def _defined_in(thing) -> str:
    return thing.__module__


@pytest.mark.parametrize(("registry", "package"), REGISTRIES, ids=lambda r: getattr(r, "kind", r))
def test_each_builtin_is_registered_with_its_builders_where_they_are_defined(registry, package):
    """The section class, the builders and the registration line are one module of the
    kind's package, and that module is one the registry's walk finds."""
    kinds = _builtins(registry)
    assert len(kinds) >= 2
    found = registering_modules(package)
    for kind in kinds:
        module = kind.config.__module__
        assert module in found, (kind.name, module, found)
        builders = [b for b in (kind.build, getattr(kind, "true_systems", None),
                                getattr(kind, "from_identity", None)) if b is not None]
        assert {_defined_in(b) for b in builders} <= {module}, kind.name
        source = Path(sys.modules[module].__file__).read_text()
        assert "register(" in source and kind.config.__name__ in source


def test_the_pipeline_registers_nothing():
    """No central list: the floor that builds objects from sections only looks kinds up."""
    for module in ("workflows/build.py", "workflows/systems.py", "config/experiment.py",
                   "config/planners.py"):
        assert ".register(" not in (ROOT / "cct_drake" / module).read_text(), module


def test_the_scores_have_one_registry():
    """A score's class and its section are one entry: the class for calibration files, the
    section for configs (``auto`` chooses among the others and has no class)."""
    from cct_drake.scores import FullStateScore, FullStateScoreConfig, score_class

    assert SCORES.get("full-state").config is FullStateScoreConfig
    assert score_class("full-state") is FullStateScore
    assert SCORES.get("auto").build is None


def test_the_walk_imports_the_modules_that_register_and_only_them(tmp_path, monkeypatch):
    """A module dropped into a kind's package is found by walking it; a module of the package
    that registers nothing (here one that cannot even be imported) is never imported."""
    package = tmp_path / "kinds_pkg"
    package.mkdir()
    (package / "__init__.py").write_text(
        "from cct_drake.registry import Registry\n\nTHINGS = Registry('thing', 'kinds_pkg')\n")
    (package / "heavy.py").write_text("raise ImportError('a module that registers nothing')\n")
    for name in ("first", "dropped_in"):
        (package / f"{name}.py").write_text(textwrap.dedent(f"""
            from typing import ClassVar

            from cct_drake.registry import Kind
            from kinds_pkg import THINGS


            class Options:
                name: ClassVar[str] = {name!r}


            THINGS.register(Kind(Options))
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    from kinds_pkg import THINGS

    assert registering_modules("kinds_pkg") == ["kinds_pkg.dropped_in", "kinds_pkg.first"]
    assert "dropped_in" in THINGS and "first" in THINGS
    assert "kinds_pkg.heavy" not in sys.modules


DROPPED = {  # the example plug-in's modules, renamed, dropped into the package's own folders
    "dynamics/dropped_integrator.py": (PLUGIN / "integrator.py", "single-integrator",
                                       "dropped-integrator"),
    "planners/dropped_line.py": (PLUGIN / "straight_line.py", "straight-line", "dropped-line"),
    "scores/dropped_taxicab.py": (PLUGIN / "taxicab.py", "test-taxicab", "dropped-taxicab"),
}

USE_THE_DROPPED_KINDS = """
import json, sys
import cct_drake
from cct_drake.config import load_config
from cct_drake.workflows import build

config = load_config(sys.argv[1])
nominal = build.nominal_model(config.system)
planner = build.make_planner(config.planner, nominal)
score = build.make_score(config.calibration.score[0], nominal)
print(json.dumps({"package": cct_drake.__file__, "nominal": nominal.name,
                  "true": [s.label for s in build.true_systems(config.system)],
                  "planner": planner.name, "score": score.name}))
"""


@pytest.mark.slow
def test_one_new_file_per_kind_in_a_copy_of_the_package(tmp_path):
    """In a copy of the package, a system, a planner and a score are each one new file in
    their package's folder (the example plug-in's modules, renamed), with no edit elsewhere:
    a config names them and the pipeline builds them."""
    copy = tmp_path / "cct_drake"
    shutil.copytree(ROOT / "cct_drake", copy,
                    ignore=shutil.ignore_patterns("__pycache__", "*.pt", "*.nbi", "*.nbc"))
    for target, (source, name, new) in DROPPED.items():
        (copy / target).write_text(source.read_text().replace(f'"{name}"', f'"{new}"'))
    config = tmp_path / "dropped.yaml"
    config.write_text(textwrap.dedent("""
        system: {name: dropped-integrator, dt: 0.1, max_speed: 2.0, gains: [0.9]}
        problems: {n_obstacles: 0, goal_radius: 4.0, horizon: 400}
        planner: {name: dropped-line, speed_fraction: 0.5}
        calibration: {n_problems: 20, plans_per_problem: 1, score: dropped-taxicab}
        evaluation: {n_problems: 4, alphas: [0.2], baseline: false}
    """))
    run = subprocess.run([sys.executable, "-c", USE_THE_DROPPED_KINDS, str(config)],
                         capture_output=True, text=True, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(tmp_path)})
    assert run.returncode == 0, run.stderr
    built = json.loads(run.stdout.splitlines()[-1])
    assert Path(built.pop("package")).parent == copy
    assert built == {"nominal": "dropped-integrator", "true": ["gain=0.9"],
                     "planner": "dropped-line", "score": "dropped-taxicab"}
