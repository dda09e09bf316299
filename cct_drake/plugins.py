"""Finding plug-ins: outside modules that register systems, planners, scores or executors.

A plug-in is a module that registers its kinds when it is imported, exactly as a built-in
does (``SYSTEMS.register(...)``, ``PLANNERS.register(...)``, ``SCORES.register(...)``; see
``docs/extending.md``). There are two ways to have one imported:

- an installed distribution names it in the entry-point group ``cct_drake.plugins``
  (:data:`ENTRY_POINT_GROUP`)::

      [project.entry-points."cct_drake.plugins"]
      integrator = "my_package.integrator"

  Every such module is imported once, by :func:`load_installed`, the first time a registry is
  asked for a name that the built-ins do not have or for the list of its names
  (:class:`cct_drake.registry.Registry`). A config that names only built-in kinds therefore
  imports no plug-in, and a plug-in's kinds are usable from every config and CLI command;
- the command line's ``--plugin MODULE`` imports a module that is not installed (a dotted
  module name on ``sys.path``, or the path of a ``.py`` file), by :func:`load_module`.

This module imports nothing of the package, so that the registries (floor 0) can call it.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType

ENTRY_POINT_GROUP = "cct_drake.plugins"
"""The entry-point group an installed plug-in registers its modules in."""

_installed_loaded = False


class PluginError(ValueError):
    """A plug-in cannot be imported: one line naming the plug-in and why."""


def load_installed() -> list[str]:
    """Import every module named in :data:`ENTRY_POINT_GROUP`, once per process.

    Returns
    -------
    list of str
        The entry points' values (module names) imported by this call; empty after the first.

    Raises
    ------
    PluginError
        An entry point's module cannot be imported (one line naming the entry point).
    """
    global _installed_loaded
    if _installed_loaded:
        return []
    _installed_loaded = True  # first: a plug-in that looks a name up while imported
    loaded = []
    for point in entry_points(group=ENTRY_POINT_GROUP):
        try:
            importlib.import_module(point.value)
        except Exception as err:  # whatever a third-party import raises, as one line
            raise PluginError(f"plug-in {point.name!r} ({point.value}, entry point of "
                              f"{_distribution(point)}) cannot be imported: {_reason(err)}"
                              ) from err
        loaded.append(point.value)
    return loaded


def load_module(spec: str) -> ModuleType:
    """Import the plug-in ``spec``: a ``.py`` file's path or a dotted module name.

    A file is imported under its stem as module name (``plugins/my_score.py`` is
    ``my_score``), so that a numba kernel it defines can be cached; a module imported already
    is not imported again.

    Raises
    ------
    PluginError
        It cannot be found or its import fails (one line naming ``spec``).
    """
    try:
        if spec.endswith(".py") or "/" in spec:
            return _load_file(Path(spec))
        return importlib.import_module(spec)
    except PluginError:
        raise
    except Exception as err:
        raise PluginError(f"{spec}: cannot be imported: {_reason(err)}") from err


def _load_file(path: Path) -> ModuleType:
    if not path.is_file():
        raise PluginError(f"{path}: no such file")
    name = path.stem
    if name in sys.modules:
        loaded = getattr(sys.modules[name], "__file__", None)
        if loaded is not None and Path(loaded).resolve() == path.resolve():
            return sys.modules[name]
        raise PluginError(f"{path}: a module named {name!r} is imported already ({loaded}); "
                          "rename the file")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _distribution(point) -> str:
    dist = getattr(point, "dist", None)
    return dist.name if dist is not None else "an installed package"


def _reason(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text or type(err).__name__
