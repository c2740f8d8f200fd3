"""Parameter continuation from a 3D beat towards S = 5, A = 5, k = 2π: any hysteresis?

    python benchmarks/continuation.py                          # both paths, both tensors
    python benchmarks/continuation.py --tensors authors --beats 25
    python benchmarks/continuation.py --path "5,18;5,12;5,5"   # a path of (S, A) pairs

The thesis labels S = 5, A = 5, k = 2π rolling-planar (fig. 4.7(b)); from the straight
rod our simulations give a planar beat there, with the out-of-plane perturbation gone
within one beat (docs/thesis-labels.md). A rolling branch that coexists with the planar
one (a subcritical one, reached only from a large perturbation) would explain that. So
this starts a rod at a parameter pair where the beat is three-dimensional and walks the
parameters step by step to (5, 5), each stage starting from the last state of the
previous one (positions and orientations; the multistep history restarts, the driving
phase restarts at t = 0), ``--beats`` beat cycles per stage at the default 60 steps per
beat, and labels the second half of each stage with ``flagellum.analysis.analyze``.

Paths: A: (7, 18) → (7, 14) → (7, 10) → (7, 7) → (7, 5) → (6, 5) → (5, 5) (the
rolling-planar beat of thesis fig. 7.3 down in A, then in S); B: (5, 18) → (5, 15) →
(5, 12) → (5, 10) → (5, 8) → (5, 6) → (5, 5) (down in A at S = 5). Results go to
``docs/thesis_labels/continuation.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "thesis_labels" / "continuation.json"
PATHS = {
    "A": [(7, 18), (7, 14), (7, 10), (7, 7), (7, 5), (6, 5), (5, 5)],
    "B": [(5, 18), (5, 15), (5, 12), (5, 10), (5, 8), (5, 6), (5, 5)],
}
STEPS_PER_BEAT = 60
FRAMES_PER_BEAT = 20


def stage(s: float, a: float, tensors: str, beats: int, start) -> tuple[dict, object]:
    """Run one stage from ``start`` (a RodState, or None for the seeded straight rod)."""
    from flagellum import SimulationConfig
    from flagellum.analysis import analyze
    from flagellum.analysis.io import from_array
    from flagellum.simulation import build_stepper, initial_state
    from flagellum.solver.stepper import RodState

    cfg = SimulationConfig(
        fluid={"model": "rpy", "tensors": tensors},
        driving={"S": [0.0, 0.0, s], "A": [0.0, 0.0, a], "k": [0.0, 0.0, 2 * math.pi]},
        time={"beat_cycles": beats, "steps_per_beat": STEPS_PER_BEAT},
        initial={"perturbation": 1e-3},
        solver={"max_retries": 8},
    )
    stepper = build_stepper(cfg)
    state = (initial_state(cfg) if start is None
             else RodState.at_rest(start.positions, start.quaternions))
    omega = s**4 * cfg.filament.bending_stiffness / (cfg.fluid.viscosity * cfg.length**4)
    period = 2 * math.pi / omega
    dt = period / STEPS_PER_BEAT
    every = STEPS_PER_BEAT // FRAMES_PER_BEAT
    pos, quat, times = [state.positions.copy()], [state.quaternions.copy()], [0.0]
    for i in range(beats * STEPS_PER_BEAT):
        state, _ = stepper.advance(state, (i + 1) * dt)
        if (i + 1) % every == 0:
            pos.append(state.positions.copy())
            quat.append(state.quaternions.copy())
            times.append((i + 1) * dt)
    position = np.array(pos)
    x = position - position.mean(axis=1, keepdims=True)
    extent = np.linalg.svd(x, compute_uv=False)[:, 2] / math.sqrt(position.shape[1]) / cfg.length
    per_beat = [float(np.median(extent[1 + FRAMES_PER_BEAT * j: 1 + FRAMES_PER_BEAT * (j + 1)]))
                for j in range(beats)]
    traj = from_array(position, time=np.array(times), quaternion=np.array(quat),
                      drive_frequency=omega, length=cfg.length)
    rep = analyze(traj, skip_cycles=beats // 2)
    return {
        "S": s, "A": a, "label": rep["beat_type"], "reason": rep["beat_type_reason"],
        "roll_rate": rep["roll_rate"], "extent_first_beat": per_beat[0],
        "extent_last_beat": per_beat[-1],
    }, state


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tensors", nargs="+", default=["authors", "swan-brady"])
    p.add_argument("--paths", nargs="+", default=list(PATHS), choices=list(PATHS))
    p.add_argument("--path", help='a custom path "S,A;S,A;..." (stored as "custom")')
    p.add_argument("--beats", type=int, default=25, help="beat cycles per stage")
    args = p.parse_args()
    paths = {k: PATHS[k] for k in args.paths}
    if args.path:
        paths = {"custom": [tuple(float(v) for v in pair.split(","))
                            for pair in args.path.split(";")]}
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    for tensors in args.tensors:
        for name, path in paths.items():
            state, rows = None, []
            for s, a in path:
                row, state = stage(s, a, tensors, args.beats, state)
                rows.append(row)
                print(f"{tensors:10s} path {name}: S={s:g} A={a:g} {row['label']:14s} "
                      f"σ3/L {row['extent_first_beat']:.1e} → {row['extent_last_beat']:.1e} "
                      f"roll {row['roll_rate']}", flush=True)
            results[f"{tensors}/{name}"] = {"beats_per_stage": args.beats, "stages": rows}
            RESULTS.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
