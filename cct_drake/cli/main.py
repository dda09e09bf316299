"""The ``cct-drake`` command group: its global options (``--version``, ``--plugin``), its
commands in the order ``--help`` lists them, and the console-script entry point."""

from __future__ import annotations

import logging
import sys
from typing import Annotated

import typer

import cct_drake
from cct_drake.cli.calibrate import calibrate
from cct_drake.cli.compare import compare
from cct_drake.cli.configs import configs
from cct_drake.cli.errors import HELP_OPTIONS, OneLineErrors, PlainUsage, catch_sigterm
from cct_drake.cli.experiment import experiment
from cct_drake.cli.recorded import certify, export_plans
from cct_drake.cli.reproduce import reproduce
from cct_drake.cli.solve import solve
from cct_drake.cli.train import train_nominal

app = typer.Typer(cls=OneLineErrors, add_completion=False, no_args_is_help=True,
                  pretty_exceptions_enable=False, rich_markup_mode="markdown",
                  context_settings=HELP_OPTIONS)

COMMANDS = {
    "calibrate": calibrate,
    "solve": solve,
    "experiment": experiment,
    "reproduce": reproduce,
    "train-nominal": train_nominal,
    "compare": compare,
    "configs": configs,
    "export-plans": export_plans,
    "certify": certify,
}
"""Every command by its name, in the order ``cct-drake --help`` lists them."""

for _name, _command in COMMANDS.items():
    app.command(_name, cls=PlainUsage)(_command)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cct-drake {cct_drake.__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool | None, typer.Option("--version", callback=_version, is_eager=True,
                                  help="Print the version and exit.")
    ] = None,
    plugin: Annotated[
        list[str] | None, typer.Option("--plugin", metavar="MODULE", help="Import a plug-in "
                                       "that is not installed (a module name or a .py file) "
                                       "before the command; repeatable.")
    ] = None,
):
    """Conformal constraint tightening for motion planning: calibrate, solve, run experiments,
    compare planners."""
    from cct_drake.plugins import PluginError, load_module

    for module in plugin or ():
        try:
            load_module(module)
        except PluginError as err:
            raise typer.BadParameter(str(err), param_hint="'--plugin'") from None


def _show_notices() -> None:
    """Print the package's notices (``logging``, INFO and up) on stderr as they happen.

    The library says what a long step is doing through its loggers ("compiling the RRT for
    dubins ..."); the command line is where they are shown, before the first result.
    """
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    logger = logging.getLogger("cct_drake")
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)


def main() -> None:
    """Console-script entry point."""
    _show_notices()
    catch_sigterm()
    app()
