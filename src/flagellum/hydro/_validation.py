"""Input checks shared by the hydrodynamics models (private).

Every public entry point of :mod:`flagellum.hydro` funnels its arguments through these
helpers, so the error messages name the argument and what is allowed.
"""

from __future__ import annotations

import math

import numba
import numpy as np

TENSORS = ("swan-brady", "authors")
MODELS = ("rpy", "rft")


def positive_scalar(value: object, name: str, unit: str) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` unless it is finite and > 0.

    Parameters
    ----------
    value : object
        Candidate scalar.
    name : str
        Argument name, used in the message.
    unit : str
        Physical dimension, used in the message.

    Returns
    -------
    float
        The value.
    """
    message = f"{name} must be a positive finite real number ({unit}); got {value!r}"
    if isinstance(value, bool | str | bytes) or np.ndim(value) != 0:
        raise ValueError(message)
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(message) from exc
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(message)
    return x


def tensors_choice(tensors: object) -> bool:
    """Check ``tensors`` and return ``True`` for ``"authors"``.

    Parameters
    ----------
    tensors : object
        ``"swan-brady"`` or ``"authors"``.

    Returns
    -------
    bool
        Whether the authors' variant is requested.
    """
    if not isinstance(tensors, str) or tensors not in TENSORS:
        raise ValueError(f"tensors must be one of {TENSORS!r}; got {tensors!r}")
    return tensors == "authors"


def model_choice(model: object) -> str:
    """Check ``model`` (``"rpy"`` or ``"rft"``) and return it."""
    if not isinstance(model, str) or model not in MODELS:
        raise ValueError(f"model must be one of {MODELS!r}; got {model!r}")
    return model


def wall_flag(wall: object) -> bool:
    """Check that ``wall`` is a bool (or numpy bool) and return it."""
    if not isinstance(wall, bool | np.bool_):
        raise ValueError(f"wall must be a bool (True: no-slip wall at z = 0); got {wall!r}")
    return bool(wall)


@numba.njit(cache=True)
def _scan(points: np.ndarray) -> tuple[int, int]:
    """Index of the first row with a non-finite entry (-1 if none) and of the lowest z."""
    bad = -1
    lowest = 0
    for i in range(points.shape[0]):
        for k in range(3):
            if not np.isfinite(points[i, k]):
                if bad < 0:
                    bad = i
        if points[i, 2] < points[lowest, 2]:
            lowest = i
    return bad, lowest


def point_array(points: object, name: str) -> tuple[np.ndarray, int]:
    """Return ``points`` as a C-contiguous float64 (N, 3) array and the index of its lowest row.

    Parameters
    ----------
    points : array_like
        Candidate (N, 3) array, N >= 1, all entries finite.
    name : str
        Argument name, used in the message.

    Returns
    -------
    array : numpy.ndarray, shape (N, 3)
        The points (no copy when already float64 and C-contiguous).
    lowest : int
        Row with the smallest z.
    """
    try:
        arr = np.ascontiguousarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real array of shape (N, 3); got {points!r}") from exc
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (N, 3) with N >= 1; got shape {arr.shape}")
    bad, lowest = _scan(arr)
    if bad >= 0:
        raise ValueError(
            f"{name} must be finite; row {bad} is {arr[bad].tolist()} (NaN or infinity)"
        )
    return arr, int(lowest)


def check_above_wall(positions: np.ndarray, lowest: int, radius: float) -> None:
    """Raise ``ValueError`` unless every sphere centre lies at ``z >= radius``.

    Parameters
    ----------
    positions : numpy.ndarray, shape (N, 3)
        Sphere centres (length); the wall is the plane ``z = 0``.
    lowest : int
        Index of the lowest centre.
    radius : float
        Sphere radius a (length).
    """
    z = float(positions[lowest, 2])
    if not z >= radius:
        raise ValueError(
            "positions: with wall=True every sphere must lie above the wall, centre height "
            f"z >= radius = {radius!r}; sphere {lowest} (0-based) is the lowest, at "
            f"z = {z!r} ({z / radius:.6g} radii)"
        )
