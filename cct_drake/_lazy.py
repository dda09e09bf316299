"""Lazy re-exports for the package's ``__init__`` modules (PEP 562).

``import cct_drake`` has to stay fast and must not load Drake, torch or compiled code: a
name re-exported by a package is imported from its module on first access instead, and kept
in the package afterwards. A package's submodules are reachable as attributes the same way
(``cct_drake.geometry`` after ``import cct_drake``), as they were when the ``__init__``
modules imported everything.
"""

from __future__ import annotations

import importlib
import sys


def lazy_exports(package: str, modules: dict[str, tuple[str, ...]]):
    """The module ``__getattr__`` and ``__dir__`` of ``package``, and the exported names.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    modules : dict
        ``{module: names}``: each name is imported from its (absolute) module on first access.

    Returns
    -------
    (callable, callable, list of str)
        ``__getattr__`` and ``__dir__``, to be bound at the package's top level, and the
        names (for ``__all__``).
    """
    exports = {name: module for module, names in modules.items() for name in names}

    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(exports[name]), name)
        else:
            try:
                value = importlib.import_module(f"{package}.{name}")
            except ModuleNotFoundError as err:
                if err.name != f"{package}.{name}":
                    raise
                raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(exports))

    return __getattr__, __dir__, sorted(exports)
