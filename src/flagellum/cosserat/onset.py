"""Onset of spontaneous beating of the sliding-controlled rod (planar, local drag).

Two independent routes to the Hopf bifurcation of the quiescent straight rod:

* **continuum** (Camalet & Jülicher 2000's linear problem, in our conventions): small
  deflections ``h(s) e^{iωt}`` of the unsheared rod with ``f^a = χ̃ Δ``,
  ``Δ = a_t (h' − h'(0))`` and ``χ̃ = (β + iωγ)/(1 + iωα)`` obey

      h'''' + χ̄ h'' + i ω̄ h = 0,   χ̄ = a_t² L² χ̃ / K_B,   ω̄ = ω ζ⊥ L⁴ / K_B

  (``s`` in units of ``L``), with, at the free tip, ``h'' = 0`` and
  ``h''' + χ̄ (h'(1) − h'(0)) = 0``; at a free base (the swimming filament)
  ``h''' = 0`` and ``h'' = χ̄ (h(1) − h(0) − h'(0))`` (the basal body holds
  ``Δ(0) = Δ0`` and takes the motors' total moment); at a clamped base ``h = h' = 0``.
  :func:`characteristic` is the determinant of these four conditions on the four
  solutions (through ``Y(1) = e^A Y(0)``); :func:`continuum_onset` finds the value of
  one PID coefficient (the activity) and the frequency where it vanishes, in the
  dimensionless ``β̄ = a_t² L² β / K_B``, ``γ̄ = γ a_t²/(ζ⊥ L²)``, ``ᾱ = α K_B/(ζ⊥ L⁴)``.
* **discrete**: the eigenvalues of the Cosserat rod's own step map linearised about
  the straight rod (:func:`linear_rates`), from which :func:`discrete_onset` finds the
  activity where the leading complex pair crosses the imaginary axis.

Camalet & Jülicher's ``χ`` is, with their sign of the motor force, ``−χ̃`` (their
``f = −χ Δ`` and our ``f^a = χ̃ Δ`` act with opposite signs in the moment balance); their
``κ, a, ξ⊥`` are our ``K_B, a_t, ζ⊥``. See ``docs/reports/cosserat.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.linalg import expm
from scipy.optimize import fsolve

from flagellum.cosserat.solver import CosseratState, CosseratStepper
from flagellum.rod.cosserat import place, sliding_displacement

BOUNDARIES = ("free", "clamped")


def characteristic(chi: complex, omega: float, base: str) -> complex:
    """Determinant of the continuum boundary conditions; zero at a neutral mode.

    The state ``Y = (h, h', h'', h''')`` obeys ``Y' = A Y`` (the companion matrix of
    ``h'''' = −χ̄ h'' − iω̄ h``), so ``Y(1) = e^A Y(0)``; the four boundary conditions are
    linear in ``Y(0)`` (no degenerate exponential basis).

    Parameters
    ----------
    chi : complex
        ``χ̄`` (dimensionless response).
    omega : float
        ``ω̄`` (dimensionless angular frequency).
    base : {"free", "clamped"}
        Boundary condition at ``s = 0`` (the tip is always free).
    """
    if base not in BOUNDARIES:
        raise ValueError(f"base must be one of {BOUNDARIES}; got {base!r}")
    a = np.zeros((4, 4), dtype=complex)
    a[0, 1] = a[1, 2] = a[2, 3] = 1.0
    a[3, 0] = -1j * omega
    a[3, 2] = -chi
    e = expm(a)
    h, d1, d2, d3 = np.eye(4, dtype=complex)
    rows = [d2 @ e,                                          # h''(1) = 0
            (d3 + chi * d1) @ e - chi * d1]                  # force-free tip
    if base == "free":
        rows += [d3,                                         # force-free base
                 d2 - chi * (h @ e - h - d1)]                # moment balance at the base
    else:
        rows += [h, d1]                                      # h(0) = h'(0) = 0
    return complex(np.linalg.det(np.array(rows)))


def response(alpha: float, beta: float, gamma: float, omega: float) -> complex:
    """Dimensionless ``χ̄ = (β̄ + iω̄γ̄)/(1 + iω̄ᾱ)`` of the PID law at ``ω̄``."""
    return (beta + 1j * omega * gamma) / (1.0 + 1j * omega * alpha)


def continuum_onset(base: str, alpha: float, beta: float, gamma: float, vary: str,
                    guess: tuple[float, float]) -> tuple[float, float]:
    """Critical value of one PID coefficient, and the frequency, of the continuum problem.

    Parameters
    ----------
    base : {"free", "clamped"}
        Boundary condition at the base.
    alpha, beta, gamma : float
        ``ᾱ, β̄, γ̄`` (dimensionless; see the module docstring); the one named by
        ``vary`` is the unknown (its value here is ignored).
    vary : {"beta", "gamma"}
        Which coefficient is the activity.
    guess : (float, float)
        Starting ``(value, ω̄)``.

    Returns
    -------
    (float, float)
        The critical value and ``ω̄_c > 0``.

    Raises
    ------
    RuntimeError
        If the root finder does not converge.
    """
    if vary not in ("beta", "gamma"):
        raise ValueError(f"vary must be 'beta' or 'gamma'; got {vary!r}")

    def equations(p):
        value, w = p
        b, g = (value, gamma) if vary == "beta" else (beta, value)
        d = characteristic(response(alpha, b, g, w), w, base)
        return [d.real, d.imag]

    sol, _, ok, msg = fsolve(equations, guess, full_output=True, xtol=1e-12)
    if ok != 1 or sol[1] <= 0.0:
        raise RuntimeError(f"continuum onset not found from {guess}: {msg}")
    return float(sol[0]), float(sol[1])


def _state(first_y: float, angles: np.ndarray, tangent_angles: np.ndarray, force: np.ndarray,
           spacing: float, control) -> CosseratState:
    q1 = np.zeros((angles.size, 4))
    q1[:, 0], q1[:, 3] = np.cos(angles / 2), np.sin(angles / 2)
    q2 = np.zeros((tangent_angles.size, 4))
    q2[:, 0], q2[:, 3] = np.cos(tangent_angles / 2), np.sin(tangent_angles / 2)
    state = CosseratState.at_rest(np.array([0.0, first_y, 0.0]), q1, spacing, control)
    geom = place(np.array([0.0, first_y, 0.0]), q1, q2, spacing)
    state.tangent_quaternions = q2
    state.positions = geom.positions
    state.previous_positions = geom.positions.copy()
    state.earlier_positions = geom.positions.copy()
    if control is not None:
        state.sliding = sliding_displacement(geom, control.axoneme_diameter,
                                             control.basal_sliding)
        state.previous_sliding = state.sliding.copy()
    state.active_force = np.array(force, dtype=float)
    state.previous_active_force = state.active_force.copy()
    return state


def linear_rates(make_stepper: Callable[[], CosseratStepper], step: float,
                 epsilon: float = 1e-6) -> np.ndarray:
    """Eigenvalues ``λ`` (1/time) of the planar dynamics about the straight quiescent rod.

    The backward-Euler step map ``Φ`` of :class:`CosseratStepper` (every step from a state
    with no history is backward Euler) is differentiated by central differences in the
    in-plane state ``(y_1, θ_1 … θ_N, ψ_1 … ψ_{N−1}, f^a_1 … f^a_N)`` (frame and tangent
    angles about ``e_z``); a linear system's map has eigenvalues ``μ = 1/(1 − λ h)``, so
    ``λ = (1 − 1/μ)/h`` exactly. Sorted by decreasing real part.

    Parameters
    ----------
    make_stepper : callable
        Returns a fresh stepper (its control, hydrodynamics and clamp set).
    step : float
        ``h`` (time).
    epsilon : float
        Perturbation size (rad, length and force/length alike).
    """
    stepper = make_stepper()
    n = stepper.rod.segments
    dl = stepper.rod.spacing
    control = stepper.residual.control
    size = 3 * n
    if stepper.residual.clamp is not None:
        stepper.residual.clamp_base(_state(0.0, np.zeros(n), np.zeros(n - 1), np.zeros(n), dl,
                                           control), *stepper.residual.clamp[:2])

    def unpack(p):
        return p[0], p[1:n + 1], p[n + 1:2 * n], p[2 * n:]

    def flow(p):
        y, th, ps, f = unpack(p)
        new, _ = stepper.advance(_state(y, th, ps, f, dl, control), step)
        ang = 2.0 * np.arctan2(new.quaternions[:, 3], new.quaternions[:, 0])
        tan = 2.0 * np.arctan2(new.tangent_quaternions[:, 3], new.tangent_quaternions[:, 0])
        return np.concatenate([[new.positions[0, 1]], ang, tan, new.active_force])

    jac = np.empty((size, size))
    for i in range(size):
        p = np.zeros(size)
        p[i] = epsilon
        jac[:, i] = (flow(p) - flow(-p)) / (2 * epsilon)
    mu = np.linalg.eigvals(jac)
    mu = mu[np.abs(mu) > 1e-9]
    lam = (1.0 - 1.0 / mu) / step
    return lam[np.argsort(-lam.real)]


def leading_oscillation(rates: np.ndarray) -> complex | None:
    """The eigenvalue of largest real part among the complex ones (None if all are real)."""
    scale = max(1.0, float(np.abs(rates).max()))
    osc = rates[np.abs(rates.imag) > 1e-9 * scale]
    if osc.size == 0:
        return None
    return complex(osc[np.argmax(osc.real)])


def discrete_onset(rate_at: Callable[[float], complex], low: float, high: float,
                   tolerance: float = 1e-3) -> tuple[float, float]:
    """Bisect the activity ``p`` in ``[low, high]`` where ``Re λ(p)`` changes sign.

    Parameters
    ----------
    rate_at : callable
        ``p ↦`` the leading oscillatory eigenvalue (:func:`leading_oscillation`).
    low, high : float
        A bracket: ``Re λ`` of opposite signs at its ends.
    tolerance : float
        Relative width of the final bracket.

    Returns
    -------
    (float, float)
        ``p_c`` and ``|Im λ|`` there (the angular frequency at onset).
    """
    a, b = low, high
    ra, rb = rate_at(a), rate_at(b)
    if ra.real * rb.real > 0.0:
        raise ValueError(f"no sign change of Re λ between {low} and {high}: "
                         f"{ra.real:.4g}, {rb.real:.4g}")
    while abs(b - a) > tolerance * max(abs(a), abs(b)):
        m = 0.5 * (a + b)
        rm = rate_at(m)
        if rm.real * ra.real > 0.0:
            a, ra = m, rm
        else:
            b, rb = m, rm
    # linear interpolation of the crossing inside the final bracket
    w = ra.real / (ra.real - rb.real)
    # (either member of the conjugate pair may be reported: interpolate |Im λ|)
    return a + w * (b - a), abs(ra.imag) + w * (abs(rb.imag) - abs(ra.imag))


def rft_normal_drag(radius: float, length: float, viscosity: float) -> float:
    """``ζ⊥ = 4πμ / (ln(0.09 L/a) + 1/2)`` (force·time/length²), free-space RFT per length."""
    return 4.0 * math.pi * viscosity / (math.log(0.09 * length / radius) + 0.5)
