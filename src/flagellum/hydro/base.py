"""The hydrodynamics interface used by the time stepper (the built-in models, RPY and RFT,
are in :mod:`flagellum.hydro.models`).

The solver needs the velocities ``M (F, T)`` every Broyden iteration and the matrix ``M``
itself only for its approximate Jacobian. As numpy's functions do, ``mobility`` returns a
new (6N, 6N) array, or fills the caller's own ``out`` (in place, no allocation) and returns
it. A model may also provide ``apply(positions, tangents, force_torque, out)``, the
velocities without forming the matrix; the step residual uses it where it exists
(:class:`~flagellum.hydro.models.RPY` does: :func:`flagellum.hydro.rpy_apply.apply_free_space`
in free space), else the matrix and one product.
"""

from __future__ import annotations

import inspect
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Hydrodynamics", "MobilityModel", "mobility_is_symmetric", "mobility_takes_out"]


@runtime_checkable
class Hydrodynamics(Protocol):
    """Anything that maps a filament configuration to its grand mobility matrix."""

    def mobility(self, positions: np.ndarray, tangents: np.ndarray,
                 out: np.ndarray | None = None) -> np.ndarray:
        """Mobility of the segments.

        Parameters
        ----------
        positions : numpy.ndarray, shape (N, 3)
            Segment centres (length).
        tangents : numpy.ndarray, shape (N, 3)
            Segment tangents d1 (unit vectors).
        out : numpy.ndarray, shape (6N, 6N), optional
            Where to write the result (float64, C-contiguous); a new array when omitted.

        Returns
        -------
        numpy.ndarray, shape (6N, 6N)
            Particle-major mobility (rows ``v, ω`` per segment, columns ``F, T``): ``out``
            when given, else a new array.
        """
        ...


def mobility_is_symmetric(model) -> bool:
    """Whether ``model`` declares its mobility matrix symmetric to the last bit (its
    ``symmetric`` attribute; False when it has none): then the C-ordered matrix read in
    Fortran order is the matrix itself, and the solver skips a transposing copy."""
    return bool(getattr(model, "symmetric", False))


def mobility_takes_out(model) -> bool:
    """Whether ``model.mobility`` has an ``out`` parameter (fills a caller's buffer)."""
    try:
        return "out" in inspect.signature(model.mobility).parameters
    except (TypeError, ValueError):
        return False


def mobility_buffer(out: np.ndarray | None, n: int) -> np.ndarray:
    """``out`` checked to be a (6N, 6N) C-contiguous float64 array, or a new one."""
    if out is None:
        return np.empty((6 * n, 6 * n))
    if not (isinstance(out, np.ndarray) and out.shape == (6 * n, 6 * n)
            and out.dtype == np.float64 and out.flags.c_contiguous and out.flags.writeable):
        raise ValueError(
            f"out must be a writeable C-contiguous float64 array of shape ({6 * n}, {6 * n}) "
            f"(6 per segment); got {getattr(out, 'dtype', type(out).__name__)} of shape "
            f"{getattr(out, 'shape', None)}"
        )
    return out


class MobilityModel:
    """The ``velocities`` convenience method shared by the models."""

    #: the mobility matrix is symmetric bit for bit (:func:`mobility_is_symmetric`)
    symmetric: bool = False

    def mobility(self, positions: np.ndarray, tangents: np.ndarray,
                 out: np.ndarray | None = None) -> np.ndarray:
        raise NotImplementedError

    def velocities(
        self, positions: np.ndarray, tangents: np.ndarray, force_torque: np.ndarray
    ) -> np.ndarray:
        """Segment velocities for given forces and torques.

        Parameters
        ----------
        positions : array_like, shape (N, 3)
            Segment centres (length).
        tangents : array_like, shape (N, 3)
            Segment tangents d1.
        force_torque : array_like, shape (6N,)
            Particle-major ``(F_1, T_1, F_2, T_2, ...)`` (force, force · length).

        Returns
        -------
        numpy.ndarray, shape (6N,)
            Particle-major ``(v_1, ω_1, v_2, ω_2, ...)`` (length/time, 1/time); a new array.
        """
        m = self.mobility(positions, tangents)
        ft = np.asarray(force_torque, dtype=np.float64)
        if ft.shape != (m.shape[0],):
            raise ValueError(
                f"force_torque must have shape ({m.shape[0]},) (6 per segment, particle-major); "
                f"got {ft.shape}"
            )
        if not np.isfinite(ft).all():
            raise ValueError("force_torque must be finite")
        return m @ ft
