"""The sliding-controlled axoneme: the PID law of thesis eq. 8.15, discretised in time.

``f^a + α ∂f^a/∂t = β Δ + γ ∂Δ/∂t`` (plus an optional constant ``f0`` and an optional
saturation ``− κ3 Δ³``) at every segment, with the sliding displacement ``Δ`` of
:func:`flagellum.rod.cosserat.sliding_displacement`. The time derivatives use the
same multistep formula as the rod (backward Euler on the first step, variable-step
BDF2 after it): ``ẋ ≈ (x − a₁ x(t) − a₂ x(t−h'))/(β h)``,
so the new force is an explicit function of the new sliding and the history,

    f^a = [f0 + β Δ + γ D(Δ) − κ3 Δ³ + (α/βh)(a₁ f^a(t) + a₂ f^a(t−h'))] / (1 + α/βh),

and the feedback adds no unknowns to the step. In a periodic state of small sliding
``f̃^a = [(β + iωγ)/(1 + iωα)] Δ̃`` (the thesis's Fourier form; ``e^{iωt}``).

The cubic term is the normal form of a supercritical Hopf bifurcation (Camalet &
Jülicher 2000's ``Δ³`` saturation of the motors' response): in this sign convention a
positive response ``β + iωγ`` is the active one (the rod buckles at ``β̄ = π²/4``,
:mod:`flagellum.cosserat.onset`), and ``− κ3 Δ³`` with ``κ3 ≥ 0`` lowers the effective
proportional gain to ``β − (3/4) κ3 |Δ̂|²`` for a sliding of amplitude ``|Δ̂|`` (first
harmonic), so the growth above onset stops at a finite amplitude. It vanishes to
first order about the straight rod (``Δ = 0``): the onset is that of the linear law.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagellum.solver.residual import StepCoefficients


@dataclass(frozen=True)
class SlidingControl:
    """PID coefficients of eq. 8.15 and the axoneme's geometry.

    Attributes
    ----------
    alpha : float
        ``α`` (time), ≥ 0: the force's relaxation time.
    beta : float
        ``β`` (force / length²): proportional gain (force per length per unit sliding).
        In this sign convention a *positive* ``β`` is the active one (the straight rod
        buckles at ``β̄ = a_t² L² β/K_B = π²/4``, :mod:`flagellum.cosserat.onset`): it is
        minus Camalet & Jülicher (2000)'s softening motor response ``χ``, whose motor
        force enters the moment balance with the opposite sign; passive inter-doublet
        elasticity is a negative contribution here.
    gamma : float
        ``γ`` (force · time / length²): differential gain.
    axoneme_diameter : float
        ``a_t`` (length), > 0: the distance between the two doublets.
    basal_sliding : float
        ``Δ0`` (length): sliding at the base.
    prescribed_force : float
        ``f0`` (force / length): a constant motor force added to the law,
        ``f^a + α ḟ^a = f0 + β Δ + γ Δ̇`` (with ``α = β = γ = 0``: the feedback off and
        a prescribed, uniform sliding force).
    cubic_gain : float
        ``κ3`` (force / length⁴), ≥ 0: the saturation, ``f^a + α ḟ^a = f0 + β Δ + γ Δ̇
        − κ3 Δ³``; 0 (default) is the linear law, computed exactly as without the term.
    """

    alpha: float
    beta: float
    gamma: float
    axoneme_diameter: float
    basal_sliding: float = 0.0
    prescribed_force: float = 0.0
    cubic_gain: float = 0.0

    def __post_init__(self) -> None:
        for name in ("alpha", "beta", "gamma", "axoneme_diameter", "basal_sliding",
                     "prescribed_force", "cubic_gain"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite; got {getattr(self, name)!r}")
        if self.alpha < 0.0:
            raise ValueError(
                f"alpha (the force's relaxation time) must be >= 0; got {self.alpha!r}")
        if self.cubic_gain < 0.0:
            raise ValueError("cubic_gain (κ3 of the saturation − κ3 Δ³, force / length⁴) must "
                             f"be >= 0; got {self.cubic_gain!r}")
        if not self.axoneme_diameter > 0.0:
            raise ValueError(
                f"axoneme_diameter must be > 0 (length); got {self.axoneme_diameter!r}")

    def response(self, angular_frequency: float) -> complex:
        """``f̃^a / Δ̃ = (β + iωγ)/(1 + iωα)`` at angular frequency ``ω`` (force / length²):
        the linear response (about ``Δ = 0``, where the cubic term has no first order)."""
        w = angular_frequency
        return (self.beta + 1j * w * self.gamma) / (1.0 + 1j * w * self.alpha)

    def rest_force(self, sliding: np.ndarray) -> np.ndarray:
        """The steady force ``f0 + β Δ − κ3 Δ³`` (N,) of a sliding that does not change
        (force / length; ``sliding`` (N,) in length)."""
        sliding = np.asarray(sliding, dtype=float)
        return self.saturated(self.prescribed_force + self.beta * sliding, sliding)

    def saturated(self, drive: np.ndarray, sliding: np.ndarray) -> np.ndarray:
        """``drive − κ3 Δ³`` (N,) (force / length); ``drive`` itself when ``κ3 = 0``.

        Parameters
        ----------
        drive : ndarray, shape (N,)
            The linear law's right-hand side (force / length).
        sliding : ndarray, shape (N,)
            ``Δ`` (length).
        """
        if self.cubic_gain == 0.0:  # the linear law, bit for bit
            return drive
        return drive - self.cubic_gain * sliding**3

    def force(self, sliding: np.ndarray, old_sliding: np.ndarray, older_sliding: np.ndarray,
              old_force: np.ndarray, older_force: np.ndarray,
              coefficients: StepCoefficients) -> np.ndarray:
        """The active force ``f^a`` (N,) at the end of a step (force / length).

        Parameters
        ----------
        sliding : ndarray, shape (N,)
            ``Δ`` at the end of the step (length).
        old_sliding, older_sliding : ndarray, shape (N,)
            ``Δ`` at the start of the step and one step before (length).
        old_force, older_force : ndarray, shape (N,)
            ``f^a`` at the same two times.
        coefficients : StepCoefficients
            The step's multistep coefficients.
        """
        c = coefficients
        bh = c.beta * c.step
        rate = (sliding - c.a1 * old_sliding - c.a2 * older_sliding) / bh
        memory = (self.alpha / bh) * (c.a1 * old_force + c.a2 * older_force)
        drive = self.saturated(self.prescribed_force + self.beta * sliding + self.gamma * rate,
                               sliding)
        return (drive + memory) / (1.0 + self.alpha / bh)
