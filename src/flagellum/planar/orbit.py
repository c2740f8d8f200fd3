"""The periodic planar beat: integrate the planar rod from the straight shape to its periodic beat.

The driving is periodic with period ``T = 2π/ω``; after the start-up the shape repeats
every period while the whole filament swims (and may turn) in the plane, so the beat is
periodic up to an in-plane rigid motion. :func:`periodic_orbit` integrates with
SciPy's implicit Radau IIA method (the system is stiff, see :mod:`flagellum.planar.model`),
finds the periodic shape as a fixed point of the period map, and reports how far the
returned period is from repeating (``periodicity``: the largest change of the joint
curvature over the period relative to its largest value).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from flagellum.planar.model import PlanarRod, PlanarState


@dataclass
class PeriodicOrbit:
    """One period of the planar beat, ``t0 ≤ t ≤ t0 + T``.

    Attributes
    ----------
    rod : PlanarRod
        The model.
    start : float
        ``t0`` (time): a whole number of periods, where the driving has its phase at 0.
    period : float
        ``T`` (time).
    solution : object
        SciPy dense output over the period: ``solution(t)`` → ``y`` (N + 2,).
    periodicity : float
        ``max |Ω3(t0 + T) − Ω3(t0)| / max |Ω3(t0)|`` (dimensionless).
    rotation : float
        Net in-plane rotation of the filament over the period (rad, mean tangent angle).
    evaluations : int
        Right-hand-side evaluations the integration took.
    """

    rod: PlanarRod
    start: float
    period: float
    solution: object
    periodicity: float
    rotation: float
    evaluations: int

    def state(self, time: float) -> PlanarState:
        """The planar state (with its forces) at ``time`` within the period."""
        return self.rod.state(time, self.solution(time))

    def frames(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """``count`` equally spaced times over the period and the centres there.

        Returns
        -------
        times : ndarray, shape (count,)
        positions : ndarray, shape (count, N, 3)
            Robot-arm centres, ``z = 0`` (length).
        """
        times = self.start + self.period * np.arange(count) / count
        pos = np.zeros((count, self.rod.segments, 3))
        for i, t in enumerate(times):
            y = self.solution(t)
            pos[i, :, :2] = self.rod.positions(y[:2], y[2:])
        return times, pos


def _integrate(rod: PlanarRod, t0: float, t1: float, y0: np.ndarray, rtol: float,
               dense: bool):
    scale = rod.length
    atol = np.concatenate([np.full(2, 1e-3 * rtol * scale), np.full(rod.segments, 1e-3 * rtol)])
    # SciPy's finite-difference Jacobian overflows harmlessly while it adapts its increments
    with np.errstate(over="ignore"):
        sol = solve_ivp(rod.rate, (t0, t1), y0, method="Radau", rtol=rtol, atol=atol,
                        dense_output=dense)
    if not sol.success:
        raise RuntimeError(f"the planar integration failed at t = {sol.t[-1]:.6g}: {sol.message}")
    return sol


def _shape(y: np.ndarray) -> np.ndarray:
    """Tangent angles less their mean: the shape, free of in-plane rotation (N,)."""
    return y[2:] - np.mean(y[2:])


def periodic_orbit(rod: PlanarRod, settle: int = 4, rtol: float = 1e-8, tolerance: float = 1e-7,
                   max_periods: int = 60) -> PeriodicOrbit:
    """The periodic planar beat of the rod, found from the straight shape at ``t = 0``.

    After ``settle`` periods from the straight rod, the fixed point of the period map on
    the shape (the tangent angles less their mean: positions and orientation do not enter
    the dynamics of local drag) is found by Anderson-accelerated iteration (memory 6):
    the start-up decays in the slowest bending modes, by only about 1 % a beat at
    ``S = 15``, which plain iteration would need hundreds of periods to remove.

    Parameters
    ----------
    rod : PlanarRod
        The model (its driving sets the period).
    settle : int, default 4
        Periods integrated from the straight rod before the acceleration starts.
    rtol : float, default 1e-8
        Relative tolerance of the integrator (absolute: ``1e-3 rtol`` in rad and ``L``).
    tolerance : float, default 1e-7
        Stop when the shape changes over a period by less than this (rad, largest angle).
    max_periods : int, default 60
        Most periods integrated in all.

    Returns
    -------
    PeriodicOrbit
        ``periodicity`` says how far the returned period is from repeating.
    """
    if settle < 0:
        raise ValueError(f"settle must be >= 0 periods; got {settle!r}")
    period = rod.period
    n = rod.segments
    evaluations = 0
    y = np.zeros(n + 2)
    periods = 0
    if settle > 0:
        sol = _integrate(rod, 0.0, settle * period, y, rtol, dense=False)
        y = sol.y[:, -1]
        evaluations += sol.nfev
        periods += settle

    def step(x: np.ndarray) -> np.ndarray:
        nonlocal evaluations, periods
        y0 = np.concatenate([[0.0, 0.0], x])
        sol = _integrate(rod, 0.0, period, y0, rtol, dense=False)
        evaluations += sol.nfev
        periods += 1
        return _shape(sol.y[:, -1])

    x = _shape(y)
    xs: list[np.ndarray] = []
    gs: list[np.ndarray] = []
    memory = 6
    while periods < max_periods:
        g = step(x) - x
        if np.max(np.abs(g)) < tolerance:
            break
        xs.append(x.copy())
        gs.append(g.copy())
        if len(xs) > memory + 1:
            xs.pop(0)
            gs.pop(0)
        if len(xs) > 1:
            dx = np.stack([xs[i + 1] - xs[i] for i in range(len(xs) - 1)], axis=1)
            dg = np.stack([gs[i + 1] - gs[i] for i in range(len(gs) - 1)], axis=1)
            gamma = np.linalg.lstsq(dg, g, rcond=None)[0]
            x = x + g - (dx + dg) @ gamma
        else:
            x = x + g
        x = x - np.mean(x)
    y0 = np.concatenate([[0.0, 0.0], x])
    t0 = 0.0
    sol = _integrate(rod, t0, t0 + period, y0, rtol, dense=True)
    evaluations += sol.nfev
    end = sol.y[:, -1]
    k0 = rod.curvature(y0[2:])
    k1 = rod.curvature(end[2:])
    periodicity = float(np.max(np.abs(k1 - k0)) / max(np.max(np.abs(k0)), 1e-300))
    rotation = float(np.mean(end[2:]) - np.mean(y0[2:]))
    return PeriodicOrbit(rod, t0, period, sol.sol, periodicity, rotation, evaluations)
