"""The assembly layer: a validated configuration turned into the problem a run solves.

:func:`assemble` builds, once, everything the time loop (:mod:`flagellum.simulation`) and
the other solvers (the planar model, the stability analysis, the benchmarks) need: the
bodies, the rod, the hydrodynamics, the driving, the external forces, the stepper, the
time grid and the starting state. The parts a configuration names are looked up in the
registries of :mod:`flagellum.registry` by the configuration's own words (``[fluid]
model``, ``[filament] model``, ``[driving] law``), so that a new part is one module and
one registry entry (``docs/extending.md``).

>>> from flagellum import SimulationConfig
>>> from flagellum.problem import assemble
>>> problem = assemble(SimulationConfig(filament={"segments": 20}))
>>> [(b.name, b.kind, b.segments) for b in problem.bodies]
[('flagellum', 'rod', 20)]
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from flagellum.config import (
    DEFAULT_PERIODIC_TOLERANCE,
    DEFAULT_SETTLE_TOLERANCE,
    ConfigError,
    SimulationConfig,
)
from flagellum.cosserat.setup import build_cosserat_stepper, clamp_base, cosserat_initial_state
from flagellum.cosserat.solver import CosseratStepper
from flagellum.driving import Driving
from flagellum.forces import ExternalForce, StericRepulsion
from flagellum.hydro import Hydrodynamics
from flagellum.pose import align_frame, pose_matrix, robot_arm, rotate_quaternions
from flagellum.registry import DRIVING_LAWS, HYDRODYNAMICS, ROD_MODELS
from flagellum.rod.kirchhoff import RodParameters
from flagellum.rotations import exp_map_many, quat_mul_many
from flagellum.solver.control import make_control
from flagellum.solver.reference import ReferenceStepper
from flagellum.solver.stepper import Stepper
from flagellum.state import RodState
from flagellum.stops import PeriodicMonitor, SettleMonitor, below_wall_limit
from flagellum.store import ExtraVariables, RunFileError, read_frame

__all__ = ["Body", "Problem", "StepperProtocol", "assemble",
           "build_driving", "build_forces", "build_hydrodynamics", "build_rod",
           "build_stepper", "initial_state", "start_frame"]


class StepperProtocol(Protocol):
    """What the time loop asks of a stepper (:class:`~flagellum.solver.stepper.Stepper`,
    the replica's :class:`~flagellum.solver.reference.ReferenceStepper`, the Cosserat
    rod's :class:`~flagellum.cosserat.solver.CosseratStepper`).

    A stepper whose state is not a :class:`~flagellum.state.RodState`, or which saves more
    than positions and orientations at every frame, also says so with the attributes
    ``state_type`` (the state's class) and ``frame_variables`` (an
    :class:`~flagellum.store.ExtraVariables`), which :func:`assemble` puts on its
    :class:`Body`.
    """

    def advance(self, state: Any, time: float) -> tuple[Any, Any]:
        """The state at ``time`` from ``state``, and the step's report."""
        ...

    def jacobian_state(self) -> tuple[Any, Any, Any]:
        """What the checkpoint keeps of the Jacobian."""
        ...

    def restore_jacobian(self, inverse: Any, step: Any, stale: Any) -> None:
        """Take back what :meth:`jacobian_state` gave (on ``--resume``)."""
        ...

    def predictor_state(self) -> Any:
        """What the checkpoint keeps of the predictor."""
        ...

    def restore_predictor(self, saved: Any) -> None:
        """Take back what :meth:`predictor_state` gave (on ``--resume``)."""
        ...

    def halving_state(self) -> dict | None:
        """What the checkpoint keeps of the remembered halving depth (None: none)."""
        ...

    def restore_halving(self, saved: dict | None) -> None:
        """Take back what :meth:`halving_state` gave (on ``--resume``)."""
        ...


@dataclass(frozen=True)
class Body:
    """One body of a problem: its name, its kind, its size, the state it is stepped in and
    what its run file holds of it beyond the positions and orientations.

    Attributes
    ----------
    name : str
        ``"flagellum"`` for the one rod of today's problems.
    kind : str
        ``"rod"`` (a chain of segments with a frame each).
    segments : int
        Segments of a rod.
    state_type : type
        The state's class (:class:`~flagellum.state.RodState`, or the rod model's own, e.g.
        :class:`~flagellum.cosserat.CosseratState`): what the checkpoint holds.
    variables : ExtraVariables or None
        The per-frame variables the rod model adds to the run file (the Cosserat rod's
        sliding, active force and shear); None for none.
    """

    name: str
    kind: str
    segments: int
    state_type: type = RodState
    variables: ExtraVariables | None = None


@dataclass(frozen=True)
class Problem:
    """Everything a run of one configuration solves, built once by :func:`assemble`.

    Attributes
    ----------
    config : SimulationConfig
        The configuration.
    bodies : tuple of Body
        The bodies, in the order of their unknowns and of the run file's variables
        (today one rod).
    rod : RodParameters
        The rod's geometry and elasticity.
    hydrodynamics : Hydrodynamics
        The fluid model (``[fluid] model``).
    driving : Driving or None
        The active moments (``[driving] law``); None where the rod model drives itself.
    forces : tuple of ExternalForce
        The external forces (the steric repulsion).
    stepper : StepperProtocol
        The time stepper (``[filament] model``), built on the parts above.

    The time grid (:meth:`time_grid`), the starting state (:meth:`initial_state`) and the
    settle stop (:meth:`settle_monitor`) are made fresh on each call: they hold the state
    of one run.
    """

    config: SimulationConfig
    bodies: tuple[Body, ...]
    rod: RodParameters
    hydrodynamics: Hydrodynamics
    driving: Driving | None
    forces: tuple[ExternalForce, ...]
    stepper: StepperProtocol

    @property
    def frame_variables(self):
        """The per-frame variables the run file holds beside the frames: those of the one
        body that declares any (the Cosserat rod's, or the head's pose), or None.

        Returns
        -------
        flagellum.store.ExtraVariables or None
        """
        declared = [b.variables for b in self.bodies if b.variables is not None]
        if len(declared) > 1:
            raise ConfigError("more than one body declares per-frame variables; a run file "
                              "holds one declaration.")
        return declared[0] if declared else None

    def time_grid(self):
        """A fresh time-grid controller (:func:`flagellum.solver.control.make_control`)."""
        return make_control(self.config)

    def initial_state(self):
        """The starting state (:func:`initial_state`)."""
        return initial_state(self.config)

    def settle_monitor(self) -> SettleMonitor | None:
        """A fresh settle stop (``[time] settle_beats``), or None without it; the other stop,
        the wall's 2a limit, is :func:`flagellum.stops.below_wall_limit` of the rod's
        radius, checked after every step of a run above a wall."""
        cfg = self.config
        beats = cfg.time.settle_beats
        if beats is None or cfg.beat_period is None:
            return None
        tol = cfg.time.settle_tolerance or DEFAULT_SETTLE_TOLERANCE
        return SettleMonitor(beats, tol * cfg.length, cfg.beat_period, cfg.length)

    def periodic_monitor(self) -> PeriodicMonitor | None:
        """A fresh periodic stop (``[time] periodic_beats``), or None without it."""
        cfg = self.config
        beats = cfg.time.periodic_beats
        if beats is None or cfg.beat_period is None or cfg.output.per_beat is None:
            return None
        tol = cfg.time.periodic_tolerance or DEFAULT_PERIODIC_TOLERANCE
        return PeriodicMonitor(beats, tol * cfg.length, cfg.beat_period,
                               int(cfg.output.per_beat), cfg.length)


def assemble(cfg: SimulationConfig) -> Problem:
    """The problem of a configuration, its parts from the registries.

    Parameters
    ----------
    cfg : SimulationConfig
        A validated configuration.

    Returns
    -------
    Problem

    Raises
    ------
    ConfigError
        Where the parts cannot be put together (an unusable ``[initial] start_from`` for
        a clamped base, a law that gives no moments for the rod).
    """
    hydrodynamics = build_hydrodynamics(cfg)
    driving = build_driving(cfg)
    forces = build_forces(cfg)
    stepper = ROD_MODELS.build(cfg.filament.model, cfg, hydrodynamics, driving, forces)
    rod = Body("flagellum", "rod", cfg.filament.segments,
               state_type=getattr(stepper, "state_type", RodState),
               variables=getattr(stepper, "frame_variables", None))
    bodies: tuple[Body, ...] = (rod,)
    head = getattr(hydrodynamics, "head", None)
    if head is not None:
        from flagellum.head import head_variables

        # clamped to the first segment: no unknowns of its own; its pose in the run file
        bodies += (Body("head", "clamped ellipsoid", 0, state_type=RodState,
                        variables=head_variables(head, cfg.filament.spacing)),)
    return Problem(config=cfg, bodies=bodies,
                   rod=build_rod(cfg), hydrodynamics=hydrodynamics, driving=driving,
                   forces=tuple(forces), stepper=stepper)


def build_rod(cfg: SimulationConfig) -> RodParameters:
    """The rod of a configuration (steric strength ``100 K_B / L²`` as the reference, with
    the proximal ``K_B`` of a tapered rod, whose joint stiffnesses and segment radii come
    from ``[filament] taper``, :func:`flagellum.rod.rod_profiles`)."""
    from flagellum.rod.taper import rod_profiles

    f = cfg.filament
    bending, twist, radii = rod_profiles(f)
    return RodParameters.reference(f.segments, f.radius, f.spacing, f.bending_stiffness,
                                   f.twist_stiffness, joint_bending=bending,
                                   joint_twist=twist, segment_radii=radii)


def build_driving(cfg: SimulationConfig) -> Driving | None:
    """The driving of a configuration: its ``[driving] law``'s factory
    (:data:`flagellum.registry.DRIVING_LAWS`) applied to it; None for a law the rod model
    carries out itself (the Cosserat rod's sliding control)."""
    return DRIVING_LAWS.build(cfg.driving.law, cfg)


def build_forces(cfg: SimulationConfig) -> list[ExternalForce]:
    """The external forces of a configuration: the steric repulsion (``G = 100 K_B / L²``)."""
    rod = build_rod(cfg)
    return [StericRepulsion(rod.radius, rod.steric_strength)]


def build_hydrodynamics(cfg: SimulationConfig) -> Hydrodynamics:
    """The hydrodynamics of a configuration: its ``[fluid] model``'s factory
    (:data:`flagellum.registry.HYDRODYNAMICS`) applied to it, with the head of ``[head]``
    clamped to the first segment (:class:`flagellum.hydro.head.HeadedHydrodynamics`)."""
    from flagellum.head import head_geometry

    model = HYDRODYNAMICS.build(cfg.fluid.model, cfg)
    head = head_geometry(cfg)
    if head is None:
        return model
    from flagellum.hydro.head import HeadedHydrodynamics
    from flagellum.hydro.models import RFT, RPY

    if cfg.filament.model != "kirchhoff" or cfg.solver.method != "flagellum" or \
            type(model) not in (RPY, RFT) or cfg.filament.taper != "constant":
        raise ConfigError("[head] needs the Kirchhoff rod ([filament] model = "
                          "\"kirchhoff\"), the default solver and the built-in [fluid] "
                          "model \"rpy\" or \"rft\", on a uniform filament (the Cosserat "
                          "rod, the replica of the published solver, plug-in fluids and a "
                          "tapered filament have no head yet).", "[head]")
    return HeadedHydrodynamics(model, head, cfg.filament.spacing)


def build_stepper(cfg: SimulationConfig) -> StepperProtocol:
    """The stepper of a configuration: its ``[filament] model``'s factory
    (:data:`flagellum.registry.ROD_MODELS`) given the hydrodynamics, the driving and the
    external forces (the stepper of :func:`assemble`)."""
    return assemble(cfg).stepper


def kirchhoff_stepper(cfg: SimulationConfig, hydrodynamics: Hydrodynamics,
                      driving: Driving | None, forces: list[ExternalForce]
                      ) -> Stepper | ReferenceStepper:
    """The Kirchhoff rod's stepper (``[filament] model = "kirchhoff"``): the BDF stepper,
    or the replica of the published solver with ``[solver] method = "reference"``.

    A hydrodynamic model that declares itself ``local`` (block diagonal: RFT) gets the
    cheaper local Jacobian; the steric terms of the Jacobian need a positive mobility,
    which the authors' couplings do not give (:class:`~flagellum.solver.stepper.Stepper`).
    """
    if driving is None:
        raise ConfigError(f"[driving] law = {cfg.driving.law!r} gives no moments for the "
                          "Kirchhoff rod.", "[driving] law")
    if cfg.solver.method == "reference":
        if cfg.filament.taper != "constant":
            raise ConfigError('[solver] method = "reference" replicates the published solver '
                              'of a uniform rod; a [filament] taper needs method = "flagellum".',
                              "[solver] method")
        return ReferenceStepper(
            build_rod(cfg), hydrodynamics, driving, viscosity=cfg.fluid.viscosity,
            tolerance=cfg.solver.tolerance, max_iterations=int(cfg.solver.max_iterations),
        )
    local = hydrodynamics if getattr(hydrodynamics, "local", False) else None
    return Stepper(
        build_rod(cfg), hydrodynamics, driving, viscosity=cfg.fluid.viscosity,
        tolerance=cfg.solver.tolerance, max_iterations=int(cfg.solver.max_iterations),
        jacobian=cfg.solver.jacobian, max_retries=cfg.solver.max_retries,
        local_hydrodynamics=local, driving_at_end=cfg.time.driving_time == "end",
        forces=forces, steric_jacobian=cfg.fluid.tensors != "authors",
        order=cfg.time.order,
    )


def cosserat_stepper(cfg: SimulationConfig, hydrodynamics: Hydrodynamics,
                     driving: Driving | None, forces: list[ExternalForce]) -> CosseratStepper:
    """The shearable rod's stepper (``[filament] model = "cosserat"``, chapter 8), its
    base held where the run starts with ``[filament] base = "clamped"`` (also on
    ``--resume``)."""
    stepper = build_cosserat_stepper(cfg, build_rod(cfg), hydrodynamics, driving, forces)
    if cfg.filament.base == "clamped":
        clamp_base(stepper, cfg, initial_state(cfg))
    return stepper


def initial_state(cfg: SimulationConfig) -> RodState:
    """The starting shape: the straight rod (or a frame of an earlier run), seeded tilts.

    The base shape is the straight rod along +x with its first centre at
    ``(0, 0, wall_height or 0)``, or, with ``[initial] start_from``, the orientations
    and first centre of a frame of that run file (:func:`start_frame`). Every segment's
    orientation is then rotated in its own frame by ``exp(α d1) exp(β d2)``, with
    ``α, β`` independent and uniform in ``±perturbation`` (radians), drawn from
    ``numpy.random.default_rng(seed)`` (α for all segments, then β); the centres follow
    from the robot arm. ``perturbation = 0`` on the straight rod gives the exactly
    straight, planar start. ``[initial] align`` first moves a ``start_from`` frame into the
    straight rod's pose, and ``pitch_deg``/``roll_deg`` then turn the body rigidly about
    its head (:mod:`flagellum.pose`), before the perturbation.

    Raises
    ------
    ConfigError
        If ``start_from`` cannot be used (see :func:`start_frame`), or its frame lies
        below ``2a`` from the wall.
    """
    f = cfg.filament
    n = f.segments
    if cfg.initial.start_from is None:
        first = np.array([0.0, 0.0, cfg.fluid.wall_height or 0.0])
        quats = np.zeros((n, 4))
        quats[:, 0] = 1.0
    else:
        first, quats = start_frame(cfg)
        if cfg.initial.align:
            first, quats = align_frame(quats, f.spacing, cfg.fluid.wall_height or 0.0)
    posed = cfg.initial.pitch_deg is not None or cfg.initial.roll_deg is not None
    if posed:  # rigid rotation about the head (flagellum.pose)
        quats = rotate_quaternions(pose_matrix(cfg.initial.pitch_deg or 0.0,
                                               cfg.initial.roll_deg or 0.0), quats)
    p = cfg.initial.perturbation
    if p > 0.0:
        rng = np.random.default_rng(cfg.initial.seed)
        alpha = rng.uniform(-p, p, size=n)
        beta = rng.uniform(-p, p, size=n)
        about_d1 = np.zeros((n, 3))
        about_d1[:, 0] = alpha
        about_d2 = np.zeros((n, 3))
        about_d2[:, 1] = beta
        tilts = quat_mul_many(exp_map_many(about_d1), exp_map_many(about_d2))
        quats = quat_mul_many(quats, tilts)
    pos = robot_arm(first, quats, f.spacing)
    # a frame of another run is refused below 2a; the straight rod starts at wall_height
    # >= 2a (checked with the configuration), and a seeded dip below it stops the run
    from_run = cfg.wall and (cfg.initial.start_from is not None or posed)
    below = below_wall_limit(pos, f.radius) if from_run else None
    if below is not None:
        low, z = below
        key = "[initial] start_from" if cfg.initial.start_from is not None else \
            "[initial] pitch_deg"
        raise ConfigError(f"{key}: segment {low} of the starting frame is at height {z:.4g}, "
                          f"below 2a = {2.0 * f.radius:.4g} from the wall (the limit of "
                          "validity of the wall hydrodynamics).", key)
    if cfg.filament.model == "cosserat":
        return cosserat_initial_state(cfg, first, quats)
    return RodState.at_rest(pos, quats)


def start_frame(cfg: SimulationConfig) -> tuple[np.ndarray, np.ndarray]:
    """First centre and orientations of the frame ``[initial] start_frame`` of ``start_from``.

    Parameters
    ----------
    cfg : SimulationConfig
        With ``initial.start_from`` set.

    Returns
    -------
    first : ndarray, shape (3,)
        Centre of segment 0 (length).
    quaternions : ndarray, shape (N, 4)
        Orientations (scalar first), normalised.

    Raises
    ------
    ConfigError
        If the file is missing or not a run file, the frame is out of range or not
        finite, or the file's segment count or spacing differs from the configuration.
    """
    key = "[initial] start_from"
    path = Path(cfg.initial.start_from)
    if not path.exists():
        raise ConfigError(f"{key} = {str(path)!r}: no such file.", key)
    n = cfg.filament.segments
    index = -1 if cfg.initial.start_frame is None else cfg.initial.start_frame
    try:
        frame = read_frame(path, index)
    except RunFileError as exc:
        raise ConfigError(f"{key} = {exc}", key) from None
    except IndexError as exc:
        raise ConfigError(f"[initial] start_frame = {index} is out of range: {exc}.",
                          "[initial] start_frame") from None
    segments = frame.positions.shape[0]
    if segments != n:
        raise ConfigError(f"{key} = {str(path)!r} has {segments} segments; "
                          f"[filament] segments is {n}. They must agree.", key)
    if frame.spacing is not None and not np.isclose(frame.spacing, cfg.filament.spacing,
                                                    rtol=1e-9):
        raise ConfigError(f"{key} = {str(path)!r} has spacing {frame.spacing!r}; [filament] "
                          f"spacing is {cfg.filament.spacing!r}. They must agree.", key)
    first, quats = frame.positions[0], frame.quaternions
    norms = np.linalg.norm(quats, axis=1)
    if not (np.isfinite(first).all() and np.isfinite(quats).all()) or \
            np.abs(norms - 1.0).max() > 1e-6:
        raise ConfigError(f"frame {index} of {key} = {str(path)!r} is not a valid state "
                          "(non-finite values, or quaternions that are not unit).",
                          "[initial] start_frame")
    return first, quats / norms[:, None]
