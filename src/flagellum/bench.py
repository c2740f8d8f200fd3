"""Speed benchmarks of the simulator: ``python -m flagellum.bench``.

For each filament size ``N`` (a rod of length 1 with touching spheres,
``ΔL = 1/N``, ``a = ΔL/2``), hydrodynamic model (RPY, RFT) and domain (free
space, wall at 1.5 L below the first segment), and for the default step and the
reference step ``μΔL⁴/K_B``, this measures

* µs per Broyden iteration (one residual, i.e. configuration + mobility assembly +
  one dense product, plus one application of the approximate inverse Jacobian),
  timed in a tight loop on a state from the run;
* the floor kernel, timed in the same process: the compiled assembly of the
  N-segment free-space RPY mobility plus one (6N, 6N) product with it, nothing
  else (:func:`floor_kernel`); every cost is also reported as a multiple of it
  (µs per iteration / floor, and seconds per 100 beats / floor, i.e. the cost of
  100 beats in floor iterations), which does not depend on the machine;
* Broyden iterations per step, Jacobians per step and wall seconds per step over
  a window of steps after a warm-up;
* steps per beat and seconds per beat cycle (steps per beat × seconds per step);
* the speed-up of the default over the reference step, measured side by side.

Results are printed as a table and written as JSON to ``--output PATH`` (nothing is
written without it). These are benchmarks, not tests: nothing here asserts a speed.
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

import numba
import numpy as np

from flagellum.blas_threads import one_blas_thread
from flagellum.config import SimulationConfig
from flagellum.hydro.rpy import fill_free_space
from flagellum.problem import build_stepper, initial_state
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
    us_floor: float
    iteration_over_floor: float
    floor_iterations_per_100_beats: float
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


def best_time_us(run, repeats: int, samples: int) -> float:
    """µs per call of ``run(k)`` (which makes ``k`` calls): the minimum over ``samples``
    timings of ``repeats`` calls each, after one warm-up call (the least disturbed by other
    load)."""
    run(1)
    best = math.inf
    for _ in range(samples):
        t0 = time.perf_counter()
        run(repeats)
        best = min(best, (time.perf_counter() - t0) / repeats * 1e6)
    return best


def _iteration_cost(stepper, state, repeats: int, samples: int = 5) -> float:
    """µs of one residual evaluation plus one inverse-Jacobian application (min of samples).

    Timed as the stepper runs them: inside the compiled kernel when it has one
    (``stepper.compiled``), else through the Python residual and ``InverseJacobian.apply``.
    """
    r = stepper.residual
    n = stepper.rod.segments
    x = np.concatenate([state.positions[0], state.increments.ravel(),
                        state.constraint_forces.ravel()])
    inv = stepper.inverse
    compiled = getattr(stepper, "compiled", None)
    if compiled is not None and inv is not None:
        def run(k: int) -> None:
            compiled.time_iterations(x, inv, k)
    else:
        f = np.empty(6 * n)
        g = np.empty(6 * n)

        def run(k: int) -> None:
            for _ in range(k):
                r(x, out=f)
                if inv is not None:
                    inv.apply(f, g)
    return best_time_us(run, repeats, samples)


def _product_floor(segments: int, repeats: int = 200) -> float:
    """µs of the dense (6N, 6N) mobility product alone (BLAS ``dgemv``)."""
    m = np.random.default_rng(0).random((6 * segments, 6 * segments))
    v = np.ones(6 * segments)
    out = np.empty(6 * segments)
    np.dot(m, v, out=out)
    t0 = time.perf_counter()
    for _ in range(repeats):
        np.dot(m, v, out=out)
    return (time.perf_counter() - t0) / repeats * 1e6


@numba.njit(cache=True)
def _floor_loop(positions: np.ndarray, radius: float, force_torque: np.ndarray,
                matrix: np.ndarray, velocities: np.ndarray, repeats: int) -> None:
    """``repeats`` times: assemble the free-space RPY mobility, then ``v = M F`` (compiled)."""
    for _ in range(repeats):
        fill_free_space(positions, radius, 1.0, False, matrix)
        velocities[:] = np.dot(matrix, force_torque)


def floor_kernel(segments: int, repeats: int = 200, samples: int = 5) -> float:
    """µs of the floor kernel: compiled N-segment RPY mobility assembly plus one product.

    A straight filament of ``segments`` touching spheres (``ΔL = 1/N``, ``a = ΔL/2``),
    its free-space RPY mobility (6N, 6N) assembled by the simulator's own kernel and
    multiplied by one force-torque vector (6N,), nothing else. The minimum over
    ``samples`` timings of ``repeats`` calls each (the least disturbed by other load).

    Parameters
    ----------
    segments : int
        N.
    repeats, samples : int
        Calls per timing and timings.

    Returns
    -------
    float
        µs per call.
    """
    spacing = 1.0 / segments
    positions = np.zeros((segments, 3))
    positions[:, 0] = spacing * np.arange(segments)
    force_torque = np.random.default_rng(0).standard_normal(6 * segments)
    matrix = np.empty((6 * segments, 6 * segments))
    velocities = np.empty(6 * segments)
    return best_time_us(
        lambda k: _floor_loop(positions, spacing / 2, force_torque, matrix, velocities, k),
        repeats, samples)


def measure(cfg: SimulationConfig, warmup_steps: int, window_steps: int,
            floor_us: float | None = None) -> Measurement:
    """Run ``warmup_steps`` then time ``window_steps`` of one configuration.

    ``floor_us`` is the floor kernel's µs at this N (timed now when not given).
    """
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
    spb = cfg.beat_period / grid.dt
    n = cfg.filament.segments
    floor = floor_kernel(n) if floor_us is None else floor_us
    us_iteration = _iteration_cost(stepper, state, 300 if n <= 100 else 50)
    return Measurement(
        segments=n,
        model=cfg.fluid.model,
        wall=cfg.wall,
        tensors=cfg.fluid.tensors,
        step_kind="reference" if cfg.time.dt == "reference" else "default",
        step=grid.dt,
        steps_per_beat=spb,
        us_per_iteration=us_iteration,
        us_mobility_product_floor=_product_floor(n),
        us_floor=floor,
        iteration_over_floor=us_iteration / floor,
        floor_iterations_per_100_beats=100.0 * per_step * spb / (floor * 1e-6),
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
    p.add_argument("--output", metavar="PATH", default=None,
                   help="write the JSON here (default: print only, write nothing)")
    args = p.parse_args(argv)
    rows: list[Measurement] = []
    header = (f"{'N':>4} {'model':>5} {'wall':>5} {'tensors':>10} {'step':>9} {'steps/beat':>11}"
              f" {'us/iter':>8} {'floor':>7} {'iter/fl':>7} {'it/step':>8} {'jac/step':>8}"
              f" {'s/beat':>9} {'100b/fl':>9}")
    print(header)
    one_blas_thread()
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
                            per_beat = round(cfg.beat_period / grid.dt)
                            warm, window = per_beat, max(1, round(args.beats * per_beat))
                        else:
                            warm, window = 20, args.reference_steps
                        m = measure(cfg, warm, window)
                        rows.append(m)
                        pair.append(m)
                        print(f"{n:>4} {model:>5} {str(m.wall):>5} {tensors:>10} {kind:>9}"
                              f" {m.steps_per_beat:>11.0f} {m.us_per_iteration:>8.1f}"
                              f" {m.us_floor:>7.1f} {m.iteration_over_floor:>7.2f}"
                              f" {m.iterations_per_step:>8.2f} {m.jacobians_per_step:>8.3f}"
                              f" {m.seconds_per_beat:>9.3g}"
                              f" {m.floor_iterations_per_100_beats:>9.3g}", flush=True)
                    print(f"     speed-up of default over reference step: "
                          f"{pair[1].seconds_per_beat / pair[0].seconds_per_beat:.1f}x")
    result = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": machine(),
              "load_average": os.getloadavg()[0], "rows": [asdict(r) for r in rows]}
    if args.output:
        os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
        with open(args.output, "w") as fh:
            json.dump(result, fh, indent=1)
        print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
