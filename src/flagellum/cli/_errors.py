"""How every ``flagellum`` command reports a problem: one paragraph, no traceback.

The exit codes every command uses (the README's table):

==========================  ====================================================
``EXIT_OK = 0``             done as asked
``EXIT_BUG = 1``            an unexpected error (a bug; ``FLAGELLUM_DEBUG=1``
                            prints the traceback)
``EXIT_BAD_INPUT = 2``      bad input: a setting, an option, an unreadable file
``EXIT_EARLY_STOP = 3``     a run that ended early for a physical reason (wall
                            contact, no convergence); what was computed is kept
``EXIT_CANNOT_WRITE = 4``   the output cannot be written (it exists and
                            ``--force`` was not given, or the folder is missing
                            or not writable, or the disk is full)
``EXIT_INTERRUPTED = 130``  interrupted (Ctrl-C, SIGTERM); one line says what
                            was kept
==========================  ====================================================
"""

from __future__ import annotations

from typing import NoReturn

import typer

EXIT_OK = 0
EXIT_BUG = 1
EXIT_BAD_INPUT = 2
EXIT_EARLY_STOP = 3
EXIT_CANNOT_WRITE = 4
EXIT_INTERRUPTED = 130

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BUG",
    "EXIT_CANNOT_WRITE",
    "EXIT_EARLY_STOP",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "fail",
]


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    """Print ``error: message`` (one paragraph) on stderr and exit with ``code``.

    Parameters
    ----------
    message : str
        What went wrong and what is allowed; whitespace is collapsed to one line.
    code : int
        Exit status, one of the ``EXIT_*`` constants of this module.
    """
    typer.echo(f"error: {' '.join(str(message).split())}", err=True)
    raise typer.Exit(code)
