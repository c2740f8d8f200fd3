"""Floquet multiplier against the growth of a seeded nonlinear 3D run (local drag or RPY).

    python -m studies.stability.seeded_growth --points 15,20 12,15 9,20 --beats 40
    python -m studies.stability.seeded_growth --model rpy --points 15,20 --no-straight \
        --orbit-beats 12

For each (S, A) at k = 4π, two seeded nonlinear runs of the 3D solver (RFT, or free-space
RPY with ``--model rpy``, whose multiplier comes from the run's own ``stability_point``):

* ``from_orbit``: the solver's ``Stepper`` started from the periodic planar state (the base
  state of the linear analysis) tilted by a random out-of-plane perturbation of size 1e-5
  (largest component; σ3/L starts near 1e-7) or by the leading Floquet mode (``--leading``:
  a random seed hardly excites the slowest mode where the multipliers are close, so its σ3
  decays at the rate of the next one) and solved to a tolerance of 1e-10 (the default
  1e-6 leaves an out-of-plane noise floor near σ3/L = 5e-8); σ3/L fitted in 1e-10 … 1e-3;
  the linear theory's own σ3/L for the same seed (M^k y0 on the base shape) is recorded
  beside it,
  ``--orbit-beats`` beats at ``steps_per_beat`` 200 (driving at the step's end), σ3/L of the
  centreline at every beat's end and its exponential rate per beat fitted from beat 3;
  this is the like-for-like check of the multiplier;
* ``from_straight``: the protocol of ``studies/stability_map.py`` with RFT: the 3D
  simulator (``flagellum.simulation.run``, the default filament, ``steps_per_beat`` 200, the
  driving at the step's end, seeded tilts of 1e-4 rad) from the straight rod, σ3/L per beat
  and its fitted rate with that benchmark's own ``extent_per_beat`` and ``growth_rate``
  (window 2e-8 … 1e-3) from beat ``--skip`` on; the start-up of the planar beat overlaps the
  growth here, so this is the looser comparison.

Both against ``ln |μ|`` of the leading Floquet multiplier from
``docs/reports/stability/linear_map.json`` (computed if missing). Results merge into
``docs/reports/stability/seeded_growth.json``; run files go to ``runs/seeded``
(or ``--runs``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from studies._common import STABILITY

RESULTS = STABILITY / "seeded_growth.json"


def seeded_rate(s: float, a: float, beats: int, skip: int, runs: Path,
                steps_per_beat: int, model: str = "rft") -> dict:
    from flagellum import SimulationConfig
    from flagellum.analysis.growth import growth_rate
    from flagellum.simulation import run
    from studies._common import extent_per_beat, read_run

    cfg = SimulationConfig(
        fluid={"model": model},
        driving={"S": [0, 0, s], "A": [0, 0, a], "k": [0, 0, 4 * math.pi]},
        time={"beat_cycles": beats, "steps_per_beat": steps_per_beat, "driving_time": "end"},
        initial={"perturbation": 1e-4},
        solver={"max_retries": 8},
        output={"per_beat": 20},
    )
    runs.mkdir(parents=True, exist_ok=True)
    path = runs / f"{model}_S{s:g}_A{a:g}_k4pi_spb{steps_per_beat}.nc"
    path.unlink(missing_ok=True)
    t0 = time.perf_counter()
    run(cfg, path)
    seconds = time.perf_counter() - t0
    pos, _ = read_run(path)
    ext = extent_per_beat(pos, 1.0)
    rate, trend = growth_rate(np.where(np.arange(len(ext)) < skip, np.nan, ext))
    return {"rate": rate, "trend": trend, "seconds": seconds,
            "extent_per_beat": [float(f"{x:.3g}") for x in ext]}


#: σ3/L window of the fit for the runs from the orbit: above the noise floor of the solver at
#: tolerance 1e-10 (about 1e-11) and below the nonlinear saturation
ORBIT_WINDOW = (1e-10, 1e-3)


def orbit_rate(s: float, a: float, beats: int, steps_per_beat: int, seed: str = "random",
               amplitude: float = 1e-5, model: str = "rft") -> dict:
    from flagellum import SimulationConfig
    from flagellum.analysis.geometry import principal_extents
    from flagellum.problem import build_stepper
    from flagellum.stability import stability_point
    from flagellum.stability.check import tilted_state
    from flagellum.stability.linear import heights

    cfg = SimulationConfig(
        fluid={"model": model},
        driving={"S": [0, 0, s], "A": [0, 0, a], "k": [0, 0, 4 * math.pi]},
        time={"driving_time": "end"}, solver={"max_retries": 8, "tolerance": 1e-10},
    )
    point, orbit, mono, spec, _ = stability_point(cfg, details=True)
    rod = orbit.rod
    n = rod.segments
    if seed == "leading":
        y0 = np.real(spec.vectors[:, 0] * np.exp(-1j * np.angle(spec.vectors[np.argmax(
            np.abs(spec.vectors[:, 0])), 0])))
    else:
        y0 = np.random.default_rng(7).normal(size=2 * n + 1)
    y0 = y0 * amplitude / np.max(np.abs(y0))
    # the linear theory's own prediction of σ3/L at every beat's end, for the same seed
    base = orbit.solution(orbit.start)
    planar = np.zeros((beats + 1, n, 3))
    planar[:, :, :2] = rod.positions(base[:2], base[2:])
    y = y0.copy()
    for b in range(beats + 1):
        planar[b, :, 2] = heights(rod, y)
        y = mono.matrix @ y
    linear_ext = principal_extents(planar)[:, 2] / rod.length
    stepper = build_stepper(cfg)
    state = tilted_state(orbit, orbit.start, y0)
    t0 = time.perf_counter()
    frames = [state.positions.copy()]
    for b in range(1, beats + 1):
        for k in range(1, steps_per_beat + 1):
            end = orbit.start + orbit.period * (b - 1 + k / steps_per_beat)
            state, _ = stepper.advance(state, end)
        frames.append(state.positions.copy())
    seconds = time.perf_counter() - t0
    ext = principal_extents(np.array(frames))[:, 2] / rod.length
    beat = np.arange(ext.size)
    inside = (ext > ORBIT_WINDOW[0]) & (ext < ORBIT_WINDOW[1])
    ok = np.flatnonzero((beat >= 3) & inside)
    rate = float(np.polyfit(beat[ok], np.log(ext[ok]), 1)[0]) if ok.size >= 3 else None
    lin = np.flatnonzero(inside)
    return {"seed": seed, "rate": rate, "point": point,
            "fitted_beats": [int(ok[0]), int(ok[-1])] if ok.size else None, "seconds": seconds,
            "extent_per_beat": [float(f"{x:.3g}") for x in ext],
            "linear_extent_per_beat": [float(f"{x:.3g}") for x in linear_ext],
            "linear_vs_nonlinear_extent": float(np.max(np.abs(ext[lin] / linear_ext[lin] - 1)))
            if lin.size else None}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--points", nargs="+", default=["15,20", "12,15", "9,20"])
    p.add_argument("--model", choices=["rft", "rpy"], default="rft")
    p.add_argument("--beats", type=int, default=40)
    p.add_argument("--skip", type=int, default=5)
    p.add_argument("--steps-per-beat", type=int, default=200)
    p.add_argument("--runs", type=Path, default=Path("runs/seeded"))
    p.add_argument("--orbit-beats", type=int, default=30)
    p.add_argument("--no-straight", action="store_true", help="only the run from the orbit")
    p.add_argument("--leading", nargs="*", default=[],
                   help="points (S,A) whose run from the orbit is seeded with the leading Floquet "
                        "mode instead of random tilts")
    args = p.parse_args()
    from studies.stability.linear_map import compute, key, load

    leading = {tuple(float(x) for x in p.split(",")) for p in args.leading}

    for point in args.points:
        s, a = (float(x) for x in point.split(","))
        fo = orbit_rate(s, a, args.orbit_beats, args.steps_per_beat,
                        seed="leading" if (s, a) in leading else "random", model=args.model)
        linear = fo.pop("point")
        if args.model == "rft":
            linear = load().get(key(s, a, 4.0, 200))
            if linear is None:
                compute([s], [a], 4.0, [200], 5)
                linear = load()[key(s, a, 4.0, 200)]
        floquet = math.log(linear["leading_multiplier"])
        row = {"S": s, "A": a, "k_over_pi": 4.0, "floquet_rate_per_beat": floquet,
               "leading_multiplier": linear["leading_multiplier"], "stable": linear["stable"],
               "seconds_linear": linear["seconds"], "steps_per_beat": args.steps_per_beat,
               "from_orbit": {**fo, "beats": args.orbit_beats, "relative_difference": (
                   None if fo["rate"] is None else abs(fo["rate"] - floquet) / abs(floquet))}}
        print(f"S={s:g} A={a:g}: Floquet {floquet:+.4f}/beat, seeded from the orbit "
              f"{fo['rate']}", flush=True)
        if not args.no_straight:
            nl = seeded_rate(s, a, args.beats, args.skip, args.runs, args.steps_per_beat,
                             args.model)
            row["from_straight"] = {
                "rate": nl["rate"], "trend": nl["trend"], "beats": args.beats,
                "skip": args.skip, "seconds": nl["seconds"],
                "relative_difference": (None if nl["rate"] is None
                                        else abs(nl["rate"] - floquet) / abs(floquet)),
                "extent_per_beat": nl["extent_per_beat"]}
        results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
        old = results.get(f"{args.model}/k4pi/S{s:g}/A{a:g}", {})
        results[f"{args.model}/k4pi/S{s:g}/A{a:g}"] = {**old, **row}
        RESULTS.write_text(json.dumps(results, indent=1) + "\n")
        if "from_straight" in row:
            print(f"   from the straight rod: {row['from_straight']['rate']} "
                  f"({row['from_straight']['trend']})", flush=True)


if __name__ == "__main__":
    main()
