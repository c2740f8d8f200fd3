"""Time of the whole beat analysis of one run file, against a floor kernel.

``python benchmarks/report_speed.py RUN.nc [--skip-cycles N] [--repeat R]`` times
``beat_report(RUN.nc).to_dict()`` (the work of ``flagellum analyze --json``; or, with
code from before the report had a shape, ``analyze``), least CPU time of R, and a floor kernel
timed in the same run: the SVD of a (frames x 3 points) random matrix the size of the
positions, which any analysis of those frames must at least match. Prints one JSON line
with both times and their ratio, so numbers from different machines can be compared, and
writes it to ``--output`` (default ``benchmarks/report_speed.json``, rewritten in place;
``-``: none). The run and the code are named by file name and by the path relative to the
repository, never by where they lie on the machine.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

#: The repository root (this file is ``benchmarks/report_speed.py``).
ROOT = Path(__file__).resolve().parents[1]


def _relative(path: str) -> str:
    """``path`` relative to the repository root, or the package's folder name outside it."""
    resolved = Path(path).resolve()
    if resolved.is_relative_to(ROOT):
        return str(resolved.relative_to(ROOT))
    return str(Path(*resolved.parts[-3:]))  # e.g. src/flagellum/analysis/__init__.py of a baseline


def _best(fn, repeat: int) -> float:
    """Least CPU time of ``repeat`` calls (process time: less disturbed by a shared machine
    than the wall clock; run with one BLAS thread, e.g. OMP_NUM_THREADS=1)."""
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--skip-cycles", type=float, default=0.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--output", default=str(ROOT / "benchmarks" / "report_speed.json"),
                    help="where the JSON goes ('-': nowhere; default %(default)s)")
    args = ap.parse_args()
    from flagellum import analysis
    from flagellum.analysis import read_trajectory

    traj = read_trajectory(args.run)
    if hasattr(analysis, "beat_report"):
        def work() -> dict:
            return analysis.beat_report(traj, skip_cycles=args.skip_cycles).to_dict()
    else:
        def work() -> dict:
            return analysis.beat_report(traj, skip_cycles=args.skip_cycles).to_dict()
    x = np.random.default_rng(0).standard_normal((traj.n_frames, 3 * traj.n_points))
    floor = _best(lambda: np.linalg.svd(x, full_matrices=False), args.repeat)
    t = _best(work, args.repeat)
    record = {"run": Path(args.run).name, "frames": traj.n_frames,
              "skip_cycles": args.skip_cycles, "analysis_cpu_s": round(t, 4),
              "floor_svd_cpu_s": round(floor, 5), "ratio": round(t / floor, 1),
              "code": _relative(analysis.__file__),
              "machine": platform.processor() or platform.machine(),
              "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    print(json.dumps(record))
    if args.output != "-":
        Path(args.output).write_text(json.dumps(record, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
