"""The options several commands share, each said once: its flag, its type and its help text.

A typer command's signature is its options' help, so a shared option is an ``Annotated`` type
that each command's signature names (``workers: WorkersOpt = None``); the one value a shared
option writes, the ``--json`` report, is written here too.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from cct_drake.cli.checks import PLANNER_NAMES

ConfigArg = Annotated[
    Path, typer.Argument(metavar="CONFIG", help="YAML experiment config.", show_default=False)
]
ResultDirOpt = Annotated[Path, typer.Option("--out", help="Result directory.")]
WorkersOpt = Annotated[
    int | None, typer.Option("--workers", min=1, help="Processes to use (default: all cores).")
]
QuietOpt = Annotated[bool, typer.Option("--quiet", help="No progress bars.")]
ExecutorOpt = Annotated[
    str, typer.Option("--executor", help="Where tasks run: 'local' (process pool) or 'dask'.")
]
AddressOpt = Annotated[
    str | None,
    typer.Option("--address", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786."),
]
CacheOpt = Annotated[
    Path | None,
    typer.Option("--cache", help="SQLite calibration cache shared between runs "
                 "(reused when seed, system, problems, planner and calibration are unchanged)."),
]
PlannerOpt = Annotated[
    str | None,
    typer.Option("--planner", help=f"The planner: {PLANNER_NAMES}; its options come from the "
                 "config's planners list or planner section, else defaults (default: the "
                 "config's planner)."),
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="Continue the run stored in --out (same config).")
]
ForceOpt = Annotated[
    bool, typer.Option("--force", help="Write into an --out that holds files which are not a "
                       "run's (files bearing the run's names are replaced).")
]
AlphaOpt = Annotated[float, typer.Option("--alpha", help="Failure level in (0, 1).")]
JsonOpt = Annotated[Path | None, typer.Option("--json", help="Write the report.")]


def write_json_report(path: Path | None, report) -> None:
    """Write ``report.to_dict()`` to ``path`` (``--json``; nothing when it is None)."""
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(report.to_dict(), indent=1))
