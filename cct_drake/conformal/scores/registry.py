"""The registered scores, by name: one dict, filled by a class decorator.

A calibration file stores its score as :meth:`Score.to_dict` (``{"name": ..., options}``) and
a config names its score; both are turned back into a score class here, so adding a score is
its own file plus ``@register_score`` on its class. A name not registered here is looked for
in the installed plug-ins (:func:`cct_drake.plugins.load_installed`) before it is refused, so
that a calibration file of a plug-in's score reads back.

Example
-------
>>> import numpy as np
>>> from cct_drake.conformal.scores import PositionScore
>>> score_class("position") is PositionScore
True
>>> score_from_dict({"name": "position", "position_indices": [0, 2]})
PositionScore((0, 2))
"""

from __future__ import annotations

from cct_drake import plugins
from cct_drake.conformal.scores.base import Score

SCORES: dict[str, type[Score]] = {}
"""Score name -> score class (its :meth:`~Score.from_dict` and :meth:`~Score.from_spec`)."""


def register_score(cls: type[Score]) -> type[Score]:
    """Class decorator: register ``cls`` under its ``name`` (a name may be registered once)."""
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise TypeError(f"{cls.__qualname__} needs a class attribute `name` to be registered")
    if SCORES.setdefault(name, cls) is not cls:
        raise ValueError(f"a score named {name!r} is registered already "
                         f"({SCORES[name].__qualname__})")
    return cls


def score_class(name: str) -> type[Score]:
    """The score class registered under ``name``; a one-line error naming the known ones."""
    if name not in SCORES:
        plugins.load_installed()
    try:
        return SCORES[name]
    except KeyError:
        raise ValueError(f"unknown score {name!r}; known: {sorted(SCORES)}") from None


def score_from_dict(data: dict) -> Score:
    """Rebuild a score saved with :meth:`Score.to_dict`."""
    return score_class(data.get("name")).from_dict(data)
