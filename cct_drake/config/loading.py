"""Reading an experiment config: a mapping or a YAML file into a validated model.

:func:`parse_config` and :func:`load_config` default to :class:`ExperimentConfig` (the
training command passes its own model); the checks and errors are :mod:`cct_drake.config.base`'s.
Kept apart from that module so that the experiment config, which uses its validation, does not
import the module that defaults to it.
"""

from __future__ import annotations

from pathlib import Path

from cct_drake.config.base import read_yaml, validate
from cct_drake.config.experiment import ExperimentConfig


def parse_config(data: dict, source: str = "config", model=None, context=None):
    """Validate a config mapping as ``model`` (default :class:`ExperimentConfig`); raise
    :class:`~cct_drake.config.ConfigError` in one line. ``context`` reaches the validators
    (``config_dir``: the folder relative paths in the config are read from)."""
    return validate(data, ExperimentConfig if model is None else model, source, context)


def load_config(path, model=None):
    """Read and validate a YAML config file (an :class:`ExperimentConfig` by default)."""
    path = Path(path)
    return parse_config(read_yaml(path), str(path), model, {"config_dir": path.parent})
