"""Is the published Jacobian's in-plane/out-of-plane coupling what lifts the beat off its plane?

Runs STEPS steps of a configuration (``method = "reference"``, a beat in the plane z = 0
from the straight rod) three ways and prints the largest out-of-plane position and
quaternion components reached:

* the replica as it is;
* the replica with the blocks of its approximate Jacobian that couple in-plane unknowns
  (r₁ x, y; rotations about z; λ x, y) to out-of-plane residuals (position z; rotations
  about x, y), and the reverse, set to zero: a Jacobian with the mirror symmetry of the
  planar beat, everything else unchanged;
* our own solver at the same tolerance and step.

Usage: ``PYTHONPATH=src python studies/rolling/decoupled_jacobian.py CONFIG.toml STEPS``
"""

from __future__ import annotations

import sys

import numpy as np

from flagellum import simulate
from flagellum.config import config_from_dict, load_config
from flagellum.solver import reference


def mirror_blocks(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks (6N,) of the out-of-plane residual rows and unknown columns."""
    rows = np.zeros(6 * n, dtype=bool)
    rows[2:3 * n:3] = True
    rows[3 * n::3] = True
    rows[3 * n + 1::3] = True
    cols = np.zeros(6 * n, dtype=bool)
    cols[2] = True
    cols[3:3 + 3 * n:3] = True
    cols[4:3 + 3 * n:3] = True
    cols[3 + 3 * n + 2::3] = True
    return rows, cols


def out_of_plane(ds) -> tuple[float, float]:
    return (float(np.abs(ds.position.values[..., 2]).max()),
            float(np.abs(ds.quaternion.values[..., 1:3]).max()))


def main() -> None:
    cfg = load_config(sys.argv[1])
    d = cfg.to_dict()
    d["time"]["steps"] = int(sys.argv[2])
    d["output"] = {"every": max(1, int(sys.argv[2]) // 20)}
    d["solver"]["method"] = "reference"
    as_published = out_of_plane(simulate(config_from_dict(d)))
    n = cfg.filament.segments
    rows, cols = mirror_blocks(n)
    original = reference.reference_jacobian

    def decoupled(*args, **kwargs):
        jac = original(*args, **kwargs)
        print_once.append(float(np.abs(jac[np.ix_(rows, ~cols)]).max()))
        jac[np.ix_(rows, ~cols)] = 0.0
        jac[np.ix_(~rows, cols)] = 0.0
        return jac

    print_once: list[float] = []
    reference.reference_jacobian = decoupled
    try:
        symmetric = out_of_plane(simulate(config_from_dict(d)))
    finally:
        reference.reference_jacobian = original
    d["solver"]["method"] = "flagellum"
    ours = out_of_plane(simulate(config_from_dict(d)))
    print(f"{sys.argv[2]} steps; largest coupling entry removed: {max(print_once):.3e}")
    print("                         max |z|     max |q_x|, |q_y|")
    for name, (z, q) in (("published Jacobian", as_published),
                         ("mirror-symmetric J0", symmetric), ("our solver", ours)):
        print(f"  {name:22s} {z:.3e}   {q:.3e}")


if __name__ == "__main__":
    main()
