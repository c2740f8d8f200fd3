"""Parameter continuation from a 3D beat towards S = 5, A = 5, k = 2π: any hysteresis?

    python -m studies.continuation                          # both paths, both tensors
    python -m studies.continuation --tensors authors --beats 25
    python -m studies.continuation --path "5,18;5,12;5,5"   # a path of (S, A) pairs

The thesis labels S = 5, A = 5, k = 2π rolling-planar (fig. 4.7(b)); from the straight
rod our simulations give a planar beat there, with the out-of-plane perturbation gone
within one beat (docs/reports/thesis-labels.md). A rolling branch that coexists with the planar
one (a subcritical one, reached only from a large perturbation) would explain that. So
this starts a rod at a parameter pair where the beat is three-dimensional and walks the
parameters step by step to (5, 5), each stage starting from the last frame of the
previous one (``[initial] start_from``; the step history restarts, time restarts at
t = 0), ``--beats`` beat cycles per stage at the default 60 steps per beat, and labels
the second half of each stage with ``flagellum.analysis.beat_report``. Run files go to
``out/continuation/``.

Paths: A: (7, 18) → (7, 14) → (7, 10) → (7, 7) → (7, 5) → (6, 5) → (5, 5) (the
rolling-planar beat of thesis fig. 7.3 down in A, then in S); B: (5, 18) → (5, 15) →
(5, 12) → (5, 10) → (5, 8) → (5, 6) → (5, 5) (down in A at S = 5). Results go to
``docs/reports/thesis_labels/continuation.json``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from flagellum.store import remove_run
from studies._common import PER_BEAT as FRAMES_PER_BEAT
from studies._common import (
    THESIS_LABELS,
    d3_driving,
    extent_per_beat,
    load_results,
    read_run,
    runs_dir,
)

RESULTS = THESIS_LABELS / "continuation.json"
PATHS = {
    "A": [(7, 18), (7, 14), (7, 10), (7, 7), (7, 5), (6, 5), (5, 5)],
    "B": [(5, 18), (5, 15), (5, 12), (5, 10), (5, 8), (5, 6), (5, 5)],
}
STEPS_PER_BEAT = 60


def stage(s: float, a: float, tensors: str, beats: int, start: Path | None,
          path: Path, reuse: bool = False) -> dict:
    """Run one stage into ``path``, from the last frame of ``start`` (None: the seeded
    straight rod), and label its second half."""
    from flagellum import SimulationConfig
    from flagellum.analysis import beat_report
    from flagellum.simulation import run

    initial = ({"perturbation": 1e-3} if start is None
               else {"start_from": str(start), "perturbation": 0.0})
    cfg = SimulationConfig(
        fluid={"model": "rpy", "tensors": tensors},
        driving=d3_driving(s, a, 2 * math.pi),
        time={"beat_cycles": beats, "steps_per_beat": STEPS_PER_BEAT},
        initial=initial,
        solver={"max_retries": 8},
        output={"per_beat": FRAMES_PER_BEAT},
    )
    if not (reuse and path.exists()):
        remove_run(path)
        run(cfg, path)
    position, attrs = read_run(path)
    status = str(attrs["status"])
    per_beat = extent_per_beat(position, cfg.length)
    rep = beat_report(str(path), skip_cycles=beats // 2).to_dict()
    return {
        "S": s, "A": a, "status": status, "label": rep["beat_type"],
        "reason": rep["beat_type_reason"], "roll_rate": rep["roll_rate"],
        "extent_first_beat": per_beat[0], "extent_last_beat": per_beat[-1],
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tensors", nargs="+", default=["authors", "swan-brady"])
    p.add_argument("--paths", nargs="+", default=list(PATHS), choices=list(PATHS))
    p.add_argument("--path", help='a custom path "S,A;S,A;..." (stored as "custom")')
    p.add_argument("--beats", type=int, default=25, help="beat cycles per stage")
    p.add_argument("--reuse", action="store_true",
                   help="re-analyse the stage files in out/continuation/ instead of simulating")
    args = p.parse_args()
    paths = {k: PATHS[k] for k in args.paths}
    if args.path:
        paths = {"custom": [tuple(float(v) for v in pair.split(","))
                            for pair in args.path.split(";")]}
    results = load_results(RESULTS)
    runs = runs_dir("continuation")
    for tensors in args.tensors:
        for name, path in paths.items():
            start, rows = None, []
            for s, a in path:
                nc = runs / f"{tensors}_{name}_S{s:g}_A{a:g}.nc"
                row = stage(s, a, tensors, args.beats, start, nc, args.reuse)
                rows.append(row)
                start = nc
                print(f"{tensors:10s} path {name}: S={s:g} A={a:g} {row['label']:14s} "
                      f"σ3/L {row['extent_first_beat']:.1e} → {row['extent_last_beat']:.1e} "
                      f"roll {row['roll_rate']}", flush=True)
            results[f"{tensors}/{name}"] = {"beats_per_stage": args.beats, "stages": rows}
            RESULTS.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
