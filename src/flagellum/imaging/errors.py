"""Exceptions raised by :mod:`flagellum.imaging`."""

from __future__ import annotations


class ImagingError(ValueError):
    """A video, image or setting that the imaging pipeline cannot use.

    The message is one self-contained paragraph meant for the user: what is wrong,
    with which file, and what to do about it. The command line prints it without a
    traceback.
    """


class VideoReadError(ImagingError):
    """A file that cannot be read as a video (missing, empty, corrupt, unsupported)."""


class NoCellError(ImagingError):
    """No flagellum could be found in any frame of a video."""


class ImagingWarning(UserWarning):
    """Something questionable about an input that was nevertheless used (e.g. conflicting
    frame rates in the metadata and on the command line)."""
