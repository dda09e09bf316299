"""The example plug-in of ``tests/plugin_pkg``, installed: a single integrator, a
straight-line planner and a taxicab score kept outside the package and found through the
entry-point group ``cct_drake.plugins``.

The tests of extending from outside import its modules from here, which fails (never skips)
with the command that installs it when it is missing.
"""

from importlib.metadata import PackageNotFoundError, distribution

import pytest

try:
    distribution("cct-drake-example-plugin")
except PackageNotFoundError:
    pytest.fail("the example plug-in cct-drake-example-plugin is not installed: run "
                "`.venv/bin/pip install --no-deps -e tests/plugin_pkg` (as .ci/run does)",
                pytrace=False)

from cct_drake_example_plugin import integrator, straight_line, taxicab

__all__ = ["integrator", "straight_line", "taxicab"]
