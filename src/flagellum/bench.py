"""Speed benchmarks of the simulator: ``python -m flagellum.bench``.

For each filament size ``N`` (a rod of length 1 with touching spheres,
``ΔL = 1/N``, ``a = ΔL/2``), hydrodynamic model (RPY, RFT) and domain (free
space, wall at 1.5 L below the first segment), and for the default step and the
reference step ``μΔL⁴/K_B``, this measures

* µs per Broyden iteration (one residual, i.e. configuration + mobility assembly +
  one dense product, plus one application of the approximate inverse Jacobian),
  timed in a tight loop on a state from the run;
* the floor of that iteration: the bytes and flops of the dense (6N, 6N)
  mobility product alone;
* Broyden iterations per step, Jacobians per step and wall seconds per step over
  a window of steps after a warm-up;
* steps per beat and seconds per beat cycle (steps per beat × seconds per step);
* the speed-up of the default over the reference step, measured side by side.

Results are printed as a table and written as JSON (``--json``). These are
benchmarks, not tests: nothing here asserts a speed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from flagellum.config import SimulationConfig
from flagellum.simulation import build_stepper, initial_state
from flagellum.solver.control import FixedSteps


@dataclass
class Measurement:
    """One benchmark row."""

    segments: int
    model: str
    wall: bool
    tensors: str
    step_kind: str
    step: float
    steps_per_beat: float
    us_per_iteration: float
    us_mobility_product_floor: float
    iterations_per_step: float
    jacobians_per_step: float
    seconds_per_step: float
    seconds_per_beat: float
    window_steps: int


def bench_config(segments: int, model: str, wall: bool, tensors: str, step_kind: str,
                 S: float = 9.0, A: float = 15.0, k: float = 4 * math.pi) -> SimulationConfig:
    """The benchmark configuration of one case."""
    spacing = 1.0 / segments
    time_section: dict = {"beat_cycles": 1}
    if step_kind == "reference":
        time_section["dt"] = "reference"
    return SimulationConfig(
        filament={"segments": segments, "radius": spacing / 2, "spacing": spacing},
        fluid={"model": model, "tensors": tensors, **({"wall_height": 1.5} if wall else {})},
        driving={"S": [0, 0, S], "A": [0, 0, A], "k": [0, 0, k]},
        time=time_section,
    )


def _iteration_cost(stepper, state, repeats: int) -> float:
    """µs of one residual evaluation plus one inverse-Jacobian application."""
    r = stepper.residual
    n = stepper.rod.segments
    x = np.concatenate([state.positions[0], state.increments.ravel(),
                        state.constraint_forces.ravel()])
    f = np.empty(6 * n)
    g = np.empty(6 * n)
    inv = stepper.inverse
    r(x, out=f)
    if inv is not None:
        inv.apply(f, g)
    t0 = time.perf_counter()
    for _ in range(repeats):
        r(x, out=f)
        if inv is not None:
            inv.apply(f, g)
    return (time.perf_counter() - t0) / repeats * 1e6


def _product_floor(segments: int, repeats: int = 200) -> float:
    """µs of the dense (6N, 6N) mobility product alone (the per-iteration floor)."""
    m = np.random.default_rng(0).random((6 * segments, 6 * segments))
    v = np.ones(6 * segments)
    out = np.empty(6 * segments)
    np.dot(m, v, out=out)
    t0 = time.perf_counter()
    for _ in range(repeats):
        np.dot(m, v, out=out)
    return (time.perf_counter() - t0) / repeats * 1e6


def measure(cfg: SimulationConfig, warmup_steps: int, window_steps: int) -> Measurement:
    """Run ``warmup_steps`` then time ``window_steps`` of one configuration."""
    grid = FixedSteps.from_config(cfg)
    stepper = build_stepper(cfg)
    state = initial_state(cfg)
    for k in range(1, warmup_steps + 1):
        state, _ = stepper.advance(state, grid.time(k))
    iterations = jacobians = 0
    t0 = time.perf_counter()
    for k in range(warmup_steps + 1, warmup_steps + window_steps + 1):
        state, report = stepper.advance(state, grid.time(k))
        iterations += report.iterations
        jacobians += report.jacobians
    seconds = time.perf_counter() - t0
    per_step = seconds / window_steps
    spb = cfg.beat_period / grid.step
    n = cfg.filament.segments
    return Measurement(
        segments=n,
        model=cfg.fluid.model,
        wall=cfg.wall,
        tensors=cfg.fluid.tensors,
        step_kind="reference" if cfg.time.dt == "reference" else "default",
        step=grid.step,
        steps_per_beat=spb,
        us_per_iteration=_iteration_cost(stepper, state, 300 if n <= 100 else 50),
        us_mobility_product_floor=_product_floor(n),
        iterations_per_step=iterations / window_steps,
        jacobians_per_step=jacobians / window_steps,
        seconds_per_step=per_step,
        seconds_per_beat=per_step * spb,
        window_steps=window_steps,
    )


def machine() -> dict:
    """What the numbers were measured on."""
    info = {"python": sys.version.split()[0], "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "numpy": np.__version__}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return info


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    p = argparse.ArgumentParser(prog="python -m flagellum.bench",
                                description=__doc__.split("\n")[0])
    p.add_argument("--sizes", default="25,50,100,200",
                   help="comma-separated N (default: %(default)s)")
    p.add_argument("--models", default="rpy,rft", help="rpy and/or rft")
    p.add_argument("--domains", default="free,wall", help="free and/or wall")
    p.add_argument("--tensors", default="swan-brady", help="swan-brady and/or authors")
    p.add_argument("--beats", type=float, default=2.0,
                   help="beats timed at the default step, after one warm-up beat")
    p.add_argument("--reference-steps", type=int, default=100,
                   help="steps timed at the reference step, after 20 warm-up steps")
    p.add_argument("--json", default="benchmarks/results.json", help="where to write the JSON")
    args = p.parse_args(argv)
    rows: list[Measurement] = []
    header = (f"{'N':>4} {'model':>5} {'wall':>5} {'tensors':>10} {'step':>9} {'steps/beat':>11}"
              f" {'us/iter':>8} {'floor':>7} {'it/step':>8} {'jac/step':>8} {'s/beat':>9}")
    print(header)
    with threadpool_limits(limits=1, user_api="blas"):
        for n in [int(v) for v in args.sizes.split(",")]:
            for model in args.models.split(","):
                for domain in args.domains.split(","):
                    for tensors in args.tensors.split(","):
                        if model == "rft" and tensors != args.tensors.split(",")[0]:
                            continue  # tensors only change RPY
                        pair = []
                        for kind in ("default", "reference"):
                            cfg = bench_config(n, model, domain == "wall", tensors, kind)
                            grid = FixedSteps.from_config(cfg)
                            if kind == "default":
                                per_beat = round(cfg.beat_period / grid.step)
                                warm, window = per_beat, max(1, round(args.beats * per_beat))
                            else:
                                warm, window = 20, args.reference_steps
                            m = measure(cfg, warm, window)
                            rows.append(m)
                            pair.append(m)
                            print(f"{n:>4} {model:>5} {str(m.wall):>5} {tensors:>10} {kind:>9}"
                                  f" {m.steps_per_beat:>11.0f} {m.us_per_iteration:>8.1f}"
                                  f" {m.us_mobility_product_floor:>7.1f}"
                                  f" {m.iterations_per_step:>8.2f} {m.jacobians_per_step:>8.3f}"
                                  f" {m.seconds_per_beat:>9.3g}", flush=True)
                        print(f"     speed-up of default over reference step: "
                              f"{pair[1].seconds_per_beat / pair[0].seconds_per_beat:.1f}x")
    result = {"date": time.strftime("%Y-%m-%d"), "machine": machine(),
              "rows": [asdict(r) for r in rows]}
    if args.json:
        os.makedirs(os.path.dirname(args.json) or ".", exist_ok=True)
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=1)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
