"""Convergence study of the default time step (the time-to-solution issue).

For each case the same configuration is run at the default step
(``steps_per_beat`` = ``DEFAULT_STEPS_PER_BEAT``, with the default scheme), at a step
four times smaller, and at a fixed 400 steps per beat, for ``--beats`` beat cycles saved
at ``--per-beat`` frames per beat (10: a number of frames that divides the default 40, its
160 and 400 steps, and a candidate 30, so that every run takes exactly its steps; the
study of the BDF2's 60 steps used 20); the analysis (``flagellum.analysis.beat_report``)
discards the first ``--skip`` cycles and the runs are compared on

* the first two POD modes of the signed curvature (relative L2 distance, sign
  aligned), and their variance fractions (relative difference);
* the beat type, the beat frequency and the mean swimming speed (relative).

The acceptance criterion is 1 % for every relative number and the same beat
type. Run ``python benchmarks/convergence.py``; results go to
``benchmarks/convergence.json`` and are summarised in ``benchmarks/README.md``. The
three-dimensional beats (helical, rolling-planar, complex) also compare the
out-of-plane extent and, where the beat rolls, the roll rate:
``python benchmarks/convergence.py --cases S12_A15_k4pi,S5_A18_k2pi,S15_A20_k4pi
--out benchmarks/convergence_3d.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from flagellum.analysis import beat_report
from flagellum.config import DEFAULT_STEPS_PER_BEAT, SimulationConfig
from flagellum.simulation import simulate

CASES = {
    "S9_A15_k4pi": {"S": 9.0, "A": 15.0, "k": 4 * math.pi},
    "S2_A5_k2pi": {"S": 2.0, "A": 5.0, "k": 2 * math.pi},
    # three-dimensional beats (run with --cases ... --out benchmarks/convergence_3d.json)
    "S12_A15_k4pi": {"S": 12.0, "A": 15.0, "k": 4 * math.pi},  # helical
    "S5_A18_k2pi": {"S": 5.0, "A": 18.0, "k": 2 * math.pi},  # rolling-planar
    "S15_A20_k4pi": {"S": 15.0, "A": 20.0, "k": 4 * math.pi},  # complex
}


def run_case(drive: dict, steps_per_beat: int, beats: float, tensors: str,
             per_beat: int = 10, scheme: dict | None = None):
    """Simulate one case and return (dataset, wall seconds).

    ``scheme`` holds extra ``[time]`` keys (``order``, ``driving_time``); default: the
    package's defaults.
    """
    cfg = SimulationConfig(
        fluid={"tensors": tensors},
        driving={"S": [0, 0, drive["S"]], "A": [0, 0, drive["A"]], "k": [0, 0, drive["k"]]},
        time={"steps_per_beat": steps_per_beat, "beat_cycles": beats, **(scheme or {})},
        output={"per_beat": per_beat},
    )
    t0 = time.perf_counter()
    ds = simulate(cfg)
    return ds, time.perf_counter() - t0


def _write(ds, path: Path) -> Path:
    ds.to_netcdf(path, engine="h5netcdf")
    return path


def compare(a, b) -> dict:
    """Differences of analysis ``b`` relative to analysis ``a`` (the finer one)."""
    out = {}
    for i in range(2):
        ma, mb = a.modes.pod_signed.modes[i], b.modes.pod_signed.modes[i]
        d = min(np.linalg.norm(mb - ma), np.linalg.norm(mb + ma)) / np.linalg.norm(ma)
        out[f"mode{i + 1}_rel_l2"] = float(d)
        va, vb = a.modes.pod_signed.variance_fraction[i], b.modes.pod_signed.variance_fraction[i]
        out[f"variance{i + 1}_rel"] = float(abs(vb - va) / va)
    ra, rb = a.to_dict(), b.to_dict()
    out["beat_type"] = [ra["beat_type"], rb["beat_type"]]
    out["beat_frequency_rel"] = float(abs(rb["beat_frequency"] - ra["beat_frequency"])
                                      / ra["beat_frequency"])
    out["swimming_speed_rel"] = float(abs(rb["swimming_speed"] - ra["swimming_speed"])
                                      / ra["swimming_speed"])
    # 3D beats: the out-of-plane extent, and the roll rate where the beat rolls
    oa, ob = ra.get("out_of_plane"), rb.get("out_of_plane")
    if oa is not None and ob is not None and oa > 0.05:
        out["out_of_plane_rel"] = float(abs(ob - oa) / oa)
    qa, qb = ra.get("roll_rate"), rb.get("roll_rate")
    if qa is not None and qb is not None and abs(qa) > 0.02:
        # magnitudes: a beat and its mirror image (which the seeded start may pick at one
        # step and not at another) roll at the same rate in opposite senses
        out["roll_rate_rel"] = float(abs(abs(qb) - abs(qa)) / abs(qa))
    return out


def main() -> int:
    """Run the study."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--beats", type=float, default=60.0)
    p.add_argument("--skip", type=float, default=40.0)
    p.add_argument("--tensors", default="swan-brady")
    p.add_argument("--cases", default="S9_A15_k4pi,S2_A5_k2pi")
    p.add_argument("--out", default=str(Path(__file__).with_name("convergence.json")))
    p.add_argument("--workdir", default="/tmp")
    p.add_argument("--default", type=int, default=DEFAULT_STEPS_PER_BEAT,
                   help="steps per beat to test as the default (default: the package's)")
    p.add_argument("--per-beat", type=int, default=10, help="frames saved per beat")
    p.add_argument("--order", type=int, default=None,
                   help="[time] order of all three runs (default: the package's)")
    p.add_argument("--driving-time", default=None,
                   help="[time] driving_time of all three runs (default: the package's)")
    args = p.parse_args()
    default = args.default
    scheme = {k: v for k, v in (("order", args.order), ("driving_time", args.driving_time))
              if v is not None}
    resolved = SimulationConfig(time=scheme).time
    results = {"date": time.strftime("%Y-%m-%d"), "beats": args.beats, "skip": args.skip,
               "tensors": args.tensors, "default_steps_per_beat": default,
               "per_beat": args.per_beat, "order": resolved.order,
               "driving_time": resolved.driving_time, "cases": {}}
    for name in args.cases.split(","):
        drive = CASES[name]
        analyses = {}
        seconds = {}
        for spb in (default, 4 * default, 400):
            ds, sec = run_case(drive, spb, args.beats, args.tensors, args.per_beat, scheme)
            path = _write(ds, Path(args.workdir)
                          / f"convergence_{name}_{spb}_o{resolved.order}.nc")
            analyses[spb] = beat_report(path, skip_cycles=args.skip)
            seconds[spb] = sec
            print(f"{name} {spb:>4} steps/beat: {sec:6.1f} s, "
                  f"{analyses[spb].classification.label}", flush=True)
        case = {"seconds": seconds,
                "vs_4x_smaller": compare(analyses[4 * default], analyses[default]),
                "vs_400_per_beat": compare(analyses[400], analyses[default]),
                "4x_smaller_vs_400": compare(analyses[400], analyses[4 * default])}
        rel = [v for k, v in case["vs_4x_smaller"].items() if k != "beat_type"]
        rel += [v for k, v in case["vs_400_per_beat"].items() if k != "beat_type"]
        same = (case["vs_4x_smaller"]["beat_type"][0] == case["vs_4x_smaller"]["beat_type"][1]
                == case["vs_400_per_beat"]["beat_type"][0])
        case["max_relative_difference"] = float(max(rel))
        case["passes_1_percent"] = bool(max(rel) < 0.01 and same)
        results["cases"][name] = case
        print(json.dumps(case, indent=1), flush=True)
    Path(args.out).write_text(json.dumps(results, indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
