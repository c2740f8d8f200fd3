"""Whole files written so that a reader (or a SIGKILL) never meets half of one.

Every file of the store is written under a hidden temporary name in its final folder,
flushed to disk, and renamed onto its name (``os.replace``, atomic on POSIX file
systems): at any instant the name holds either the previous complete file or the new
complete file. Nothing is ever modified in place, which is what makes HDF5 safe to use
under SIGKILL (an HDF5 file killed in the middle of a metadata update may be unreadable).
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path


def temporary_name(path: str | os.PathLike[str], *, keep_ending: bool = False) -> Path:
    """The hidden name ``path`` is written under before it is renamed (same folder).

    ``DIR/.NAME.PID.tmp``: hidden, never matched by ``*.nc`` (nor by the chunk pattern
    ``frames-*.nc``), never shared by two processes. With ``keep_ending``,
    ``DIR/.partial-PID-NAME``, which keeps the ending of ``path`` (``.ome.tif``,
    ``.mp4``...) for writers that choose the format from the name (the commands'
    outputs).
    """
    path = Path(path)
    if keep_ending:
        return path.with_name(f"{PARTIAL_PREFIX}{os.getpid()}-{path.name}")
    return path.with_name(f".{path.name}.{os.getpid()}{TEMPORARY_SUFFIX}")


#: the ending of a temporary name (:func:`temporary_name`)
TEMPORARY_SUFFIX = ".tmp"
#: the beginning of a temporary name that keeps its file's ending
PARTIAL_PREFIX = ".partial-"


@contextlib.contextmanager
def replaced_atomically(path: str | os.PathLike[str], *, sync: bool = True,
                        keep_ending: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write; rename it onto ``path`` when the block succeeds.

    The one way this package writes a file (the store's files, a sweep's records and
    tables, every command's outputs): at any instant ``path`` holds either the previous
    complete file or the new complete one.

    Parameters
    ----------
    path : path-like
        The final file (or folder: a folder written at the temporary path replaces a
        folder at ``path``).
    sync : bool
        Flush the file's data (``fsync``) before the rename and the folder's entry after
        it, so that the new file also survives a power cut (a SIGKILL needs neither).
    keep_ending : bool
        Write under a temporary name that keeps the ending of ``path``
        (:func:`temporary_name`).

    Notes
    -----
    On any exception (an interrupt included) the temporary file or folder is removed and
    ``path`` is left as it was. A block that writes nothing at the temporary path leaves
    ``path`` as it was.
    """
    path = Path(path)
    tmp = temporary_name(path, keep_ending=keep_ending)
    try:
        yield tmp
        if not tmp.exists():  # the writer wrote nothing: nothing to put in place
            return
        if sync and tmp.is_file():
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
        if tmp.is_dir() and path.is_dir():
            shutil.rmtree(path)
        os.replace(tmp, path)
    except BaseException:
        remove_temporary(tmp)
        raise
    if sync:
        sync_folder(path.parent)


def write_text_atomically(path: str | os.PathLike[str], text: str, *, sync: bool = True) -> None:
    """Write ``text`` (UTF-8) to ``path`` through :func:`replaced_atomically`."""
    with replaced_atomically(path, sync=sync) as tmp:
        tmp.write_text(text, encoding="utf-8")


def remove_temporary(tmp: Path) -> None:
    """Remove a temporary file or folder, if it is there."""
    with contextlib.suppress(OSError):
        if tmp.is_dir():
            shutil.rmtree(tmp)
        elif tmp.exists():
            tmp.unlink()


def sync_folder(folder: str | os.PathLike[str]) -> None:
    """Flush a folder's entries (renames, new files) to disk; a no-op where unsupported."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
