"""End-to-end command-line timings of the time-to-solution targets.

Each workload is ``flagellum simulate CONFIG -o RUN.nc`` on the defaults but for the
driving (and the wall), 100 beat cycles, timed in a fresh process after one earlier
run (compiled code from numba's cache). Prints one JSON line a run: wall seconds,
the child's CPU seconds, the load average (other jobs inflate wall times) and both
times as multiples of the N = 50 floor kernel (:func:`flagellum.bench.floor_kernel`)
timed in this process before and after the runs (the smallest of those and of the floors
timed beside the runs, below).

    python benchmarks/targets.py [--tensors swan-brady,authors] [--beats 100]
                                 [--orders 3,2] [--repeats 1] [--baseline SRC]
                                 [--output benchmarks/targets.jsonl]

The final records (with the floor of the whole session) are also written, one JSON line a
run, to ``--output``: by default ``benchmarks/targets.jsonl``, the benchmark's one current
file, rewritten in place (``--output -`` writes nothing). Run files go to a temporary
folder that is removed at the end; the records name them without it.

``--baseline SRC`` also runs every workload with the package found in ``SRC`` (put first on
``PYTHONPATH``; e.g. the ``src`` of ``git worktree add /tmp/old REV``), alternating with
this one run by run, each after its own floor timing: before and after in the same
minutes. Its records have ``"code": "baseline"``, the others ``"current"``.

``--repeats K`` times each workload K times (after the warm-up run) and keeps the run of
least wall time, as the floor kernel keeps its least disturbed sample: on a shared
machine single runs of the same workload scatter by 10-20 %, and the floor itself drifts
by as much within minutes, so the floor is also timed just before every run, and the
minimum and median of those run-by-run ratios are reported beside the ratios to the
floor of the whole session (``*_beside_*``).

``--orders`` runs every workload with each ``[time] order`` given (default: the package's
default only); ``2`` is the BDF2 at its 60 steps a beat with the driving at the start of
each step, the default before the BDF3, for a before/after comparison in one run.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from threadpoolctl import threadpool_limits

from flagellum.bench import floor_kernel
from flagellum.config import DEFAULT_ORDER

#: The benchmark's one current result file, rewritten in place by every run.
OUTPUT = Path(__file__).resolve().with_name("targets.jsonl")

WORKLOADS = {
    "S9_A15_k4pi_free": ("[driving]\nS = [0.0, 0.0, 9.0]\nA = [0.0, 0.0, 15.0]\n"
                         "k = [0.0, 0.0, 12.566370614359172]\n"),
    "S2_A5_k2pi_free": ("[driving]\nS = [0.0, 0.0, 2.0]\nA = [0.0, 0.0, 5.0]\n"
                        "k = [0.0, 0.0, 6.283185307179586]\n"),
    "S9_A12_k4pi_wall_1.5L": ("[driving]\nS = [0.0, 0.0, 9.0]\nA = [0.0, 0.0, 12.0]\n"
                              "k = [0.0, 0.0, 12.566370614359172]\n"),
}


def main() -> int:
    """Run the workloads and print their timings."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tensors", default="swan-brady,authors")
    p.add_argument("--beats", type=float, default=100.0)
    p.add_argument("--orders", default="", help="[time] order values to run, e.g. 3,2")
    p.add_argument("--repeats", type=int, default=1,
                   help="timed runs of each workload; the one of least wall time is kept")
    p.add_argument("--baseline", default=None,
                   help="src folder of another version to time alternately (before/after)")
    p.add_argument("--output", default=str(OUTPUT),
                   help="JSON lines of the final records ('-': none; default %(default)s)")
    args = p.parse_args()
    orders = [int(o) for o in args.orders.split(",") if o] or [None]
    beside = Path(sys.executable).with_name("flagellum")
    exe = str(beside) if beside.exists() else (shutil.which("flagellum") or "flagellum")
    work = Path(tempfile.mkdtemp(prefix="flagellum-targets-"))
    with threadpool_limits(limits=1, user_api="blas"):
        floor_before = floor_kernel(50)
    records = []
    runs = [(t, n, d, o) for o in orders for t in args.tensors.split(",")
            for n, d in WORKLOADS.items()]
    for tensors, name, driving, order in runs:
        wall = "wall_height = 1.5\n" if "wall" in name else ""
        cfg = work / f"{name}_{tensors}_{order}.toml"
        scheme = "" if order is None else f"order = {order}\n"
        cfg.write_text(f'[fluid]\ntensors = "{tensors}"\n{wall}{driving}'
                       f"[time]\nbeat_cycles = {args.beats}\n{scheme}")
        out = work / f"{name}_{tensors}_{order}.nc"
        cmd = [exe, "simulate", str(cfg), "-o", str(out), "-q", "--force"]
        codes = [("current", None)] + ([("baseline", args.baseline)] if args.baseline else [])
        envs = {code: {**os.environ, "PYTHONPATH": src} if src else None for code, src in codes}
        for code, _ in codes:
            subprocess.run(cmd, capture_output=True, check=True, env=envs[code])  # warm caches
        timings: dict[str, list] = {code: [] for code, _ in codes}
        for _ in range(max(1, args.repeats)):
            for code, _ in reversed(codes):  # the baseline first, then this version
                with threadpool_limits(limits=1, user_api="blas"):
                    beside_floor = floor_kernel(50)  # the machine's speed drifts: time it here
                r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
                t0 = time.perf_counter()
                done = subprocess.run(cmd, capture_output=True, text=True, check=True,
                                      env=envs[code])
                seconds = time.perf_counter() - t0
                r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
                timings[code].append((seconds, cpu, beside_floor, done.stderr))
        for code, _ in codes:
            runs_of = timings[code]
            ratios = sorted(t / (f * 1e-6) for t, _, f, _ in runs_of)
            seconds, cpu, _, stderr = min(runs_of)
            record = {"workload": name, "tensors": tensors, "code": code,
                      "order": order or DEFAULT_ORDER, "wall_s": round(seconds, 2),
                      "cpu_s": round(cpu, 2), "repeats": len(runs_of),
                      "wall_s_all": [round(t, 2) for t, _, _, _ in runs_of],
                      "floor_us_beside": [round(f, 2) for _, _, f, _ in runs_of],
                      "wall_floor_iterations_beside_min": round(ratios[0]),
                      "wall_floor_iterations_beside_median": round(ratios[len(ratios) // 2]),
                      "load": round(os.getloadavg()[0], 2),
                      # the run's last line, without the temporary folder
                      "result": stderr.strip().splitlines()[-1].replace(f"{work}{os.sep}", "")}
            records.append(record)
            print(json.dumps(record), flush=True)
    with threadpool_limits(limits=1, user_api="blas"):
        floor = min(floor_before, floor_kernel(50),
                    *(f for r in records for f in r["floor_us_beside"]))
    for record in records:
        record["floor_us"] = round(floor, 2)
        record["wall_floor_iterations"] = round(record["wall_s"] / (floor * 1e-6))
        record["cpu_floor_iterations"] = round(record["cpu_s"] / (floor * 1e-6))
        print(json.dumps(record), flush=True)
    if args.output != "-":
        Path(args.output).write_text("".join(json.dumps(r) + "\n" for r in records))
    shutil.rmtree(work)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
