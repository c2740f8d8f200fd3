"""How far rounding alone moves the published solver's trajectory at its tolerance.

Runs the replica (``method = "reference"``) on the start of an oracle file twice: once as
it is, once with the Broyden correction sums ``Σ c_i (d_i · f)`` evaluated in another
order (a matrix product instead of the published sequential loop), which changes only
rounding. Prints, per step, the iteration counts (both runs and the file) and the largest
position difference between the two runs and between each run and the file.

Usage: ``PYTHONPATH=src python studies/rolling/rounding_sensitivity.py [FILE] [STEPS]``
(FILE defaults to the long S = 5 oracle at dt = 1.6e-7; STEPS to 40).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from flagellum.problem import build_stepper, initial_state
from flagellum.solver import reference

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from test_reference_solver import reference_config  # noqa: E402

SHARED = Path(__file__).resolve().parents[3] / "shared" / "reference"


def _matrix_order(j0inv_f, c, d, f, k):
    return j0inv_f + c[:k].T @ (d[:k] @ f) if k else j0inv_f.copy()


def trajectory(cfg, steps: int, summation=None) -> tuple[np.ndarray, np.ndarray]:
    """Positions (steps, N, 3) and iteration counts (steps,) of the replica."""
    original = reference._apply_inverse
    if summation is not None:
        reference._apply_inverse = summation
    try:
        stepper = build_stepper(cfg)
        state = initial_state(cfg)
        pos, its = [], []
        dt = cfg.dt
        for k in range(steps):
            state, rep = stepper.advance(state, (k + 1) * dt)
            pos.append(state.positions.copy())
            its.append(rep.iterations)
    finally:
        reference._apply_inverse = original
    return np.array(pos), np.array(its)


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "long_free_rpy_S5_A5_k2pi_dt1.6e-7"
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    ref = np.load(SHARED / f"{name}.npz")
    cfg = reference_config(ref, steps=steps)
    a, ia = trajectory(cfg, steps)
    b, ib = trajectory(cfg, steps, _matrix_order)
    print("step  its(a) its(b) its(file)  |a-b|      |a-file|   |b-file|")
    for k in range(steps):
        print(f"{k + 1:4d}  {ia[k]:5d} {ib[k]:6d} {ref['iterations'][k]:8d}   "
              f"{np.abs(a[k] - b[k]).max():.2e}   {np.abs(a[k] - ref['position'][k]).max():.2e}"
              f"   {np.abs(b[k] - ref['position'][k]).max():.2e}")


if __name__ == "__main__":
    main()
