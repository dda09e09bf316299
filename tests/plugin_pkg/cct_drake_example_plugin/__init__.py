"""An example cct_drake plug-in: one module per kind, each registering itself when imported.

- :mod:`.integrator`: a dynamics model (a single integrator) with its ``system`` section and
  its true systems (one per gain error);
- :mod:`.straight_line`: a planner (straight to the goal's centre);
- :mod:`.taxicab`: a score (the 1-norm of the position deviation).

The package's ``pyproject.toml`` names the three modules in the entry-point group
``cct_drake.plugins``; cct_drake imports them the first time a config or a calibration file
names a kind its built-ins do not have.
"""
