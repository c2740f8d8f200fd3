"""Cost of ``[solver] method = "reference"`` per step, against floor kernels of the same run.

The replica of the published solver (``docs/reports/rolling-artefact.md``) at S = 5, A = 5, k = 2π,
tolerance 1e-6, dt = μΔL⁴/K_B, after its start-up (steps 200 … 200 + STEPS), and our own
solver on the same steps; the floors, timed in the same process: one residual evaluation
(mobility build plus matrix-vector product, the cost of one Broyden iteration's function
call) and one LU factorisation of a (6N, 6N) matrix (what the replica adds every step).

Usage: ``PYTHONPATH=src python benchmarks/reference_solver.py [STEPS] [--json OUT]``; the
JSON goes to ``benchmarks/reference_solver.json`` (rewritten in place) unless ``--json`` says.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from datetime import date
from pathlib import Path

import numpy as np
from scipy.linalg import lapack
from threadpoolctl import threadpool_limits

from flagellum.config import config_from_dict, load_config
from flagellum.problem import build_stepper, initial_state

CONFIG = Path(__file__).resolve().parents[1] / "studies" / "rolling" / \
    "s5_a5_ref_tol1e-6_dt1.6e-7.toml"


def _best(fn, repeats: int = 5, number: int = 50) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def per_step(cfg, warm: int, steps: int) -> tuple[float, float]:
    """(seconds per step, iterations per step) over ``steps`` steps after ``warm``."""
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    dt = cfg.dt
    for k in range(warm):
        state, _ = stepper.advance(state, (k + 1) * dt)
    its = 0
    t0 = time.perf_counter()
    for k in range(warm, warm + steps):
        state, rep = stepper.advance(state, (k + 1) * dt)
        its += rep.iterations
    return (time.perf_counter() - t0) / steps, its / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("steps", type=int, nargs="?", default=300)
    ap.add_argument("--json", type=Path, default=Path(__file__).with_name("reference_solver.json"),
                    help="where the JSON goes (default %(default)s)")
    args = ap.parse_args()
    base = load_config(CONFIG).to_dict()
    with threadpool_limits(limits=1, user_api="blas"):
        ref = config_from_dict(base)
        stepper = build_stepper(ref)
        state = initial_state(ref)
        state, _ = stepper.advance(state, ref.dt)
        x = stepper.prepare(state, ref.dt)
        residual_s = _best(lambda: stepper.residual(x))
        jac = stepper.jacobian_at(x, ref.dt)
        lu_s = _best(lambda: lapack.dgetrf(np.asfortranarray(jac)), number=20)
        ref_s, ref_its = per_step(ref, 200, args.steps)
        ours_cfg = dict(base)
        ours_cfg["solver"] = {k: v for k, v in base["solver"].items() if k != "method"}
        ours_s, ours_its = per_step(config_from_dict(ours_cfg), 200, args.steps)
    out = {
        "date": date.today().isoformat(),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
                   f"load average {os.getloadavg()[0]:.1f} at the end",
        "steps": args.steps,
        "residual_ms": 1e3 * residual_s,
        "lu_ms": 1e3 * lu_s,
        "reference_ms_per_step": 1e3 * ref_s,
        "reference_iterations_per_step": ref_its,
        "reference_per_step_in_residuals": ref_s / residual_s,
        "reference_per_step_in_lu": ref_s / lu_s,
        "ours_ms_per_step": 1e3 * ours_s,
        "ours_iterations_per_step": ours_its,
        "ours_per_step_in_residuals": ours_s / residual_s,
        "steps_per_beat": 2 * np.pi / ref.drive_frequency / ref.dt,
    }
    out["reference_minutes_per_beat"] = out["reference_ms_per_step"] * out["steps_per_beat"] / 6e4
    for k, v in out.items():
        print(f"{k:34s} {v:.4g}" if isinstance(v, float) else f"{k:34s} {v}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
