"""One point of the stability map: the planar beat, its Floquet multipliers, the thesis's measure.

:func:`stability_point` returns the JSON dictionary of ``flagellum stability --json`` (so that
a sweep can call it for every point of a map).
"""

from __future__ import annotations

import time

import numpy as np

from flagellum.blas_threads import one_blas_thread
from flagellum.config import ConfigError, SimulationConfig
from flagellum.planar.model import planar_rod
from flagellum.planar.orbit import periodic_orbit
from flagellum.stability.floquet import FloquetSpectrum, Monodromy, floquet_spectrum, monodromy
from flagellum.stability.linear import strain_matrix

#: multipliers reported in ``multipliers`` (the leading few)
REPORTED = 6


def thesis_perturbation(rod, angle: np.ndarray, epsilon: float = 1e-3,
                        seed: int | None = 0) -> np.ndarray:
    """The thesis's initial perturbation (section 5.3) as an out-of-plane state (2N + 1,).

    ``δΩ1(s_j) = δΩ2(s_j) = ε [sin(πs_j/L) + sin(2πs_j/L) + sin(4πs_j/L) + g]`` at the joints
    ``s_j = j ΔL``, ``g`` one number uniform in ``[−0.5, 0.5]`` from
    ``numpy.random.default_rng(seed)``; the rotations ``(α, β)`` that give these strains
    with the least 2-norm (the strains fix them up to a rigid rotation), ``z_1 = 0``.
    """
    n = rod.segments
    s = rod.spacing * np.arange(1, n) / rod.length
    g = np.random.default_rng(seed).uniform(-0.5, 0.5)
    profile = epsilon * (np.sin(np.pi * s) + np.sin(2 * np.pi * s) + np.sin(4 * np.pi * s) + g)
    target = np.concatenate([profile, profile]) / rod.length
    y, *_ = np.linalg.lstsq(strain_matrix(rod, angle), target, rcond=None)
    return y


def norm_history(orbit, mono: Monodromy, y0: np.ndarray, beats: int) -> tuple[np.ndarray, ...]:
    """L² norms of ``δΩ1`` and ``δΩ2`` over ``beats`` periods from ``y0`` at ``t0``.

    Returns
    -------
    time : ndarray, shape (beats K + 1,)
        In periods from ``t0``.
    norm1, norm2 : ndarray, shape (beats K + 1,)
        ``‖δΩ_i‖ = (Σ_j δΩ_i(s_j)² ΔL)^{1/2}`` (1/length^{1/2}).
    """
    rod = orbit.rod
    n = rod.segments
    k = mono.times.size - 1
    maps = [strain_matrix(rod, orbit.state(t).angle) for t in mono.times[:-1]]
    y = y0.copy()
    times, n1, n2 = [], [], []
    for b in range(beats):
        for i in range(k):
            om = maps[i] @ (mono.fundamental[i] @ y)
            times.append(b + i / k)
            n1.append(np.sqrt(np.sum(om[:n - 1] ** 2) * rod.spacing))
            n2.append(np.sqrt(np.sum(om[n - 1:] ** 2) * rod.spacing))
        y = mono.matrix @ y
    om = maps[0] @ y
    times.append(float(beats))
    n1.append(np.sqrt(np.sum(om[:n - 1] ** 2) * rod.spacing))
    n2.append(np.sqrt(np.sum(om[n - 1:] ** 2) * rod.spacing))
    return np.array(times), np.array(n1), np.array(n2)


def _modulus_list(values: np.ndarray) -> list[float]:
    return [float(abs(v)) for v in values]


def stability_point(cfg: SimulationConfig, beats: int = 5, steps: int = 200,
                    seed: int | None = 0, details: bool = False) -> dict | tuple:
    """Linear out-of-plane stability of the planar beat of a configuration.

    Parameters
    ----------
    cfg : SimulationConfig
        Filament, fluid (``model = "rft"`` or ``"rpy"``, free space) and driving (along
        ``d3``, ``S > 0``).
    beats : int, default 5
        Beats over which the thesis's norm growth is measured (≥ 1).
    steps : int, default 200
        Radau IIA steps per period for the monodromy matrix.
    seed : int or None, default 0
        Seed of the random offset ``g`` of the thesis's perturbation.
    details : bool, default False
        Also return the orbit, the monodromy and the spectrum (for figures).

    Returns
    -------
    dict
        ``S``, ``A``, ``k``, ``model``, ``tensors``, ``period``, ``leading_multiplier``,
        ``leading_multiplier_complex`` ([re, im]), ``growth_rate_per_beat`` (``ln`` of the
        leading modulus), ``stable``, ``multipliers``, ``rigid_body_multipliers``,
        ``growth``, ``growth_omega1``, ``growth_omega2``, ``beats``, ``normal_drag``,
        ``rotational_drag``, ``periodicity``, ``rigid_leakage``, ``net_rotation``,
        ``steps_per_period``, ``seconds``. With ``details`` a tuple
        ``(dict, orbit, monodromy, spectrum, (times, norm1, norm2))``.

    Raises
    ------
    ConfigError
        For settings the planar model cannot take (see :func:`flagellum.planar.planar_rod`),
        ``S = 0``, ``beats < 1`` or ``steps < 1``.
    """
    if int(beats) != beats or beats < 1:
        raise ConfigError(f"beats must be a whole number >= 1; got {beats!r}.", "beats")
    if int(steps) != steps or steps < 1:
        raise ConfigError(f"steps must be a whole number >= 1; got {steps!r}.", "steps")
    if not float(cfg.driving.S[2]) > 0.0:
        raise ConfigError("[driving] S: the driving along d3 needs S > 0 (the beat's period "
                          f"is 2π/ω); got S = {cfg.driving.S[2]!r}.", "[driving] S")
    started = time.perf_counter()
    one_blas_thread()  # the whole point, so its digits never depend on the executor
    rod = planar_rod(cfg)
    orbit = periodic_orbit(rod)
    mono = monodromy(orbit, int(steps))
    spec: FloquetSpectrum = floquet_spectrum(orbit, mono)
    y0 = thesis_perturbation(rod, orbit.state(orbit.start).angle, seed=seed)
    hist = norm_history(orbit, mono, y0, int(beats))
    _, n1, n2 = hist
    both = np.hypot(n1, n2)
    lead = spec.leading
    out = {
        "S": float(cfg.driving.S[2]),
        "A": float(cfg.driving.A[2]),
        "k": float(cfg.driving.k[2]),
        "model": cfg.fluid.model,
        "tensors": cfg.fluid.tensors,
        "period": rod.period,
        "leading_multiplier": abs(lead),
        "leading_multiplier_complex": [lead.real, lead.imag],
        "growth_rate_per_beat": float(np.log(abs(lead))),
        "stable": bool(abs(lead) < 1.0),
        "multipliers": _modulus_list(spec.multipliers[:REPORTED]),
        "rigid_body_multipliers": _modulus_list(spec.rigid_multipliers),
        "growth": float(both[-1] / both[0]),
        "growth_omega1": float(n1[-1] / n1[0]),
        "growth_omega2": float(n2[-1] / n2[0]),
        "beats": int(beats),
        "normal_drag": rod.normal_drag,
        "rotational_drag": rod.rotational_drag,
        "periodicity": orbit.periodicity,
        "rigid_leakage": spec.leakage,
        "net_rotation": orbit.rotation,
        "steps_per_period": int(steps),
        "seconds": time.perf_counter() - started,
    }
    if details:
        return out, orbit, mono, spec, hist
    return out
