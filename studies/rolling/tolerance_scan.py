"""Does the published solver's out-of-plane motion scale with its tolerance?

Runs the first STEPS steps of a configuration with ``method = "reference"`` at each
tolerance, and our own solver at the same step, and prints the out-of-plane extent they
reach (largest ``|z|``, largest ``|q_x|, |q_y|``, the mean ``q_x`` of the segments — their
common roll about the x axis, the initial filament axis — and ``σ3 / L`` about the best-fit
plane), the mean iterations per step and the cost per step.

Usage::

    PYTHONPATH=src python studies/rolling/tolerance_scan.py CONFIG.toml STEPS \
        [--tolerances 1e-6 1e-8 1e-10] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from flagellum import simulate
from flagellum.analysis.geometry import principal_extents
from flagellum.config import config_from_dict, load_config


def one(d: dict) -> dict:
    t0 = time.perf_counter()
    ds = simulate(config_from_dict(d))
    wall = time.perf_counter() - t0
    pos = ds.position.values
    quat = ds.quaternion.values
    steps = int(ds.step.values[-1])
    return {
        "method": d["solver"].get("method", "flagellum"),
        "tolerance": d["solver"]["tolerance"],
        "steps": steps,
        "max_z": float(np.abs(pos[..., 2]).max()),
        "max_qxy": float(np.abs(quat[..., 1:3]).max()),
        "mean_qx_end": float(quat[-1, :, 1].mean()),
        "sigma3_end": float(principal_extents(pos[-1:])[0, 2]),
        "mean_iterations": float(ds.iterations.values[1:].mean()),
        "seconds_per_step": wall / steps,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", type=Path)
    ap.add_argument("steps", type=int)
    ap.add_argument("--tolerances", type=float, nargs="+", default=[1e-6, 1e-8, 1e-10])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    base = load_config(args.config).to_dict()
    base["time"]["steps"] = args.steps
    base["output"] = {"every": 1}
    rows = []
    for method in ("reference", "flagellum"):
        for tol in args.tolerances:
            d = json.loads(json.dumps(base))
            d["solver"]["method"] = method
            d["solver"]["tolerance"] = tol
            rows.append(one(d))
            r = rows[-1]
            print(f"{method:9s} tol {tol:.0e}: max|z| {r['max_z']:.3e}  max|qx,qy| "
                  f"{r['max_qxy']:.3e}  mean qx {r['mean_qx_end']:+.3e}  sigma3 "
                  f"{r['sigma3_end']:.3e}  its/step {r['mean_iterations']:.2f}  "
                  f"{1e3 * r['seconds_per_step']:.1f} ms/step", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
