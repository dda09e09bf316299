"""Registries of the package's swappable kinds: systems, planners, scores, executors, controllers.

A kind is registered once, by name, in the module that defines it, and everything that
chooses among kinds looks it up here: the config reads a section (``system``, ``planner``, a
``score``) into the registered config class of the section's ``name``
(:mod:`cct_drake.sections`), and :mod:`cct_drake.workflows.build` builds the object with the
registered ``build``. A kind is therefore one module: its object, its config class and one
registration line, e.g. ``PLANNERS.register(Kind(RRTOptions, RRTPlanner))``;
``docs/extending.md`` has the how-to.

Nothing lists the built-ins: the first look-up in a registry imports its package's modules
that register kinds (:func:`registering_modules`: every module of the package that imports
this one, found by walking the package), so a module dropped into ``cct_drake/dynamics``,
``cct_drake/planners`` or ``cct_drake/scores`` is found as it is. A registering module imports
no heavy dependency at its top (Drake, torch), since reading a config imports it. Installed
plug-ins (the entry-point group ``cct_drake.plugins``, :mod:`cct_drake.plugins`) are imported
the first time a name the built-ins do not have is looked up, or the names are listed: a
config of built-in kinds imports none.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from cct_drake import plugins


@dataclass(frozen=True)
class Kind:
    """One registered kind: its config class and how to build its object.

    Attributes
    ----------
    config : type
        The config section's class (a frozen dataclass or a pydantic model) with a class
        attribute ``name``, the section's ``name`` key and the registry key.
    build : callable or None
        Builds the object, with the arguments in its constructor's order: planners
        ``build(dynamics, config)`` (the planner class itself, where its constructor takes
        the model and its options); systems ``build(config)``, the nominal model; scores the
        :class:`~cct_drake.scores.Score` class (its ``from_spec`` and ``from_dict``);
        controllers ``build(config, nominal)``. None where nothing is built from the section
        (``auto``, which chooses among the other scores).
    """

    config: type
    build: Callable[..., Any] | None = None

    @property
    def name(self) -> str:
        return self.config.name


@dataclass(frozen=True)
class SystemKind(Kind):
    """A registered system: ``build(config)`` is its nominal model.

    Attributes
    ----------
    true_systems : callable or None
        ``true_systems(config)``: the true systems the plans are executed on (a list of
        :class:`~cct_drake.dynamics.true_system.TrueSystem`: a label and the dynamics).
    from_identity : callable or None
        ``from_identity(params)``: the true system a calibration's identity describes, from
        its parameters (the identity without ``name``), for ``solve --calibration``.
    """

    true_systems: Callable[..., list] | None = None
    from_identity: Callable[[dict], Any] | None = None


_IMPORTS_REGISTRY = re.compile(r"^(from|import)\s+cct_drake\.registry\b", re.MULTILINE)


def registering_modules(package: str) -> list[str]:
    """The modules of ``package`` that register kinds: those whose source imports this module
    at its top level, found by walking the package (:func:`pkgutil.iter_modules`), sorted.

    The source is read, not imported, so that a module of the package that imports a heavy
    dependency but registers nothing (``planners/trajopt.py``: Drake) stays unimported.
    """
    spec = importlib.util.find_spec(package)
    found = []
    for info in pkgutil.iter_modules(spec.submodule_search_locations, f"{package}."):
        source = importlib.util.find_spec(info.name).loader.get_source(info.name) or ""
        if _IMPORTS_REGISTRY.search(source):
            found.append(info.name)
    return sorted(found)


class Registry:
    """Named entries of one kind; a look-up of an unknown name is a one-line error.

    Parameters
    ----------
    kind : str
        What the entries are, for messages (``planner``).
    builtins : str, optional
        Where the built-in entries are registered, imported on the first look-up (so that
        this module imports nothing of the package): a module, or a package whose registering
        modules (:func:`registering_modules`) are imported with it.
    """

    def __init__(self, kind: str, builtins: str | None = None):
        self.kind = kind
        self._builtins = builtins
        self._entries: dict[str, Any] = {}

    def register(self, entry, name: str | None = None):
        """Add ``entry`` under ``name`` (default: ``entry.name``); returns ``entry``.

        A name registered twice is an error, so that a plug-in cannot silently replace a
        built-in.
        """
        name = entry.name if name is None else name
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def _load(self, name: str | None = None) -> None:
        """Import the built-ins, then the installed plug-ins unless ``name`` is a built-in."""
        if self._builtins is not None:
            module, self._builtins = self._builtins, None
            if importlib.import_module(module).__spec__.submodule_search_locations:
                for member in registering_modules(module):
                    importlib.import_module(member)
        if name is None or name not in self._entries:
            plugins.load_installed()

    def get(self, name: str):
        """The entry registered as ``name``."""
        self._load(name)
        if name not in self._entries:
            raise ValueError(f"{self.kind} {name!r} is unknown; known: {self.names()}")
        return self._entries[name]

    def names(self) -> list[str]:
        """The registered names, sorted."""
        self._load()
        return sorted(self._entries)

    def __contains__(self, name) -> bool:
        self._load(name)
        return name in self._entries


SYSTEMS = Registry("system", builtins="cct_drake.dynamics")
PLANNERS = Registry("planner", builtins="cct_drake.planners")
SCORES = Registry("score", builtins="cct_drake.scores")
EXECUTORS = Registry("executor", builtins="cct_drake.workflows.batch.executors")
CONTROLLERS = Registry("controller", builtins="cct_drake.controllers")
