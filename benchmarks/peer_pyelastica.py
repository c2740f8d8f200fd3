"""The same swimmer in flagellum and in PyElastica, checked against each other and timed.

The problem (thesis ch. 3 with local drag): a free rod of length L = 1, N = 50 segments,
radius a = 0.01, K_B = K_T = 1, in a fluid of viscosity μ = 1, driven from the straight rod
by the travelling wave of active bending moment ``M^a_3(s, t) = (A K_B / L) cos(k s − ω t)``
along the material direction normal to the beat plane, ``ω = S⁴ K_B / (μ L⁴)``, at two
planar beats: S = 9, A = 15, k = 4π and S = 5, A = 5, k = 2π.

* **flagellum**: the inextensible Kirchhoff rod, ``[fluid] model = "rft"`` (block-diagonal
  resistive force theory, :mod:`flagellum.hydro.rft`), its default step (BDF3, 40 steps a
  beat). Also timed with ``"rpy"``, our default fluid model, against PyElastica's local
  drag. The start has no seeded tilt (``[initial] perturbation = 0``), as PyElastica's.
* **PyElastica** (``flagellum[peer]``): a ``CosseratRod`` of the same length, N = 50
  elements, radius and stiffnesses (``E = 4 K_B / (π a⁴)``, ``G = E / 2``, so
  ``E I = G J = 1``; shear and stretch stiffness that of that rod), stepped by
  ``PositionVerlet``, with two forcing classes written here:

  - :class:`LocalDrag`, our RFT read off :func:`flagellum.hydro.rft.rft_mobility_matrix`:
    on node i the force ``−w_i (ζ_∥ t t + ζ_⊥ (I − t t)) · v_i``, with ``ζ_∥ = C_t/ΔL``,
    ``ζ_⊥ = C_n/ΔL`` (our per-segment coefficients are proportional to ΔL), ``w_i`` the
    node's share of the length (ΔL inside, ΔL/2 at the ends) and ``t`` the mean of the
    two adjacent element tangents; on element k the torque ``−8πμa³ ω_k``, ours per segment;
  - :class:`ActiveMoment`: the active moment of every joint, ``M^a_j`` along the joint's
    normal to the beat plane (PyElastica's d2, our d3; the mean of the two elements'),
    added as the couple ``+M^a_j`` on element j and ``−M^a_j`` on element j + 1 — as our
    moment balance adds it to the elastic moment of the joint
    (:func:`flagellum.rod.kirchhoff.segment_forces`), so that elastic + active moment
    balances the drag as ours does. The handedness is checked, not assumed: the centred
    waveforms of the two codes are compared frame by frame, against the mirror image as a
    control.

  It is made nearly massless: density and the elements' rotational inertia set so that
  the inertial time of translation (node mass / its tangential drag) and of rotation
  (element inertia / its rotational drag) are both ``INERTIA = 1e-3`` beat periods (the
  rotational inertia raised above a disc's, which would otherwise set the step). The run
  checks that halving the density (both inertias) leaves the result unchanged: measured,
  the speed moves by 0.08 % (S = 9) and 0.05 % (S = 5); at twice this inertia (about
  that of the earlier hand measurement's 4,750 and 14,000 steps a beat) by about twice as
  much. PyElastica is explicit: it steps at 1.1× its smallest stable number of steps a
  beat (:data:`SMALLEST_STABLE_STEPS`, found by bisection with ``--find-steps``; set by
  the stretch wave, ``√(m/k)``, so it grows as the square root of the beat period).

What the default run does (about 5 minutes on 2 shared cores):

1. **Timing**, alternating, in fresh processes (this script called with ``worker``, one
   process a timed run; each first makes a short warm-up run, so numba's compilation or
   cache loading is not timed): per repeat, for each point, ours on RFT, PyElastica, ours on
   RPY, and the floor kernel (:func:`flagellum.bench.floor_kernel`, N = 50); the order of the
   codes reversed every other repeat. Medians over the repeats of the seconds a beat (the
   whole timed call: set-up, stepping, frames), their ratios, and each run's seconds a
   beat over the floor timed beside it, in the same repeat ("floor iterations a beat",
   median over the repeats).
2. **Agreement**, on the trajectories of the first repeat, both through the same beat
   analysis (:func:`flagellum.analysis.beat_report` of the 50 segment centres / element
   centres at 20 frames a beat, the first beats skipped): swimming speed, beat frequency,
   POD variance fractions, beat type; and the waveform, frame by frame.
3. **Diagnostics** (what the differences come from): PyElastica at half the density
   (inertia), at 10× the shear and stretch stiffness (extensibility), and ours at 4× its
   default steps a beat (our time step); from these, both codes' speeds extrapolated to
   their limits (PyElastica massless and inextensible, ours at a fine step), whose
   difference is that of the two discretisations. ``--quick`` skips them.

Usage::

    python benchmarks/peer_pyelastica.py [--beats N] [--repeats R] [--quick]
                                         [--find-steps] [--output PATH]

It writes ``benchmarks/peer_pyelastica.json`` (``--output -``: nothing; ``--quick`` writes
only where ``--output`` says). Needs ``pip install 'flagellum[peer]'``.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np

#: the benchmark's one current result file, rewritten in place by a full run
OUTPUT = Path(__file__).resolve().with_name("peer_pyelastica.json")

# the problem: the thesis's filament and fluid (ch. 3), in its units
LENGTH = 1.0
SEGMENTS = 50
SPACING = LENGTH / SEGMENTS
RADIUS = 0.01
VISCOSITY = 1.0
BENDING_STIFFNESS = 1.0
TWIST_STIFFNESS = 1.0
FRAMES_PER_BEAT = 20

#: PyElastica's inertial time (translation and rotation) in beat periods
INERTIA = 1e-3

#: the two beats: name -> (S, A, k)
POINTS: dict[str, tuple[float, float, float]] = {
    "S9_A15_k4pi": (9.0, 15.0, 4.0 * math.pi),
    "S5_A5_k2pi": (5.0, 5.0, 2.0 * math.pi),
}

#: PyElastica's smallest stable steps a beat at INERTIA (``--find-steps``, 2026-12-25:
#: bisection to 1 % over 3-beat runs from the straight rod, stable meaning finite with
#: shear/stretch strain below 0.1; the trials are in peer_pyelastica.json)
SMALLEST_STABLE_STEPS: dict[str, int] = {
    "S9_A15_k4pi": 6060,
    "S5_A5_k2pi": 19060,
}

#: the margin over the smallest stable step count that the timed runs use
STEP_MARGIN = 1.1

#: the earlier measurement by hand, outside the repository (issue 31), for comparison
HAND_MEASUREMENT = {
    "pyelastica_steps_per_beat": {"S9_A15_k4pi": 4750, "S5_A5_k2pi": 14000},
    "ratio_pyelastica_over_ours_rft": {"S9_A15_k4pi": 14.5, "S5_A5_k2pi": 61.0},
    "ratio_pyelastica_over_ours_rpy": {"S9_A15_k4pi": 8.0, "S5_A5_k2pi": 32.0},
    "swimming_speed_agreement": 1e-3,
}

#: codes a worker runs
CODES = ("ours-rft", "pyelastica", "ours-rpy", "floor")

PEER_MISSING = ("PyElastica is not installed: this benchmark needs the optional extra, "
                "pip install 'flagellum[peer]'")


def _require_pyelastica() -> Any:
    """Import PyElastica, or stop with the command that installs it."""
    try:
        import elastica
    except ImportError:
        raise SystemExit(PEER_MISSING) from None
    return elastica


def angular_frequency(point: str) -> float:
    """``ω = S⁴ K_B / (μ L⁴)`` of a point (radians per time)."""
    from flagellum.driving import angular_frequency as omega

    return float(omega(POINTS[point][0], length=LENGTH, bending_stiffness=BENDING_STIFFNESS,
                       viscosity=VISCOSITY))


def beat_period(point: str) -> float:
    """``2π / ω`` of a point (time)."""
    return 2.0 * math.pi / angular_frequency(point)


def peer_steps_per_beat(point: str, smallest: dict[str, int] | None = None) -> int:
    """PyElastica's steps a beat: STEP_MARGIN × the smallest stable count, up to a multiple of
    the frames a beat."""
    n = (smallest or SMALLEST_STABLE_STEPS)[point] * STEP_MARGIN
    return int(math.ceil(n / FRAMES_PER_BEAT) * FRAMES_PER_BEAT)


@dataclass
class Run:
    """One run's frames and cost.

    Attributes
    ----------
    time : numpy.ndarray, shape (T,)
        Frame times (time).
    position : numpy.ndarray, shape (T, N, 3)
        Segment centres (ours) or element centres (PyElastica) (length).
    seconds : float
        Wall seconds of the timed call.
    beats : float
        Beats run.
    steps_per_beat : int
        Time steps a beat.
    stable : bool
        Finite and of bounded strain throughout (PyElastica; ours always True).
    max_strain : float
        Largest shear/stretch strain seen at a frame (PyElastica; ours 0).
    """

    time: np.ndarray
    position: np.ndarray
    seconds: float
    beats: float
    steps_per_beat: int
    stable: bool = True
    max_strain: float = 0.0

    @property
    def seconds_per_beat(self) -> float:
        """Wall seconds a beat."""
        return self.seconds / self.beats


# --------------------------------------------------------------------------------------
# flagellum


def ours_config(point: str, beats: float, model: str, steps_per_beat: int | None = None) -> Any:
    """The configuration of our run of a point.

    Parameters
    ----------
    point : str
        A key of :data:`POINTS`.
    beats : float
        Beat cycles.
    model : str
        ``"rft"`` or ``"rpy"``.
    steps_per_beat : int, optional
        None for the default step.
    """
    from flagellum.config import SimulationConfig

    S, A, k = POINTS[point]
    time_section: dict[str, Any] = {"beat_cycles": beats}
    if steps_per_beat is not None:
        time_section["steps_per_beat"] = steps_per_beat
    return SimulationConfig(
        filament={"segments": SEGMENTS, "radius": RADIUS, "spacing": SPACING,
                  "bending_stiffness": BENDING_STIFFNESS, "twist_stiffness": TWIST_STIFFNESS},
        fluid={"model": model, "viscosity": VISCOSITY},
        driving={"S": [0.0, 0.0, S], "A": [0.0, 0.0, A], "k": [0.0, 0.0, k]},
        time=time_section,
        output={"per_beat": FRAMES_PER_BEAT},
        initial={"perturbation": 0.0},
    )


def run_ours(point: str, beats: float, model: str = "rft",
             steps_per_beat: int | None = None) -> Run:
    """Our run of a point, timed (the whole :func:`flagellum.simulate` call)."""
    from flagellum import simulate
    from flagellum.solver.control import FixedSteps

    cfg = ours_config(point, beats, model, steps_per_beat)
    t0 = time.perf_counter()
    ds = simulate(cfg)
    seconds = time.perf_counter() - t0
    spb = round(cfg.beat_period / FixedSteps.from_config(cfg).dt)
    if ds.attrs.get("status") != "completed":
        raise RuntimeError(f"our run of {point} ({model}) ended {ds.attrs.get('status')!r}")
    return Run(np.asarray(ds["time"].values), np.asarray(ds["position"].values), seconds,
               beats, spb)


# --------------------------------------------------------------------------------------
# PyElastica


@numba.njit(cache=True)
def _local_drag(position: np.ndarray, velocity: np.ndarray, omega: np.ndarray,
                forces: np.ndarray, torques: np.ndarray, share: np.ndarray,
                zeta_t: float, zeta_n: float, zeta_r: float) -> None:
    """Add the RFT drag to PyElastica's external forces (3, N+1) and torques (3, N).

    Node i: ``−share_i (ζ_t t t + ζ_n (I − t t)) v_i``, ``t`` the normalised sum of the unit
    tangents of the elements beside it; element k: ``−ζ_r ω_k`` (material frame, isotropic).
    """
    n = position.shape[1]
    for i in range(n):
        tx = 0.0
        ty = 0.0
        tz = 0.0
        for j in (i - 1, i):  # the elements j = (j, j + 1) beside node i
            if 0 <= j < n - 1:
                ex = position[0, j + 1] - position[0, j]
                ey = position[1, j + 1] - position[1, j]
                ez = position[2, j + 1] - position[2, j]
                norm = math.sqrt(ex * ex + ey * ey + ez * ez)
                tx += ex / norm
                ty += ey / norm
                tz += ez / norm
        norm = math.sqrt(tx * tx + ty * ty + tz * tz)
        tx /= norm
        ty /= norm
        tz /= norm
        vx = velocity[0, i]
        vy = velocity[1, i]
        vz = velocity[2, i]
        along = (zeta_t - zeta_n) * (tx * vx + ty * vy + tz * vz)
        forces[0, i] -= share[i] * (zeta_n * vx + along * tx)
        forces[1, i] -= share[i] * (zeta_n * vy + along * ty)
        forces[2, i] -= share[i] * (zeta_n * vz + along * tz)
    for k in range(omega.shape[1]):
        for r in range(3):
            torques[r, k] -= zeta_r * omega[r, k]


@numba.njit(cache=True)
def _active_couples(directors: np.ndarray, torques: np.ndarray, amplitude: float,
                    wavenumber: float, frequency: float, spacing: float, t: float) -> None:
    """Add the joints' active moments to PyElastica's external torques (3, N), material frame.

    Joint j (between elements j and j + 1, at ``s = (j + 1) ΔL``): ``M = amplitude cos(k s −
    ω t)`` along the normalised mean of the two elements' d2, ``+M`` on element j and ``−M``
    on element j + 1.
    """
    n = directors.shape[2]
    for j in range(n - 1):
        m = amplitude * math.cos(wavenumber * (j + 1) * spacing - frequency * t)
        bx = directors[1, 0, j] + directors[1, 0, j + 1]
        by = directors[1, 1, j] + directors[1, 1, j + 1]
        bz = directors[1, 2, j] + directors[1, 2, j + 1]
        scale = m / math.sqrt(bx * bx + by * by + bz * bz)
        bx *= scale
        by *= scale
        bz *= scale
        for r in range(3):
            torques[r, j] += directors[r, 0, j] * bx + directors[r, 1, j] * by \
                + directors[r, 2, j] * bz
            torques[r, j + 1] -= directors[r, 0, j + 1] * bx + directors[r, 1, j + 1] * by \
                + directors[r, 2, j + 1] * bz


def rft_drag_coefficients() -> tuple[float, float, float]:
    """Our RFT per unit length and per segment: ``(ζ_∥, ζ_⊥, ζ_r)``.

    Read off our own mobility of one segment along x
    (:func:`flagellum.hydro.rft.rft_mobility_matrix`): ``ζ_∥ = C_t / ΔL`` and
    ``ζ_⊥ = C_n / ΔL`` (force per length per velocity; C_t, C_n are proportional to ΔL),
    ``ζ_r = 8πμa³`` (torque per angular velocity, one segment: it does not scale with ΔL).
    """
    from flagellum.hydro.rft import rft_mobility_matrix

    m = rft_mobility_matrix(np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]]), RADIUS, VISCOSITY,
                            SPACING, LENGTH)
    return 1.0 / (m[0, 0] * SPACING), 1.0 / (m[1, 1] * SPACING), 1.0 / m[3, 3]


def _forcing_classes() -> tuple[type, type]:
    """:class:`LocalDrag` and :class:`ActiveMoment` (PyElastica is imported only here)."""
    ea = _require_pyelastica()

    class LocalDrag(ea.NoForces):
        """Our RFT as a PyElastica forcing: anisotropic drag on the nodes, rotational drag on
        the elements (:func:`_local_drag`).

        Parameters
        ----------
        share : numpy.ndarray, shape (N + 1,)
            Length of the rod each node stands for (length).
        zeta_t, zeta_n : float
            Tangential and normal drag per length (force · time / length²).
        zeta_r : float
            Rotational drag per element (force · length · time).
        """

        def __init__(self, share: np.ndarray, zeta_t: float, zeta_n: float,
                     zeta_r: float) -> None:
            super().__init__()
            self.share = np.asarray(share, dtype=float)
            self.zeta_t, self.zeta_n, self.zeta_r = float(zeta_t), float(zeta_n), float(zeta_r)

        def apply_forces(self, system: Any, time: float = 0.0) -> None:
            _local_drag(system.position_collection, system.velocity_collection,
                        system.omega_collection, system.external_forces,
                        system.external_torques, self.share, self.zeta_t, self.zeta_n,
                        self.zeta_r)

    class ActiveMoment(ea.NoForces):
        """The travelling wave of active bending moment as couples on the elements
        (:func:`_active_couples`).

        Parameters
        ----------
        amplitude : float
            ``A K_B / L`` (force · length).
        wavenumber, frequency : float
            k (radians per length) and ω (radians per time).
        spacing : float
            ΔL (length).
        """

        def __init__(self, amplitude: float, wavenumber: float, frequency: float,
                     spacing: float) -> None:
            super().__init__()
            self.amplitude, self.wavenumber = float(amplitude), float(wavenumber)
            self.frequency, self.spacing = float(frequency), float(spacing)

        def apply_torques(self, system: Any, time: float = 0.0) -> None:
            _active_couples(system.director_collection, system.external_torques,
                            self.amplitude, self.wavenumber, self.frequency, self.spacing,
                            float(time))

    return LocalDrag, ActiveMoment


def build_peer(point: str, inertia: float = INERTIA, stiffening: float = 1.0) -> tuple[Any, Any]:
    """PyElastica's simulator of a point, finalised: ``(simulator, rod)``.

    Parameters
    ----------
    point : str
        A key of :data:`POINTS`.
    inertia : float
        Inertial time of translation and of rotation, in beat periods.
    stiffening : float
        Factor on the shear and stretch stiffness (1: the rod's own).
    """
    ea = _require_pyelastica()
    LocalDrag, ActiveMoment = _forcing_classes()
    S, A, k = POINTS[point]
    zeta_t, zeta_n, zeta_r = rft_drag_coefficients()
    tau = inertia * beat_period(point)
    area = math.pi * RADIUS**2
    density = tau * zeta_t / area  # node mass / its tangential drag = tau
    youngs = 4.0 * BENDING_STIFFNESS / (math.pi * RADIUS**4)  # E I = K_B

    class Simulator(ea.BaseSystemCollection, ea.Forcing):
        """Rods with forcing."""

    sim = Simulator()
    root = logging.getLogger()
    level = root.level
    root.setLevel(logging.ERROR)  # the inertia we replace below is below its tolerance
    try:
        rod = ea.CosseratRod.straight_rod(
            SEGMENTS, np.array([-0.5 * SPACING, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]),
            np.array([0.0, 1.0, 0.0]), LENGTH, RADIUS, density, youngs_modulus=youngs,
            shear_modulus=youngs * TWIST_STIFFNESS / (2.0 * BENDING_STIFFNESS))
    finally:
        root.setLevel(level)
    rod.shear_matrix *= stiffening
    inertia_moment = tau * zeta_r  # element inertia / its rotational drag = tau
    rod.mass_second_moment_of_inertia[:] = inertia_moment * np.eye(3)[:, :, None]
    rod.inv_mass_second_moment_of_inertia[:] = np.eye(3)[:, :, None] / inertia_moment
    sim.append(rod)
    share = np.full(SEGMENTS + 1, SPACING)
    share[[0, -1]] = 0.5 * SPACING
    sim.add_forcing_to(rod).using(LocalDrag, share=share, zeta_t=zeta_t, zeta_n=zeta_n,
                                  zeta_r=zeta_r)
    sim.add_forcing_to(rod).using(ActiveMoment, amplitude=A * BENDING_STIFFNESS / LENGTH,
                                  wavenumber=k / LENGTH, frequency=angular_frequency(point),
                                  spacing=SPACING)
    sim.finalize()
    return sim, rod


def _centres(rod: Any) -> np.ndarray:
    """Element centres (N, 3)."""
    p = rod.position_collection
    return (0.5 * (p[:, 1:] + p[:, :-1])).T.copy()


def run_peer(point: str, beats: float, steps_per_beat: int, inertia: float = INERTIA,
             stiffening: float = 1.0, strain_limit: float = 0.1) -> Run:
    """PyElastica's run of a point, timed (building, finalising and stepping).

    Stops early, ``stable=False``, once a frame is not finite or its shear/stretch strain
    exceeds ``strain_limit``.
    """
    ea = _require_pyelastica()
    if steps_per_beat % FRAMES_PER_BEAT:
        raise ValueError(f"steps a beat must be a multiple of {FRAMES_PER_BEAT}")
    t0 = time.perf_counter()
    sim, rod = build_peer(point, inertia, stiffening)
    stepper = ea.PositionVerlet()
    dt = beat_period(point) / steps_per_beat
    every = steps_per_beat // FRAMES_PER_BEAT
    frames = round(beats * FRAMES_PER_BEAT)
    times, positions = [0.0], [_centres(rod)]
    t = np.float64(0.0)
    stable, strain = True, 0.0
    for _ in range(frames):
        for _ in range(every):
            t = stepper.step(sim, t, dt)
        centres = _centres(rod)
        strain = max(strain, float(np.max(np.abs(rod.sigma))))
        times.append(float(t))
        positions.append(centres)
        if not (np.isfinite(centres).all() and strain < strain_limit):
            stable = False
            break
    seconds = time.perf_counter() - t0
    return Run(np.array(times), np.array(positions), seconds, beats, steps_per_beat, stable,
               strain)


def smallest_stable_steps(point: str, beats: float = 3.0, start: int | None = None,
                          tolerance: float = 0.01, log: Any = print) -> dict:
    """Bisect PyElastica's smallest stable steps a beat (multiples of the frames a beat).

    Parameters
    ----------
    point : str
        A key of :data:`POINTS`.
    beats : float
        Length of each trial run from the straight rod.
    start : int, optional
        First guess (default: the recorded count).
    tolerance : float
        Relative width of the final bracket.
    log : callable
        Prints progress.

    Returns
    -------
    dict
        ``smallest_stable`` (steps a beat), ``largest_unstable`` and the ``trials``.
    """
    def stable(n: int) -> bool:
        run = run_peer(point, beats, n)
        trials.append({"steps_per_beat": n, "stable": run.stable,
                       "max_strain": run.max_strain})
        log(f"  {point}: {n} steps a beat: {'stable' if run.stable else 'unstable'}")
        return run.stable

    trials: list[dict] = []
    step = FRAMES_PER_BEAT
    hi = int(math.ceil((start or SMALLEST_STABLE_STEPS[point]) / step) * step)
    while not stable(hi):
        hi *= 2
    lo = max(step, (hi // 2) // step * step)
    while stable(lo):
        hi, lo = lo, max(step, (lo // 2) // step * step)
    while hi - lo > max(step, tolerance * hi):
        mid = (lo + hi) // 2 // step * step
        if mid in (lo, hi):
            break
        if stable(mid):
            hi = mid
        else:
            lo = mid
    return {"smallest_stable": hi, "largest_unstable": lo, "trial_beats": beats,
            "trials": trials}


# --------------------------------------------------------------------------------------
# analysis and comparison


def analyse(run: Run, point: str, skip: float) -> dict:
    """Our beat analysis of a run's centres (the same path for both codes).

    Returns
    -------
    dict
        ``swimming_speed`` (L a beat), ``beat_frequency`` (of the driving), ``pod_variance``
        (the leading four fractions), ``beat_type``.
    """
    from flagellum.analysis import beat_report, from_array

    traj = from_array(run.position, time=run.time, drive_frequency=angular_frequency(point),
                      length=LENGTH)
    d = beat_report(traj, skip_cycles=skip, exact=True).to_dict()
    return {"swimming_speed": d["swimming_speed"], "beat_frequency": d["beat_frequency"],
            "pod_variance": [float(v) for v in d["pod_variance"][:4]],
            "beat_type": d["beat_type"]}


def waveform_distance(ours: Run, peer: Run, point: str, skip: float) -> dict:
    """Frame-by-frame distance of two runs' waveforms over the analysed frames.

    The RMS over the N points of the distance between the two codes' centres, each frame's
    centroid removed (``shape``; in L), also against PyElastica's mirror image ``y → −y``
    (``mirror_shape``: what the wrong sign of the active moment would give), and without
    removing the centroids (``lab``, which adds the drift of the different speeds).
    """
    n = min(len(ours.time), len(peer.time))
    if not np.allclose(ours.time[:n], peer.time[:n], rtol=0.0, atol=1e-9 * beat_period(point)):
        raise RuntimeError("the two runs' frames are not at the same times")
    first = int(round(skip * FRAMES_PER_BEAT))
    a = ours.position[first:n]
    b = peer.position[first:n]
    mirror = b * np.array([1.0, -1.0, 1.0])

    def rms(x: np.ndarray, y: np.ndarray, centred: bool) -> np.ndarray:
        if centred:
            x = x - x.mean(axis=1, keepdims=True)
            y = y - y.mean(axis=1, keepdims=True)
        return np.sqrt(((x - y) ** 2).sum(axis=-1).mean(axis=-1)) / LENGTH

    shape, wrong, lab = rms(a, b, True), rms(a, mirror, True), rms(a, b, False)
    return {"shape_rms_max": float(shape.max()), "shape_rms_mean": float(shape.mean()),
            "mirror_shape_rms_mean": float(wrong.mean()), "lab_rms_last": float(lab[-1]),
            "frames": int(len(shape))}


def compare(a: dict, b: dict) -> dict:
    """Differences of two analyses, ``b`` against ``a``."""
    return {
        "swimming_speed_relative": b["swimming_speed"] / a["swimming_speed"] - 1.0,
        "beat_frequency_difference": b["beat_frequency"] - a["beat_frequency"],
        "pod_variance_difference": [y - x for x, y in zip(a["pod_variance"],
                                                          b["pod_variance"], strict=True)],
        "same_beat_type": a["beat_type"] == b["beat_type"],
    }


# --------------------------------------------------------------------------------------
# fresh processes


def _worker_env() -> dict[str, str]:
    """The environment of a timed process: one thread everywhere, for both codes."""
    env = dict(os.environ)
    for key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "NUMBA_NUM_THREADS"):
        env[key] = "1"
    return env


def worker(code: str, point: str, beats: float, steps_per_beat: int | None,
           out: str) -> None:
    """One timed run in this (fresh) process, after a short warm-up run; saved to ``out``.

    ``code`` is one of :data:`CODES`; ``floor`` times the floor kernel instead (µs).
    """
    from flagellum.blas_threads import one_blas_thread

    one_blas_thread()
    if code == "floor":
        from flagellum.bench import floor_kernel

        np.savez(out, floor_us=floor_kernel(SEGMENTS))
        return
    if code == "pyelastica":
        run_peer(point, 0.05, steps_per_beat)  # warm-up: numba's compilation or cache
        run = run_peer(point, beats, steps_per_beat)
    else:
        model = code.split("-")[1]
        run_ours(point, 0.5, model)  # warm-up
        run = run_ours(point, beats, model)
    np.savez(out, time=run.time, position=run.position, seconds=run.seconds,
             beats=run.beats, steps_per_beat=run.steps_per_beat, stable=run.stable,
             max_strain=run.max_strain)


def timed(code: str, point: str, beats: float, steps_per_beat: int | None,
          folder: str) -> tuple[Run | None, float | None]:
    """Run :func:`worker` in a fresh process: ``(run, None)``, or ``(None, floor µs)``."""
    out = os.path.join(folder, f"{code}-{point}-{time.monotonic_ns()}.npz")
    cmd = [sys.executable, os.path.abspath(__file__), "worker", code, point, repr(beats),
           str(steps_per_beat or 0), out]
    done = subprocess.run(cmd, capture_output=True, text=True, env=_worker_env(), check=False)
    if done.returncode != 0:
        raise RuntimeError(f"worker {code} {point} failed:\n{done.stderr[-3000:]}")
    with np.load(out) as f:
        if code == "floor":
            return None, float(f["floor_us"])
        run = Run(f["time"], f["position"], float(f["seconds"]), float(f["beats"]),
                  int(f["steps_per_beat"]), bool(f["stable"]), float(f["max_strain"]))
    os.remove(out)
    return run, None


# --------------------------------------------------------------------------------------
# the benchmark


def machine() -> dict:
    """What the numbers were measured on, and with which versions."""
    from importlib.metadata import version

    import flagellum
    from flagellum.bench import machine as bench_machine

    info: dict[str, Any] = {"nproc": os.cpu_count(), **bench_machine(),
                            "numba": numba.__version__, "flagellum": flagellum.__version__,
                            "pyelastica": version("pyelastica")}
    try:
        info["nproc"] = int(subprocess.run(["nproc"], capture_output=True, text=True,
                                           check=True).stdout)
    except (OSError, subprocess.CalledProcessError, ValueError):
        pass
    source = Path(flagellum.__file__).resolve().parent
    info["flagellum_source"] = str(source)
    try:  # the commit of the package imported, and whether its files differ from it
        git = ["git", "-C", str(source)]
        info["flagellum_commit"] = subprocess.run(
            [*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
            check=True).stdout.strip()
        info["flagellum_source_modified"] = bool(subprocess.run(
            [*git, "status", "--porcelain", "--", "."], capture_output=True, text=True,
            check=True).stdout.strip())
    except (OSError, subprocess.CalledProcessError):
        pass
    return info


def benchmark(beats: float, repeats: int, skip: float, diagnostics: bool,
              smallest: dict[str, int], log: Any = print) -> dict:
    """Time, compare and diagnose both points (see the module docstring)."""
    steps = {p: peer_steps_per_beat(p, smallest) for p in POINTS}
    seconds: dict[str, dict[str, list[float]]] = {p: {c: [] for c in CODES[:3]}
                                                  for p in POINTS}
    floors: dict[str, list[float]] = {p: [] for p in POINTS}
    first: dict[str, dict[str, Run]] = {p: {} for p in POINTS}
    with tempfile.TemporaryDirectory() as folder:
        for r in range(repeats):
            order = list(CODES) if r % 2 == 0 else list(reversed(CODES))
            for point in POINTS:
                for code in order:
                    run, floor = timed(code, point, beats,
                                       steps[point] if code == "pyelastica" else None, folder)
                    if floor is not None:
                        floors[point].append(floor)
                        log(f"repeat {r + 1}: {point} {'floor':>10}: {floor:.1f} µs")
                        continue
                    if not run.stable:
                        raise RuntimeError(f"PyElastica unstable at {point}, "
                                           f"{steps[point]} steps a beat")
                    seconds[point][code].append(run.seconds_per_beat)
                    first[point].setdefault(code, run)
                    log(f"repeat {r + 1}: {point} {code:>10}: {run.seconds_per_beat:.4g} s a "
                        f"beat ({run.steps_per_beat} steps a beat)")
    every_floor = [f for v in floors.values() for f in v]
    results: dict[str, Any] = {}
    for point in POINTS:
        med = {c: statistics.median(v) for c, v in seconds[point].items()}
        # floor iterations a beat: each run over the floor timed beside it (same repeat)
        in_floors = {c: statistics.median(s / (f * 1e-6) for s, f in
                                          zip(v, floors[point], strict=True))
                     for c, v in seconds[point].items()}
        runs = first[point]
        ours, peer = analyse(runs["ours-rft"], point, skip), analyse(runs["pyelastica"],
                                                                      point, skip)
        rpy = analyse(runs["ours-rpy"], point, skip)
        paired = [p / o for p, o in zip(seconds[point]["pyelastica"],
                                        seconds[point]["ours-rft"], strict=True)]
        paired_rpy = [p / o for p, o in zip(seconds[point]["pyelastica"],
                                            seconds[point]["ours-rpy"], strict=True)]
        names = {"ours-rft": "ours_rft", "pyelastica": "pyelastica", "ours-rpy": "ours_rpy"}
        entry: dict[str, Any] = {
            "S_A_k": POINTS[point],
            "steps_per_beat": {"ours": runs["ours-rft"].steps_per_beat,
                               "ours_rpy": runs["ours-rpy"].steps_per_beat,
                               "pyelastica": steps[point],
                               "pyelastica_smallest_stable": smallest[point]},
            "seconds_per_beat": {names[c]: v for c, v in med.items()},
            "seconds_per_beat_all": {names[c]: v for c, v in seconds[point].items()},
            "floor_us_beside": floors[point],
            "floor_iterations_per_beat": {names[c]: v for c, v in in_floors.items()},
            "ratio_pyelastica_over_ours_rft": med["pyelastica"] / med["ours-rft"],
            "ratio_pyelastica_over_ours_rpy": med["pyelastica"] / med["ours-rpy"],
            "ratio_of_least_pyelastica_over_ours_rft":
                min(seconds[point]["pyelastica"]) / min(seconds[point]["ours-rft"]),
            "ratio_of_least_pyelastica_over_ours_rpy":
                min(seconds[point]["pyelastica"]) / min(seconds[point]["ours-rpy"]),
            "ratio_paired_range": [min(paired), max(paired)],
            "ratio_rpy_paired_range": [min(paired_rpy), max(paired_rpy)],
            "analysis": {"ours_rft": ours, "pyelastica": peer, "ours_rpy": rpy},
            "agreement": {**compare(ours, peer),
                          "waveform": waveform_distance(runs["ours-rft"], runs["pyelastica"],
                                                        point, skip),
                          "pyelastica_max_strain": runs["pyelastica"].max_strain},
        }
        log(f"{point}: PyElastica / ours (RFT) {entry['ratio_pyelastica_over_ours_rft']:.1f}x, "
            f"/ ours (RPY) {entry['ratio_pyelastica_over_ours_rpy']:.1f}x; speed "
            f"{ours['swimming_speed']:.6f} (ours) {peer['swimming_speed']:.6f} (PyElastica)")
        if diagnostics:
            entry["diagnostics"] = diagnose(point, beats, skip, steps[point], ours, peer, log)
        results[point] = entry
    return {"floor_us_median": statistics.median(every_floor),
            "floor_us_least": min(every_floor), "points": results}


def diagnose(point: str, beats: float, skip: float, steps: int, ours: dict, peer: dict,
             log: Any = print) -> dict:
    """What the differences come from: PyElastica's inertia and extensibility, our step.

    Each is the change of the analysis when one thing is changed (not timed):
    PyElastica at half its density and rotational inertia (``half_density``), at 10× its
    shear and stretch stiffness (``stiffer_10x``), ours at 4× its default steps a beat
    (``ours_4x_steps``); with their steps a beat (PyElastica's scaled by the stretch wave's
    ``√(m/k)``, with margin).
    """
    out: dict[str, Any] = {}
    cases = (("half_density", {"inertia": 0.5 * INERTIA}, 1.5),
             ("stiffer_10x", {"stiffening": 10.0}, 3.5))
    for name, kwargs, factor in cases:
        n = int(math.ceil(steps * factor / FRAMES_PER_BEAT) * FRAMES_PER_BEAT)
        run = run_peer(point, beats, n, **kwargs)
        if not run.stable:
            raise RuntimeError(f"PyElastica unstable in diagnostic {name} at {n} steps a beat")
        result = analyse(run, point, skip)
        out[name] = {"steps_per_beat": n, "analysis": result, "max_strain": run.max_strain,
                     "change": compare(peer, result)}
        log(f"  {point} {name}: speed {compare(peer, result)['swimming_speed_relative']:+.2e}")
    default = ours_config(point, 1, "rft").time.steps_per_beat
    run = run_ours(point, beats, "rft", 4 * default)
    result = analyse(run, point, skip)
    out["ours_4x_steps"] = {"steps_per_beat": 4 * default, "analysis": result,
                            "change": compare(ours, result)}
    log(f"  {point} ours_4x_steps: speed "
        f"{compare(ours, result)['swimming_speed_relative']:+.2e}")
    # both codes in their limits, the changes taken as linear in the density and in the
    # compliance (1/stiffness) and as additive: PyElastica massless and inextensible, ours
    # at 4x its steps (BDF3: the default's time error over 64)
    v = peer["swimming_speed"]
    massless = 2.0 * out["half_density"]["analysis"]["swimming_speed"] - v
    inextensible = (10.0 * out["stiffer_10x"]["analysis"]["swimming_speed"] - v) / 9.0
    peer_limit = massless + inextensible - v
    ours_limit = result["swimming_speed"]
    out["limits"] = {"pyelastica_massless_inextensible_speed": peer_limit,
                     "ours_fine_step_speed": ours_limit,
                     "swimming_speed_relative": peer_limit / ours_limit - 1.0,
                     "inertia_part": massless / v - 1.0,
                     "extensibility_part": inextensible / v - 1.0,
                     "our_step_part": ours["swimming_speed"] / ours_limit - 1.0}
    log(f"  {point} in the limits: PyElastica / ours - 1 = "
        f"{out['limits']['swimming_speed_relative']:+.2e}")
    return out


def _write(path: str, update: dict) -> None:
    """Merge ``update`` into the JSON file at ``path`` (its other keys kept)."""
    data: dict = {}
    if os.path.exists(path):
        with open(path) as fh:
            data = json.load(fh)
    data.update(update)
    with open(path, "w") as fh:
        json.dump(data, fh, indent=1)
        fh.write("\n")


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["worker"]:
        code, point, beats, spb, out = argv[1:6]
        worker(code, point, float(beats), int(spb) or None, out)
        return 0
    p = argparse.ArgumentParser(prog="python benchmarks/peer_pyelastica.py",
                                description=__doc__.split("\n")[0])
    p.add_argument("--beats", type=float, default=None,
                   help="beats a run (default 20; 8 with --quick)")
    p.add_argument("--skip", type=float, default=None,
                   help="beats skipped by the analysis (default 5; 3 with --quick)")
    p.add_argument("--repeats", type=int, default=None,
                   help="timed runs of each code (default 3; 1 with --quick)")
    p.add_argument("--quick", action="store_true",
                   help="a short check: fewer beats, one repeat, no diagnostics, writes "
                        "nothing unless --output is given")
    p.add_argument("--find-steps", action="store_true",
                   help="first bisect PyElastica's smallest stable steps a beat (and use "
                        "them) instead of the recorded ones")
    p.add_argument("--output", default=None,
                   help=f"the JSON written (default {OUTPUT.name} beside this script; "
                        "'-' for none)")
    args = p.parse_args(argv)
    _require_pyelastica()
    beats = args.beats or (8.0 if args.quick else 20.0)
    skip = args.skip if args.skip is not None else (3.0 if args.quick else 5.0)
    repeats = args.repeats or (1 if args.quick else 3)
    if beats - skip < 3:
        p.error("--beats must exceed --skip by at least 3")
    output = args.output or (None if args.quick else str(OUTPUT))
    if output == "-":
        output = None
    started = time.time()
    smallest = dict(SMALLEST_STABLE_STEPS)
    update: dict[str, Any] = {}
    if args.find_steps:
        found = {}
        for point in POINTS:
            found[point] = smallest_stable_steps(point)
            smallest[point] = found[point]["smallest_stable"]
        update["stability"] = {
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "inertia": INERTIA, "margin": STEP_MARGIN, "points": found}
        print("smallest stable steps a beat:", smallest)
    result = benchmark(beats, repeats, skip, not args.quick, smallest)
    update["benchmark"] = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "command": "python benchmarks/peer_pyelastica.py " + " ".join(argv),
        "machine": machine(), "load_average": os.getloadavg(),
        "beats": beats, "skip": skip, "repeats": repeats, "inertia": INERTIA,
        "step_margin": STEP_MARGIN, "hand_measurement": HAND_MEASUREMENT,
        "wall_seconds": time.time() - started, **result}
    if output:
        _write(output, update)
        print(f"wrote {output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
