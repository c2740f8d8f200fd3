"""Floquet multiplier against the growth of a seeded nonlinear 3D run (local drag).

    python studies/stability/seeded_growth.py --points 15,20 12,15 9,20 --beats 40

For each (S, A) at k = 4π: the 3D simulator (``flagellum.simulation.run``, RFT, the default
filament, ``steps_per_beat`` 200 with the driving at the step's end, seeded tilts of
1e-4 rad) from the straight rod, the out-of-plane extent σ3/L per beat and its fitted
exponential rate per beat — both with the functions of ``benchmarks/stability_map.py``
(``extent_per_beat``, ``growth_rate``, window 2e-8 … 1e-3) — from beat ``--skip`` on,
against ``ln |μ|`` of the leading Floquet multiplier from ``studies/stability/linear_map.json``
(computed if missing). Results merge into ``studies/stability/seeded_growth.json``; run files
go to ``/work/runs/12/seeded`` (or ``--runs``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(HERE))

RESULTS = HERE / "seeded_growth.json"


def seeded_rate(s: float, a: float, beats: int, skip: int, runs: Path,
                steps_per_beat: int) -> dict:
    import h5py
    from stability_map import extent_per_beat, growth_rate

    from flagellum import SimulationConfig
    from flagellum.simulation import run

    cfg = SimulationConfig(
        fluid={"model": "rft"},
        driving={"S": [0, 0, s], "A": [0, 0, a], "k": [0, 0, 4 * math.pi]},
        time={"beat_cycles": beats, "steps_per_beat": steps_per_beat, "driving_time": "end"},
        initial={"perturbation": 1e-4},
        solver={"max_retries": 8},
        output={"per_beat": 20},
    )
    runs.mkdir(parents=True, exist_ok=True)
    path = runs / f"rft_S{s:g}_A{a:g}_k4pi_spb{steps_per_beat}.nc"
    path.unlink(missing_ok=True)
    t0 = time.perf_counter()
    run(cfg, path)
    seconds = time.perf_counter() - t0
    with h5py.File(path, "r") as f:
        pos = np.asarray(f["position"][...], dtype=float)
    ext = extent_per_beat(pos, 1.0)
    rate, trend = growth_rate(np.where(np.arange(len(ext)) < skip, np.nan, ext))
    return {"rate": rate, "trend": trend, "seconds": seconds,
            "extent_per_beat": [float(f"{x:.3g}") for x in ext]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--points", nargs="+", default=["15,20", "12,15", "9,20"])
    p.add_argument("--beats", type=int, default=40)
    p.add_argument("--skip", type=int, default=5)
    p.add_argument("--steps-per-beat", type=int, default=200)
    p.add_argument("--runs", type=Path, default=Path("/work/runs/12/seeded"))
    args = p.parse_args()
    from linear_map import compute, key, load

    for point in args.points:
        s, a = (float(x) for x in point.split(","))
        linear = load().get(key(s, a, 4.0, 200))
        if linear is None:
            compute([s], [a], 4.0, [200], 5)
            linear = load()[key(s, a, 4.0, 200)]
        nl = seeded_rate(s, a, args.beats, args.skip, args.runs, args.steps_per_beat)
        floquet = math.log(linear["leading_multiplier"])
        row = {"S": s, "A": a, "k_over_pi": 4.0, "floquet_rate_per_beat": floquet,
               "leading_multiplier": linear["leading_multiplier"], "stable": linear["stable"],
               "seeded_rate_per_beat": nl["rate"], "seeded_trend": nl["trend"],
               "relative_difference": (None if nl["rate"] is None
                                       else abs(nl["rate"] - floquet) / abs(floquet)),
               "beats": args.beats, "skip": args.skip, "steps_per_beat": args.steps_per_beat,
               "seconds_3d": nl["seconds"], "seconds_linear": linear["seconds"],
               "extent_per_beat": nl["extent_per_beat"]}
        results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
        results[f"rft/k4pi/S{s:g}/A{a:g}"] = row
        RESULTS.write_text(json.dumps(results, indent=1) + "\n")
        print(f"S={s:g} A={a:g}: Floquet {floquet:+.4f}/beat, seeded 3D "
              f"{nl['rate'] if nl['rate'] is None else round(nl['rate'], 4)} ({nl['trend']})",
              flush=True)


if __name__ == "__main__":
    main()
