"""The cct-drake command line: calibrate, solve, run experiments, compare planners.

Every failure ends with one line on stderr: bad input (a config error, an unknown option
value, an unreadable calibration, an output path that cannot be written or that is one of the
command's inputs, a damaged store, a full disk) with exit code 2, an interruption with what
the run kept and exit code 130 (Ctrl-C) or 143 (SIGTERM). Result directories carry the
resolved config, the seed and the package version, so every run can be replayed
(:mod:`cct_drake.workflows.batch.run_directory`).

What the commands do lives in the workflows; what is left here is their options, the checks
made before any work and the printed output, one module per job:

- :mod:`~cct_drake.cli.main`: the command group ``app``, its global options and the entry
  point; :mod:`~cct_drake.cli.options`: the options several commands share;
- one module per command (group): :mod:`~cct_drake.cli.calibrate`,
  :mod:`~cct_drake.cli.solve`, :mod:`~cct_drake.cli.experiment`,
  :mod:`~cct_drake.cli.reproduce`, :mod:`~cct_drake.cli.compare`,
  :mod:`~cct_drake.cli.train` (``train-nominal``), :mod:`~cct_drake.cli.configs` (with where
  the shipped configs are), :mod:`~cct_drake.cli.recorded` (``export-plans``, ``certify`` and
  ``calibrate``'s record options);
- :mod:`~cct_drake.cli.runs`: how the batch commands run (their shared options, executor,
  stores, run record);
  :mod:`~cct_drake.cli.checks`: the checks made before any work;
  :mod:`~cct_drake.cli.errors`: how failures are reported.
"""

from cct_drake.cli.main import COMMANDS, app, main

__all__ = ["COMMANDS", "app", "main"]
