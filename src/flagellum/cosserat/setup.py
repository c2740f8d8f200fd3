"""The Cosserat rod of a configuration: its stepper and its starting state.

Used by :mod:`flagellum.simulation` when ``[filament] model = "cosserat"``; the rod,
hydrodynamics and driving are built there exactly as for the Kirchhoff rod.
"""

from __future__ import annotations

import numpy as np

from flagellum.config import SimulationConfig
from flagellum.cosserat.axoneme import SlidingControl
from flagellum.cosserat.solver import CosseratState, CosseratStepper
from flagellum.rod.cosserat import ShearStiffness
from flagellum.rod.kirchhoff import RodParameters

#: Stiffness of the clamp of ``[filament] base = "clamped"``: the first segment's centre
#: is tethered with ``CLAMP_TRANSLATION K_B / L³`` (force / length) and its frame with
#: ``CLAMP_ROTATION K_B / L`` (force × length / rad): 100 times the tether of the onset
#: study (``docs/reports/cosserat.md``), so that the base moves by about 2e-4 L under a
#: prescribed beat of A = 15 at S = 3 (a free base: 0.15 L in a quarter beat).
CLAMP_TRANSLATION: float = 1e6
CLAMP_ROTATION: float = 1e5


def sliding_control(cfg: SimulationConfig) -> SlidingControl | None:
    """The ``[axoneme]`` PID law, or None when the driving is the prescribed moment."""
    a = cfg.axoneme
    if cfg.driving.law != "sliding_control":
        return None
    return SlidingControl(alpha=a.alpha, beta=a.beta, gamma=a.gamma,
                          axoneme_diameter=float(cfg.filament.axoneme_diameter),
                          basal_sliding=a.basal_sliding, prescribed_force=a.prescribed_force,
                          cubic_gain=a.cubic_gain)


def build_cosserat_stepper(cfg: SimulationConfig, rod: RodParameters, hydrodynamics,
                           driving, forces=None) -> CosseratStepper:
    """The Cosserat stepper with the configuration's solver settings.

    ``driving`` (the ``[driving]`` travelling wave) acts only with ``[driving] law =
    "travelling_wave"``; with ``"sliding_control"`` the motors of ``[axoneme]`` drive the
    rod.
    ``forces``: the external forces (:mod:`flagellum.forces`; default the steric
    repulsion of ``rod``).
    """
    control = sliding_control(cfg)
    return CosseratStepper(
        rod, ShearStiffness.of(cfg.filament.shear_stiffness), hydrodynamics,
        driving if control is None else None, control,
        tolerance=cfg.solver.tolerance, max_iterations=int(cfg.solver.max_iterations),
        max_retries=cfg.solver.max_retries, driving_at_end=cfg.time.driving_time == "end",
        forces=forces)


def clamp_base(stepper: CosseratStepper, cfg: SimulationConfig, start: CosseratState) -> None:
    """Hold the first segment where it is at ``start`` (``[filament] base = "clamped"``).

    The clamp is anchored at the run's starting state (also on ``--resume``, which
    rebuilds it from the configuration), with the stiffnesses :data:`CLAMP_TRANSLATION`
    and :data:`CLAMP_ROTATION` in units of the rod's ``K_B`` and ``L``.
    """
    kb, length = cfg.filament.bending_stiffness, cfg.length
    stepper.residual.clamp_base(start, CLAMP_TRANSLATION * kb / length**3,
                                CLAMP_ROTATION * kb / length)


def cosserat_initial_state(cfg: SimulationConfig, first: np.ndarray,
                           quaternions: np.ndarray) -> CosseratState:
    """The unsheared start from the Kirchhoff start's first centre and orientations."""
    return CosseratState.at_rest(first, quaternions, cfg.filament.spacing, sliding_control(cfg))
