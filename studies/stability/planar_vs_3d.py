"""The planar model's beat against the full 3D simulator's (no seed: it stays planar).

    python studies/stability/planar_vs_3d.py --points 9,20 15,20 --beats 40 --steps-per-beat 60 240
    python studies/stability/planar_vs_3d.py --model rpy --points 9,20 --beats 25

For each (S, A) at k = 4π: the periodic orbit of :mod:`flagellum.planar` and a 3D run from
the straight rod (``flagellum.simulate``, RFT or free-space RPY, the driving at the step's
end, 20 frames a beat), compared over the 3D run's last beat on the joint curvature Ω3(s, t) (the 3D
strains from the quaternions, :func:`flagellum.rod.kirchhoff.joint_strains`):
``max |Ω3_3D − Ω3_planar| / max |Ω3_planar|``, and the largest out-of-plane position of the
3D run. Results merge into ``docs/reports/stability/planar_vs_3d.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from studies._common import STABILITY

RESULTS = STABILITY / "planar_vs_3d.json"
PER_BEAT = 20


def compare(s: float, a: float, beats: int, steps_per_beat: int, orbit, model: str) -> dict:
    from flagellum import SimulationConfig, simulate
    from flagellum.rod.kirchhoff import joint_strains

    cfg = SimulationConfig(
        fluid={"model": model},
        driving={"S": [0, 0, s], "A": [0, 0, a], "k": [0, 0, 4 * math.pi]},
        time={"beat_cycles": beats, "steps_per_beat": steps_per_beat, "driving_time": "end"},
        output={"per_beat": PER_BEAT},
    )
    t0 = time.perf_counter()
    ds = simulate(cfg)
    seconds = time.perf_counter() - t0
    quats = ds.quaternion.values[-PER_BEAT - 1:]
    rod = orbit.rod
    worst, top = 0.0, 0.0
    for i, q in enumerate(quats):
        k3 = joint_strains(np.ascontiguousarray(q), rod.spacing)[:, 2]
        planar = rod.curvature(orbit.solution(orbit.start + orbit.period * i / PER_BEAT)[2:])
        worst = max(worst, float(np.max(np.abs(k3 - planar))))
        top = max(top, float(np.max(np.abs(planar))))
    return {"steps_per_beat": steps_per_beat, "beats": beats,
            "curvature_difference": worst / top, "max_curvature": top,
            "out_of_plane": float(np.max(np.abs(ds.position.values[..., 2]))),
            "seconds_3d": seconds}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--points", nargs="+", default=["9,20", "15,20"])
    p.add_argument("--beats", type=int, default=40)
    p.add_argument("--steps-per-beat", type=int, nargs="+", default=[60, 240])
    p.add_argument("--model", choices=["rft", "rpy"], default="rft")
    args = p.parse_args()
    from flagellum import SimulationConfig
    from flagellum.planar import periodic_orbit, planar_rod

    for point in args.points:
        s, a = (float(x) for x in point.split(","))
        rod = planar_rod(SimulationConfig(fluid={"model": args.model}, driving={
            "S": [0, 0, s], "A": [0, 0, a], "k": [0, 0, 4 * math.pi]}))
        t0 = time.perf_counter()
        orbit = periodic_orbit(rod)
        planar_seconds = time.perf_counter() - t0
        rows = [compare(s, a, args.beats, spb, orbit, args.model) for spb in args.steps_per_beat]
        results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
        results[f"{args.model}/k4pi/S{s:g}/A{a:g}"] = {
            "S": s, "A": a, "periodicity": orbit.periodicity,
            "seconds_planar": planar_seconds, "runs": rows}
        RESULTS.write_text(json.dumps(results, indent=1) + "\n")
        for r in rows:
            print(f"S={s:g} A={a:g} spb={r['steps_per_beat']}: ΔΩ3/max = "
                  f"{r['curvature_difference']:.3g}, |z|max = {r['out_of_plane']:.2g}", flush=True)


if __name__ == "__main__":
    main()
