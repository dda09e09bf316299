"""Registries of the package's swappable kinds: systems, planners, scores, executors.

A kind is registered once, by name, and everything that chooses among kinds looks it up here:
the config reads a section (``system``, ``planner``, a ``score``) into the registered config
class of the section's ``name`` (:mod:`cct_drake.config`), and
:mod:`cct_drake.workflows.build` builds the object with the registered ``build``. A plug-in
(:mod:`cct_drake.plugins`) therefore adds a system, planner or score in one module: its object,
its config class and one registration line, e.g.
``PLANNERS.register(Kind(MyOptions, build_my_planner))``; ``docs/extending.md`` has the
how-to, and the files a built-in kind still touches.

The built-in systems, planners and scores are registered by :mod:`cct_drake.workflows.build`
(where their ``build`` functions live), imported on the first look-up; the executors by
:mod:`cct_drake.workflows.executors`; the tracking laws (``execution.controller``) by
:mod:`cct_drake.controllers`. Installed plug-ins (the entry-point group
``cct_drake.plugins``, :mod:`cct_drake.plugins`) are imported the first time a name the
built-ins do not have is looked up, or the names are listed: a config of built-in kinds
imports none.
"""

from __future__ import annotations

import importlib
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
        Builds the object from a config instance (planners: ``build(config, dynamics)``;
        systems: ``build(config)``, the nominal model); None where the builder is not looked
        up here (scores).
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
        :class:`~cct_drake.workflows.build.TrueSystem`).
    from_identity : callable or None
        ``from_identity(params)``: the true system a calibration's identity describes, from
        its parameters (the identity without ``name``), for ``solve --calibration``.
    """

    true_systems: Callable[..., list] | None = None
    from_identity: Callable[[dict], Any] | None = None


class Registry:
    """Named entries of one kind; a look-up of an unknown name is a one-line error.

    Parameters
    ----------
    kind : str
        What the entries are, for messages (``planner``).
    builtins : str, optional
        A module that registers the built-in entries, imported on the first look-up (so that
        this module imports nothing of the package).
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
            importlib.import_module(module)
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


SYSTEMS = Registry("system", builtins="cct_drake.workflows.build")
PLANNERS = Registry("planner", builtins="cct_drake.workflows.build")
SCORES = Registry("score", builtins="cct_drake.workflows.build")
EXECUTORS = Registry("executor", builtins="cct_drake.workflows.executors")
CONTROLLERS = Registry("controller", builtins="cct_drake.controllers")
