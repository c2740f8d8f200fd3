"""The ``flagellum`` command line: one Typer app, one module per command group."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="flagellum",
    help="Elastohydrodynamics of beating flagella: simulate, analyse, track.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        from flagellum import __version__

        typer.echo(f"flagellum {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """Elastohydrodynamics of beating flagella: simulate, analyse, track."""


# Each command module registers its commands on ``app`` when imported.
from flagellum.cli import analyze as _analyze  # noqa: E402,F401
from flagellum.cli import phasemap as _phasemap  # noqa: E402,F401
from flagellum.cli import simulate as _simulate  # noqa: E402,F401
from flagellum.cli import stability as _stability  # noqa: E402,F401
from flagellum.cli import sweep as _sweep  # noqa: E402,F401
from flagellum.cli import track as _track  # noqa: E402,F401
from flagellum.cli import units as _units  # noqa: E402,F401
from flagellum.cli import validate as _validate  # noqa: E402,F401
from flagellum.cli import wall as _wall  # noqa: E402,F401


def main() -> None:
    """Entry point of the ``flagellum`` console script."""
    app()
