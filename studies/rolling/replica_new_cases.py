"""The replica of the published solver on reference runs it has not seen (issue 31).

    python -m studies.rolling.replica_new_cases REF.npz [REF.npz ...] [--json OUT.json]

Each ``REF.npz`` is a run of the authors' own solver made with
``shared/reference/octave/run_rec.m`` and converted by ``ref_to_npz.py`` (near-wall RPY runs
at h = 0.12, 0.15, 0.2 L, a run driven along two material axes). The replica
(``[solver] method = "reference"``) runs the same configuration, and for each file this
prints the share of steps with the file's Broyden iteration count, the first step where the
count differs, and the largest position and quaternion differences over the run (the
expectation of the issue: the same counts on at least 90 % of the first 30 steps, positions
within 1e-7).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from flagellum import SimulationConfig, simulate


def reference_config(ref) -> SimulationConfig:
    """The replica's configuration of an oracle file (as the tests' ``oracle_config``)."""
    wall = float(ref["wall_height"])
    return SimulationConfig(
        filament={"segments": int(ref["segments"]), "radius": float(ref["radius"]),
                  "spacing": float(ref["spacing"]),
                  "bending_stiffness": float(ref["bending_stiffness"]),
                  "twist_stiffness": float(ref["twist_stiffness"])},
        fluid={"viscosity": float(ref["viscosity"]), "model": str(ref["model"]),
               "tensors": "authors", **({"wall_height": wall} if wall > 0 else {})},
        driving={"S": ref["S"].tolist(), "A": ref["A"].tolist(), "k": ref["k"].tolist()},
        time={"dt": float(ref["dt"]), "steps": int(ref["steps"]), "order": 2,
              "driving_time": "start"},
        initial={"perturbation": 0.0},
        solver={"tolerance": float(ref["tolerance"]), "method": "reference"},
    )


def compare(path: Path) -> dict:
    """The replica against one reference file."""
    ref = np.load(path)
    ds = simulate(reference_config(ref))
    steps = ds.sizes["time"] - 1
    ours, theirs = ds.iterations.values[1:], ref["iterations"][:steps]
    differ = np.flatnonzero(ours != theirs)
    dp = np.abs(ds.position.values[1:] - ref["position"][:steps]).max(axis=(1, 2))
    dq = np.abs(ds.quaternion.values[1:] - ref["quaternion"][:steps]).max(axis=(1, 2))
    return {"file": path.name, "steps": int(steps),
            "same_counts": float(np.mean(ours == theirs)),
            "first_different_step": int(differ[0]) + 1 if differ.size else None,
            "max_position_difference": float(dp.max()),
            "max_quaternion_difference": float(dq.max()),
            "position_difference_at_end": float(dp[-1]),
            "replica_iterations": ours.tolist(), "file_iterations": theirs.tolist()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    rows = [compare(p) for p in args.files]
    for r in rows:
        print(f"{r['file']}: same counts on {r['same_counts']:.0%} of {r['steps']} steps "
              f"(first difference at step {r['first_different_step']}), max |dr| "
              f"{r['max_position_difference']:.2g}, max |dq| {r['max_quaternion_difference']:.2g}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
