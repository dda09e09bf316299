"""The config section of a true system plugged in by import path (``name: python``)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag

from cct_drake.config.base import Section


class PythonTrueSystemConfig(Section):
    """A simulator of the user's own, as a true system of any case study.

    ``entry`` is ``"module:function"``; ``function(**options)`` returns an object with
    ``execute(controls, x_init, rng) -> states`` (:class:`~cct_drake.dynamics.TrueSystem`).
    ``label`` names its rows (default: ``python=`` and the entry). The calibration's identity
    records the entry and the options, so a file certifies only plans of that simulator.
    """

    name: Literal["python"]
    entry: str = Field(pattern=r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")
    options: dict[str, Any] = Field(default_factory=dict)
    label: str | None = None

    def default_label(self) -> str:
        return f"python={self.entry}"


def _kind(entry) -> str:
    name = entry.get("name") if isinstance(entry, dict) else getattr(entry, "name", None)
    return "python" if name == "python" else "own"


def or_plugged_in(own: type):
    """The type of a ``true_systems`` entry: ``own`` (a system's own kind of true system), or
    a plugged-in one when the entry says ``name: python`` (so that a bad entry's error is
    about the kind it means)."""
    return Annotated[Annotated[own, Tag("own")] | Annotated[PythonTrueSystemConfig,
                                                            Tag("python")],
                     Discriminator(_kind)]
