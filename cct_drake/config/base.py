"""Config errors and validation: one-line errors naming the key, YAML read strictly.

The sections themselves are defined with the kinds they configure (:mod:`cct_drake.sections`
holds what they share); :func:`validate` checks a mapping against a model and turns a
validation error into a one-line :class:`ConfigError`, :func:`read_yaml` reads a file
(:func:`load_yaml` and :func:`yaml_problem`, its strict parsing and its one-line YAML errors,
serve the other YAML the package reads: map_server maps).
:mod:`cct_drake.config.loading` puts them together for the experiment config; this module
knows no model, so every config module can import it.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError


class ConfigError(ValueError):
    """A config that cannot be used; the message is one line naming the key."""


def _key_path(loc: tuple, data) -> str:
    """The config keys of an error location, without the tags pydantic adds for unions.

    A tagged union inserts the member's tag into the location; it is dropped when the input
    at that point has no such key.
    """
    keys, node = [], data
    for part in loc:
        if isinstance(node, dict) and part not in node and isinstance(part, str) and keys:
            continue  # a union tag, not a key of the user's config
        keys.append(str(part))
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            node = None
    return ".".join(keys)


def _first_error(err: ValidationError, data) -> str:
    first = err.errors()[0]
    loc = _key_path(first["loc"], data)
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
        msg = "unknown key"
    return f"{loc}: {msg}" if loc else msg


def validate(data, model, source: str = "config", context=None):
    """Validate a config mapping as ``model``; raise :class:`ConfigError` in one line.
    ``context`` reaches the validators (``config_dir``: the folder relative paths in the
    config are read from)."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    try:
        return model.model_validate(data, context=context)
    except ValidationError as err:
        raise ConfigError(f"{source}: {_first_error(err, data)}") from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a key given twice in one mapping is an error (PyYAML
    keeps the last value silently, so a pasted override would hide the original)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r} (line {key_node.start_mark.line + 1})",
                    key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _UniqueKeyLoader.construct_mapping)


def load_yaml(text: str):
    """The YAML document ``text``, read safely and strictly: a key given twice in one mapping
    is a :class:`yaml.YAMLError` naming it and its line."""
    return yaml.load(text, Loader=_UniqueKeyLoader)


def read_yaml(path: Path):
    """The YAML document of a config file; a one-line :class:`ConfigError` if it cannot be
    read or parsed (a key given twice in a mapping is an error)."""
    try:
        return load_yaml(path.read_text())
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, not a config file") from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read config ({err.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a text file") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({yaml_problem(err)})") from None


def yaml_problem(err: yaml.YAMLError) -> str:
    """One line of a YAML error: its problem and where, without the quoted source."""
    problem = getattr(err, "problem", None)
    mark = getattr(err, "problem_mark", None)
    if problem is None:
        return str(err).splitlines()[0]
    return problem if mark is None or "line" in problem else f"{problem}, line {mark.line + 1}"
