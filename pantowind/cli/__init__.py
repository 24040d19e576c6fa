"""The ``pantowind`` command: a thin click layer over the library.

Each command group lives in its own module (``catenary``, ``wind``, ``simulate``, ``campaign``,
``report``, ``validate``); they parse options, call library functions and print. User mistakes
(:class:`pantowind.errors.ConfigError`) print one message per problem and exit with status 2,
without a traceback.
"""

from __future__ import annotations

import sys

import click

from .. import __version__
from ..errors import ConfigError, Interrupted, RunStopped, SimulationError


class PantowindGroup(click.Group):
    """A click group that turns pantowind's own errors into clean messages and exit codes:
    2 bad input (:class:`ConfigError`), 1 a failed simulation or a run stopped by its
    surroundings (:class:`RunStopped`: store not writable, Dask scheduler lost), 130 / 143 a
    run stopped by SIGINT / SIGTERM (:class:`pantowind.errors.Interrupted`)."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except ConfigError as exc:
            for problem in exc.problems:
                click.echo(f"error: {problem}", err=True)
            sys.exit(2)
        except SimulationError as exc:
            click.echo(f"simulation failed: {exc}", err=True)
            sys.exit(1)
        except RunStopped as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(exc.exit_code)
        except Interrupted as exc:
            click.echo(f"{exc}", err=True)
            sys.exit(exc.exit_code)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)


@click.group(cls=PantowindGroup)
@click.version_option(__version__, prog_name="pantowind")
def main() -> None:
    """Crosswind assessment of high-speed pantograph-catenary interaction."""


def _register() -> None:
    from . import buffeting, campaign, catenary, report, simulate, validate, wind

    for module in (catenary, wind, simulate, campaign, report, validate, buffeting):
        for command in module.COMMANDS:
            main.add_command(command)


_register()
