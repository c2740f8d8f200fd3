"""Cost of one point of the linear stability analysis, and of its parts.

    python benchmarks/stability_speed.py            # S = 15, A = 20, k = 4π, N = 50, RFT

Times, in one process with BLAS on one thread: the planar right-hand side (one constraint
solve), the out-of-plane operator J(t) as a matrix, one Radau IIA step of the monodromy,
the periodic planar orbit, the monodromy (200 steps), and the whole ``stability_point``;
and, as the floor in the same run, the dense LU factorisation and solve that one Radau IIA
step cannot avoid (a 3(2N+1) square system with 2N+1 right-hand sides). Prints JSON (CPU
seconds by ``time.process_time`` and wall seconds) and writes it to
``benchmarks/stability_speed.json`` (rewritten in place).
"""

from __future__ import annotations

import json
import math
import platform
import time
from pathlib import Path

import numpy as np
from scipy.linalg import lu_factor, lu_solve
from threadpoolctl import threadpool_limits

#: The benchmark's one current result file.
OUTPUT = Path(__file__).resolve().with_name("stability_speed.json")


def timed(fn, repeat: int, warm: bool = True) -> dict:
    if warm:
        fn()
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(repeat):
        fn()
    return {"wall_s": (time.perf_counter() - w0) / repeat,
            "cpu_s": (time.process_time() - c0) / repeat}


def main() -> None:
    from flagellum import SimulationConfig
    from flagellum.planar import periodic_orbit, planar_rod
    from flagellum.stability import OutOfPlaneOperator, stability_point
    from flagellum.stability.floquet import _radau_step, monodromy

    cfg = SimulationConfig(fluid={"model": "rft"},
                           driving={"S": [0, 0, 15], "A": [0, 0, 20], "k": [0, 0, 4 * math.pi]})
    rod = planar_rod(cfg)
    n = rod.segments
    size = 2 * n + 1
    out = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "machine": platform.processor() or platform.machine(), "segments": n}
    with threadpool_limits(limits=1, user_api="blas"):
        rng = np.random.default_rng(0)
        block = rng.normal(size=(3 * size, 3 * size)) + 3 * size * np.eye(3 * size)
        rhs = rng.normal(size=(3 * size, size))
        out["floor_lu_solve"] = timed(lambda: lu_solve(lu_factor(block), rhs), 50)
        y = np.concatenate([[0, 0], 0.5 * np.sin(np.linspace(0, 4 * np.pi, n))])
        out["planar_rate"] = timed(lambda: rod.rate(0.0, y), 500)
        op = OutOfPlaneOperator(rod)
        state = rod.state(0.0, y)
        out["operator_matrix"] = timed(lambda: op.matrix(state), 100)
        orbit_t = time.perf_counter()
        c0 = time.process_time()
        orbit = periodic_orbit(rod)
        out["periodic_orbit"] = {"wall_s": time.perf_counter() - orbit_t,
                                 "cpu_s": time.process_time() - c0,
                                 "rhs_evaluations": orbit.evaluations}
        eye = np.eye(size)
        work = np.empty((3 * size, 3 * size))
        res = np.empty((size, size))
        h = orbit.period / 200
        out["radau_step"] = timed(lambda: _radau_step(op, orbit, orbit.start, h, eye, eye, work,
                                                      res), 20)
        out["monodromy_200"] = timed(lambda: monodromy(orbit, 200), 1, warm=False)
    out["stability_point"] = timed(lambda: stability_point(cfg), 1, warm=False)
    floor = out["floor_lu_solve"]["cpu_s"]
    out["radau_step_over_floor"] = out["radau_step"]["cpu_s"] / floor
    print(json.dumps(out, indent=1))
    OUTPUT.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
