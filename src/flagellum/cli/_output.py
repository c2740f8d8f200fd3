"""Outputs of the ``flagellum`` commands: never replaced unasked, never half-written.

Every command that writes follows the same three steps, which this module gives:

1. :func:`check_output` before any work: the output does not exist (or ``--force``
   was given), its folder exists and a file can be created there. Otherwise one
   line on stderr and exit status :data:`~flagellum.cli._errors.EXIT_CANNOT_WRITE`.
2. :func:`flagellum.store.atomic.replaced_atomically` around the writing (the one
   atomic writer of the package): the writer writes a hidden partial file next to the
   output (``.partial-PID-NAME``, which keeps the output's ending, so writers that
   choose the format from it still work), which is renamed onto the final name only
   once it is complete; on an error or an interrupt the partial file is removed. The
   final name therefore never holds a partial file.
3. :func:`write_failed` / :func:`interrupted` for what can still go wrong (a full
   disk, Ctrl-C): one line naming the path and the reason, and the agreed exit code.

>>> from flagellum.cli._output import check_output
>>> from flagellum.store.atomic import replaced_atomically
>>> out = check_output(Path("beat.mp4"), force=False)      # doctest: +SKIP
>>> with replaced_atomically(out, sync=False, keep_ending=True) as p:  # doctest: +SKIP
...     write_the_video(p)
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import NoReturn

from flagellum.cli._errors import EXIT_CANNOT_WRITE, EXIT_INTERRUPTED, fail

__all__ = [
    "check_output",
    "check_outputs",
    "interrupted",
    "reason",
    "terminate_as_interrupt",
    "write_failed",
]


def reason(exc: BaseException) -> str:
    """The short reason of an OS error (``Permission denied``), else its message."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return str(exc) or type(exc).__name__


def write_failed(path: Path, exc: BaseException | str) -> NoReturn:
    """Report that ``path`` could not be written and exit with ``EXIT_CANNOT_WRITE``."""
    why = exc if isinstance(exc, str) else reason(exc)
    fail(f"cannot write {path}: {why}", code=EXIT_CANNOT_WRITE)


def interrupted(kept: str, how: str | None = None) -> NoReturn:
    """Report an interrupt (one line saying what was kept) and exit with 130.

    Parameters
    ----------
    kept : str
        What survives, e.g. ``"nothing was written to beat.mp4"`` or ``"every saved
        step is in run.nc; continue with --resume"``.
    how : str, optional
        What interrupted, e.g. ``"interrupted by SIGTERM"`` (default ``"interrupted"``).
    """
    fail(f"{how or 'interrupted'}; {kept}", code=EXIT_INTERRUPTED)


def _probe_folder(folder: Path) -> None:
    """Create and remove a file in ``folder``; raises OSError where that is impossible."""
    fd, name = tempfile.mkstemp(prefix=".flagellum-probe-", dir=folder)
    os.close(fd)
    os.unlink(name)


def check_output(path: Path, *, force: bool, hint: str | None = None,
                 folder: bool = False) -> Path:
    """Check, before any work, that ``path`` may be written; exit with status 4 if not.

    Parameters
    ----------
    path : Path
        The output (a file; with ``folder=True`` a folder that may not exist yet and
        whose parent must then exist).
    force : bool
        Whether an existing output may be replaced (``--force``).
    hint : str, optional
        Added to the message when the output exists (e.g. ``"or continue it with
        --resume"``).
    folder : bool
        The output is a folder of files (``flagellum plot``): it may exist; it is
        created if missing.

    Returns
    -------
    Path
        ``path``, unchanged.
    """
    path = Path(path)
    if folder:
        if path.exists() and not path.is_dir():
            write_failed(path, "it exists and is not a folder")
        target = path if path.is_dir() else path.parent
    else:
        if path.is_dir():
            write_failed(path, "it is a folder; give a file name")
        if path.exists() and not force:
            extra = f" {hint}" if hint else ""
            write_failed(path, f"it already exists; pass --force to replace it{extra}")
        target = path.parent
    target = target if str(target) else Path(".")
    if not target.is_dir():
        write_failed(path, f"the folder {target} does not exist")
    try:
        _probe_folder(target)
    except OSError as exc:
        write_failed(path, f"cannot create files in {target} ({reason(exc)})")
    return path


def check_outputs(paths: Iterable[Path], *, force: bool) -> None:
    """:func:`check_output` for files that one command writes together (a figure set).

    Exits with status 4 naming every existing file (when not ``force``) before any is
    written, so that a command never replaces some files of a set and then stops.
    """
    paths = [Path(p) for p in paths]
    existing = [p for p in paths if p.exists()]
    if existing and not force:
        names = ", ".join(str(p) for p in existing[:4]) + (", ..." if len(existing) > 4 else "")
        fail(f"cannot write {names}: already there; pass --force to replace "
             f"{'it' if len(existing) == 1 else 'them'}", code=EXIT_CANNOT_WRITE)
    for p in paths:
        check_output(p, force=True)


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Turn SIGTERM into :class:`KeyboardInterrupt` inside the block (main thread only),
    so that a killed command removes its partial file and says so, as after Ctrl-C."""
    import signal

    def _raise(signum, frame):  # noqa: ARG001
        raise KeyboardInterrupt(signal.Signals(signum).name)

    try:
        previous = signal.signal(signal.SIGTERM, _raise)
    except ValueError:  # not in the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


