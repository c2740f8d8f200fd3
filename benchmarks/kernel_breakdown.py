"""What one Broyden iteration is made of, each part timed alone in one process.

``python benchmarks/kernel_breakdown.py [--segments 50] [--output PATH]``

At N segments (the floor kernel's straight filament, ΔL = 1/N, a = ΔL/2, lifted to
z = 1.5 L for the wall), the minimum over samples of many compiled calls of:

* the floor kernel (:func:`flagellum.bench.floor_kernel`: free assembly + one product);
* the free-space RPY assembly alone, and the assembly above a wall (issue 11's
  criterion: the wall kernel within 2× the free one);
* the dense (6N, 6N) product alone;
* the application of the inverse Jacobian: LAPACK ``dgetrs`` with stored LU factors,
  alone and with 8 and 40 Broyden corrections, and ``sgetrs`` with single-precision
  factors alone.

Every time is printed in µs and as a multiple of the floor, and written as JSON to
``--output`` (default ``benchmarks/kernel_breakdown.json``, rewritten in place; ``-``: none).
"""

from __future__ import annotations

import argparse
import json
import platform
from datetime import UTC, datetime
from pathlib import Path

import numba
import numpy as np
import scipy.linalg

from flagellum.bench import best_time_us, floor_kernel
from flagellum.hydro.rpy import fill_free_space, fill_wall_space
from flagellum.solver.jacobian import apply_inverse


@numba.njit(cache=True)
def _assemble(positions, a, wall, authors, matrix, repeats):
    for _ in range(repeats):
        if wall:
            fill_wall_space(positions, a, 1.0, authors, matrix)
        else:
            fill_free_space(positions, a, 1.0, authors, matrix)


@numba.njit(cache=True)
def _product(matrix, v, out, repeats):
    for _ in range(repeats):
        out[:] = np.dot(matrix, v)


@numba.njit(cache=True)
def _inverse(lu_single, lu_double, pivots, corr_a, corr_b, count, v, out, repeats):
    for _ in range(repeats):
        apply_inverse(lu_single, lu_double, pivots, corr_a, corr_b, count, v, out)


def _best(run, repeats: int = 300, samples: int = 9) -> float:
    """µs per call: :func:`flagellum.bench.best_time_us` with this script's repeats."""
    return best_time_us(run, repeats, samples)


def breakdown(segments: int) -> dict:
    """The timings (µs) of the module docstring at ``segments`` = N."""
    n = segments
    spacing = 1.0 / n
    a = spacing / 2
    free = np.zeros((n, 3))
    free[:, 0] = spacing * np.arange(n)
    above = free.copy()
    above[:, 2] = 1.5
    matrix = np.empty((6 * n, 6 * n))
    rng = np.random.default_rng(0)
    v = rng.standard_normal(6 * n)
    out = np.empty(6 * n)
    floor = floor_kernel(n)
    times = {"floor": floor}
    for name, pos, wall, authors in (("assembly_free", free, False, False),
                                     ("assembly_wall", above, True, False),
                                     ("assembly_free_authors", free, False, True),
                                     ("assembly_wall_authors", above, True, True)):
        times[name] = _best(lambda k, p=pos, w=wall, au=authors:
                            _assemble(p, a, w, au, matrix, k))
    fill_wall_space(above, a, 1.0, False, matrix)
    times["product"] = _best(lambda k: _product(matrix, v, out, k))
    jac = np.asfortranarray(np.eye(6 * n) + 0.01 * rng.standard_normal((6 * n, 6 * n)))
    lu, piv = scipy.linalg.lu_factor(jac, overwrite_a=False, check_finite=False)
    lu = np.asfortranarray(lu)
    lu_single = np.asfortranarray(scipy.linalg.lapack.sgetrf(jac.astype(np.float32))[0])
    pivots = (piv + 1).astype(np.int32)
    corr_a = rng.standard_normal((100, 6 * n))
    corr_b = rng.standard_normal((100, 6 * n))
    none_single = np.empty((0, 0), dtype=np.float32, order="F")
    none_double = np.empty((0, 0), order="F")
    for count in (0, 8, 40):
        times[f"inverse_{count}_corrections"] = _best(
            lambda k, c=count: _inverse(none_single, lu, pivots, corr_a, corr_b, c, v, out, k))
    # the single-precision factors (what InverseJacobian.factorise keeps when accurate);
    # sgetrf's pivots may differ from dgetrf's, which does not change the cost
    times["inverse_0_corrections_single"] = _best(
        lambda k: _inverse(lu_single, none_double, pivots, corr_a, corr_b, 0, v, out, k))
    return times


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--segments", type=int, default=50, help="N (default 50)")
    p.add_argument("--output", default=str(Path(__file__).with_name("kernel_breakdown.json")),
                   help="write the JSON here ('-': nowhere; default %(default)s)")
    args = p.parse_args(argv)
    times = breakdown(args.segments)
    floor = times["floor"]
    for name, us in times.items():
        print(f"{name:>26} {us:8.1f} us {us / floor:6.2f} x floor")
    print(f"{'wall / free assembly':>26} {times['assembly_wall'] / times['assembly_free']:8.2f}"
          f" (authors {times['assembly_wall_authors'] / times['assembly_free_authors']:.2f})")
    if args.output != "-":
        record = {"segments": args.segments, "us": times,
                  "date": datetime.now(UTC).isoformat(timespec="seconds"),
                  "machine": platform.processor() or platform.machine(),
                  "python": platform.python_version(), "numba": numba.__version__}
        with open(args.output, "w") as fh:
            json.dump(record, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
