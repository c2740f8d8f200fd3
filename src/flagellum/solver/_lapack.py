"""LAPACK's ``dgetrs`` and ``sgetrs`` callable from compiled (numba) code, with numba's
cache still working.

The addresses of scipy's ``dgetrs`` and ``sgetrs`` (``scipy.linalg.cython_lapack``, the
library ``scipy.linalg.lapack`` wraps) are registered with LLVM under fixed symbol names,
and the compiled code refers to the names, not to the addresses, so it can be cached
across processes. Calling the same routines as :func:`scipy.linalg.lapack.dgetrs` makes
the compiled Broyden iteration bitwise identical to the Python one.
"""

from __future__ import annotations

import ctypes

import numba
import numpy as np
from llvmlite import binding
from numba import types
from scipy.linalg import cython_lapack

__all__ = ["getrs", "getrs_single"]

_SYMBOL = "flagellum_scipy_dgetrs"
_SYMBOL_SINGLE = "flagellum_scipy_sgetrs"


def _address(name: str) -> int:
    capsule = cython_lapack.__pyx_capi__[name]
    get_name = ctypes.pythonapi.PyCapsule_GetName
    get_name.restype = ctypes.c_char_p
    get_name.argtypes = [ctypes.py_object]
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype = ctypes.c_void_p
    get_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
    return get_pointer(capsule, get_name(capsule))


binding.add_symbol(_SYMBOL, _address("dgetrs"))
binding.add_symbol(_SYMBOL_SINGLE, _address("sgetrs"))

_int_p = types.CPointer(types.int32)
_dgetrs = types.ExternalFunction(
    _SYMBOL,
    types.void(types.CPointer(types.uint8), _int_p, _int_p, types.CPointer(types.float64),
               _int_p, _int_p, types.CPointer(types.float64), _int_p, _int_p),
)
_sgetrs = types.ExternalFunction(
    _SYMBOL_SINGLE,
    types.void(types.CPointer(types.uint8), _int_p, _int_p, types.CPointer(types.float32),
               _int_p, _int_p, types.CPointer(types.float32), _int_p, _int_p),
)


@numba.njit(cache=True, inline="always")
def _getrs_arguments(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``getrs``'s by-reference scalars: ``trans = "N"`` and ``(n = lda = ldb, nrhs = 1,
    info = 0)``."""
    trans = np.empty(1, dtype=np.uint8)
    trans[0] = 78  # "N"
    ints = np.empty(3, dtype=np.int32)
    ints[0] = n
    ints[1] = 1
    ints[2] = 0
    return trans, ints


@numba.njit(cache=True)
def getrs(lu: np.ndarray, pivots: np.ndarray, b: np.ndarray) -> int:
    """Solve ``J x = b`` in place from ``getrf``'s factors (LAPACK ``dgetrs``, one RHS).

    Parameters
    ----------
    lu : ndarray, shape (n, n), float64, Fortran order
        LU factors of ``J``.
    pivots : ndarray, shape (n,), int32
        ``getrf``'s row interchanges, **1-based** (LAPACK's own convention; scipy's
        wrappers return them 0-based).
    b : ndarray, shape (n,), float64, contiguous
        Right-hand side, overwritten with ``x``.

    Returns
    -------
    int
        LAPACK's ``info`` (0 on success).
    """
    trans, ints = _getrs_arguments(b.shape[0])
    _dgetrs(trans.ctypes, ints[0:1].ctypes, ints[1:2].ctypes, lu.ctypes, ints[0:1].ctypes,
            pivots.ctypes, b.ctypes, ints[0:1].ctypes, ints[2:3].ctypes)
    return ints[2]


@numba.njit(cache=True)
def getrs_single(lu: np.ndarray, pivots: np.ndarray, b: np.ndarray) -> int:
    """:func:`getrs` from single-precision factors (LAPACK ``sgetrf``'s ``lu``, float32,
    Fortran order, and its 1-based ``pivots``), by ``sgetrs``: the float64 right-hand side
    ``b`` is rounded to float32, solved, and written back (float64) in place. Returns
    LAPACK's ``info``."""
    n = b.shape[0]
    x = np.empty(n, dtype=np.float32)
    for i in range(n):
        x[i] = b[i]
    trans, ints = _getrs_arguments(n)
    _sgetrs(trans.ctypes, ints[0:1].ctypes, ints[1:2].ctypes, lu.ctypes, ints[0:1].ctypes,
            pivots.ctypes, x.ctypes, ints[0:1].ctypes, ints[2:3].ctypes)
    for i in range(n):
        b[i] = x[i]
    return ints[2]
