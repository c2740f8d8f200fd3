"""The ``flagellum`` command line: one Typer app, one module per command group."""

from __future__ import annotations

# Each command module registers its commands on ``app`` when imported.
from flagellum.cli import analyze as _analyze  # noqa: F401
from flagellum.cli import phasemap as _phasemap  # noqa: F401
from flagellum.cli import render as _render  # noqa: F401
from flagellum.cli import simulate as _simulate  # noqa: F401
from flagellum.cli import stability as _stability  # noqa: F401
from flagellum.cli import sweep as _sweep  # noqa: F401
from flagellum.cli import track as _track  # noqa: F401
from flagellum.cli import units as _units  # noqa: F401
from flagellum.cli import validate as _validate  # noqa: F401
from flagellum.cli import wall as _wall  # noqa: F401
from flagellum.cli._app import app


def main() -> None:
    """Entry point of the ``flagellum`` console script."""
    app()
