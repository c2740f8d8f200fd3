"""Throughput of `flagellum sweep`: seconds per point, and the projected cost of a map.

    python benchmarks/sweep_throughput.py SWEEP.toml [--workers 2] [--catalogue DIR]
    python benchmarks/sweep_throughput.py --report CATALOGUE [--wall-seconds S]

Runs a sweep (or, with ``--report``, reads a catalogue that a sweep already filled),
times the floor kernel of ``python -m flagellum.bench`` (the dense (6N, 6N) mobility
product at N = 50) before and after, and reports the wall and CPU seconds per point
(from each run's record: simulation and analysis; a resumed run counts only its last
part, so such points are left out of the per-point statistics), the per-point CPU
time over the floor kernel's time (a machine-independent cost), and the projection
``points × mean CPU seconds / cores`` for the thesis's two-wavenumber map (418
points). Results go to ``benchmarks/sweep_throughput.json`` (merged by catalogue name; the
catalogue is recorded by its folder name, not by where it lay on the machine).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

from flagellum.bench import _product_floor

RESULTS = Path(__file__).resolve().parent / "sweep_throughput.json"


def floor_us() -> float:
    """Median of 5 timings of the N = 50 floor kernel (µs)."""
    return statistics.median(_product_floor(50) for _ in range(5))


def report(catalogue: Path, wall: float | None, floors: list[float], points: int,
           cores: int, exclude: tuple[str, ...] = ()) -> dict:
    """Per-point statistics of a catalogue and the projected cost of ``points`` points."""
    recs = [json.loads(p.read_text()) for p in sorted((catalogue / "runs").glob("*.json"))]
    whole = [r for r in recs if r.get("cpu_seconds") is not None and r["status"] == "done"
             and not r.get("resumed") and r["key"] not in exclude]
    cpu = [r["cpu_seconds"] for r in whole]
    wall_pt = [r["seconds"] for r in whole]
    floor = statistics.median(floors)
    out = {
        "date": time.strftime("%Y-%m-%dT%H:%MZ", time.gmtime()),
        "machine": f"{os.cpu_count()} cores; load average at the end "
                   f"{os.getloadavg()[0]:.1f}",
        "catalogue": catalogue.name, "records": len(recs), "points_timed": len(cpu),
        "excluded": list(exclude),
        "sweep_wall_seconds": wall,
        "cpu_seconds_per_point": {"mean": statistics.mean(cpu), "median": statistics.median(cpu),
                                  "min": min(cpu), "max": max(cpu)} if cpu else None,
        "wall_seconds_per_point_mean": statistics.mean(wall_pt) if wall_pt else None,
        "floor_kernel_us": floors,
        "cpu_per_point_over_floor": statistics.mean(cpu) / (floor * 1e-6) if cpu else None,
        "projection": {"points": points, "cores": cores,
                       "hours": points * statistics.mean(cpu) / cores / 3600 if cpu else None},
    }
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("sweep", nargs="?", type=Path)
    p.add_argument("--report", type=Path, help="a filled catalogue: report only")
    p.add_argument("--catalogue", type=Path)
    p.add_argument("--workers", type=int, default=os.cpu_count())
    p.add_argument("--wall-seconds", type=float, help="the sweep's wall time, for --report")
    p.add_argument("--points", type=int, default=418)
    p.add_argument("--name", help="key of the result in the JSON (default: the catalogue's name)")
    p.add_argument("--exclude", nargs="*", default=[],
                   help="run keys left out of the statistics (e.g. resumed runs)")
    args = p.parse_args()
    floors = [floor_us()]
    if args.report is not None:
        catalogue, wall = args.report, args.wall_seconds
    else:
        import dataclasses

        from flagellum.sweep import load_sweep, run_sweep

        sweep = load_sweep(args.sweep)
        if args.catalogue is not None:
            sweep = dataclasses.replace(sweep, catalogue=args.catalogue.resolve())
        t0 = time.perf_counter()
        run_sweep(sweep, workers=args.workers, quiet=False)
        wall = time.perf_counter() - t0
        catalogue = sweep.catalogue
    floors.append(floor_us())
    out = report(catalogue, wall, floors, args.points, args.workers, tuple(args.exclude))
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    results[args.name or catalogue.name] = out
    RESULTS.write_text(json.dumps(results, indent=1) + "\n")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
