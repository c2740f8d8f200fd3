"""The replica against an oracle file of the published solver, step by step.

Prints every 250 steps (and at the end) the fraction of steps so far on which
``method = "reference"`` took the file's number of Broyden iterations and the largest
position difference, then the largest position and quaternion differences over the file.
(``docs/reports/rolling_artefact/long_files_vs_oracle.txt`` holds its output for the long
files, from the same computation.)

Usage: ``PYTHONPATH=src python studies/rolling/oracle_agreement.py NAME [STEPS]``
with NAME an oracle file in ``../shared/reference`` without ``.npz``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from flagellum.problem import build_stepper, initial_state

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from test_reference_solver import reference_config  # noqa: E402

SHARED = Path(__file__).resolve().parents[3] / "shared" / "reference"


def main() -> None:
    name = sys.argv[1]
    ref = np.load(SHARED / f"{name}.npz")
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else int(ref["steps"])
    cfg = reference_config(ref, steps=steps)
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    dt = float(ref["dt"])
    same = np.zeros(steps, dtype=bool)
    dp = np.zeros(steps)
    dq = np.zeros(steps)
    for k in range(steps):
        state, rep = stepper.advance(state, (k + 1) * dt)
        same[k] = rep.iterations == ref["iterations"][k]
        dp[k] = np.abs(state.positions - ref["position"][k]).max()
        dq[k] = np.abs(state.quaternions - ref["quaternion"][k]).max()
        if (k + 1) % 250 == 0:
            print(f"{k + 1} same {same[:k + 1].mean():.3f} dp {dp[k]:.2e}", flush=True)
    print(f"{name} steps {steps} same its {same.mean():.3f} maxdp {dp.max():.2e} "
          f"maxdq {dq.max():.2e}; identical counts up to step "
          f"{int(np.argmin(same)) if not same.all() else steps}")


if __name__ == "__main__":
    main()
