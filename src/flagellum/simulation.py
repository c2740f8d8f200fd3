"""The time loop: schedule, initial state, stopping events, saving and resuming.

>>> from flagellum import SimulationConfig, simulate
>>> cfg = SimulationConfig(filament={"segments": 20}, time={"steps": 5})
>>> ds = simulate(cfg)          # an xarray.Dataset, or write a file with path=...
>>> ds.position.shape
(6, 20, 3)

Time grid (:mod:`flagellum.solver.control`). Without ``[output] per_beat`` the
run takes fixed steps of ``time_step`` (an explicit ``dt``, the reference
``μΔL⁴/K_B``, or one period over ``steps_per_beat``); step ``k`` ends at exactly
``k · time_step`` and every ``every``-th state is saved. With ``per_beat = P``
the frames are at exactly ``j T / P`` (``T`` the period of the fastest driving
component) and each frame interval is split into the fewest equal steps no
larger than ``time_step``. With ``[time] adaptive = true`` the steps follow a
local error estimate and still land exactly on the frame times. The state at
``t = 0`` is always the first frame.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from flagellum.blas_threads import one_blas_thread
from flagellum.config import ConfigError, SimulationConfig
from flagellum.cosserat.setup import build_cosserat_stepper, clamp_base, cosserat_initial_state
from flagellum.cosserat.solver import CosseratState
from flagellum.cosserat.store import frame_variables
from flagellum.driving import TravellingWave
from flagellum.forces import ExternalForce, StericRepulsion
from flagellum.hydro import make_hydrodynamics
from flagellum.pose import align_frame, pose_matrix, robot_arm, rotate_quaternions
from flagellum.rod.kirchhoff import RodParameters
from flagellum.rotations import exp_map_many, quat_mul_many
from flagellum.solver.control import make_control
from flagellum.solver.reference import ReferenceStepper
from flagellum.solver.stepper import StepFailure, Stepper
from flagellum.state import RodState
from flagellum.stops import SettleMonitor
from flagellum.store import (
    Checkpoint,
    RunFileError,
    RunWriter,
    frames_dataset,
    iter_run_chunks,
    open_run,
    read_checkpoint,
    read_frame,
    remove_run,
)

if TYPE_CHECKING:  # xarray is imported when a dataset is made (it costs 0.25 s at start-up)
    import xarray as xr



class ResumeError(ValueError):
    """A run file cannot be resumed with the given configuration."""


class OutputExistsError(FileExistsError):
    """The output file exists and neither ``resume`` nor ``force`` was given."""


@dataclass
class RunResult:
    """Outcome of :func:`run`.

    Attributes
    ----------
    status : str
        ``"completed"``, ``"stopped: <reason>"`` or ``"failed: <reason>"``.
    frames : int
        Frames in the output (the initial one included).
    steps : int
        Steps taken in total.
    path : Path | None
        Output file.
    dataset : xarray.Dataset | None
        The trajectory, when run without a file.
    """

    status: str
    frames: int
    steps: int
    path: Path | None
    dataset: xr.Dataset | None = None

    @property
    def completed(self) -> bool:
        """Whether the run reached its end."""
        return self.status == "completed"


def build_rod(cfg: SimulationConfig) -> RodParameters:
    """The rod of a configuration (steric strength ``100 K_B / L²`` as the reference)."""
    f = cfg.filament
    return RodParameters.reference(f.segments, f.radius, f.spacing, f.bending_stiffness,
                                   f.twist_stiffness)


def build_driving(cfg: SimulationConfig) -> TravellingWave:
    """The travelling wave of a configuration."""
    f = cfg.filament
    return TravellingWave.from_dimensionless(
        np.asarray(cfg.driving.S), np.asarray(cfg.driving.A), np.asarray(cfg.driving.k),
        segments=f.segments, spacing=f.spacing, bending_stiffness=f.bending_stiffness,
        viscosity=cfg.fluid.viscosity,
    )


def build_forces(cfg: SimulationConfig) -> list[ExternalForce]:
    """The external forces of a configuration: the steric repulsion (``G = 100 K_B / L²``)."""
    rod = build_rod(cfg)
    return [StericRepulsion(rod.radius, rod.steric_strength)]


def build_stepper(cfg: SimulationConfig) -> Stepper | ReferenceStepper:
    """The stepper (rod, hydrodynamics, driving, solver settings) of a configuration."""
    f = cfg.filament
    hydro = make_hydrodynamics(
        cfg.fluid.model, radius=f.radius, viscosity=cfg.fluid.viscosity, spacing=f.spacing,
        length=cfg.length, wall=cfg.wall, tensors=cfg.fluid.tensors,
    )
    if cfg.filament.model == "cosserat":
        stepper = build_cosserat_stepper(cfg, build_rod(cfg), hydro, build_driving(cfg),
                                         build_forces(cfg))
        if cfg.filament.base == "clamped":  # held where the run starts, also on --resume
            clamp_base(stepper, cfg, initial_state(cfg))
        return stepper
    if cfg.solver.method == "reference":
        return ReferenceStepper(
            build_rod(cfg), hydro, build_driving(cfg), viscosity=cfg.fluid.viscosity,
            tolerance=cfg.solver.tolerance, max_iterations=int(cfg.solver.max_iterations),
        )
    local = hydro if cfg.fluid.model == "rft" else None
    return Stepper(
        build_rod(cfg), hydro, build_driving(cfg), viscosity=cfg.fluid.viscosity,
        tolerance=cfg.solver.tolerance, max_iterations=int(cfg.solver.max_iterations),
        jacobian=cfg.solver.jacobian, max_retries=cfg.solver.max_retries,
        local_hydrodynamics=local, driving_at_end=cfg.time.driving_time == "end",
        forces=build_forces(cfg),
        # the steric terms of the Jacobian need a positive mobility (Stepper docstring)
        steric_jacobian=cfg.fluid.tensors != "authors",
        order=cfg.time.order,
    )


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


def below_wall_limit(positions: np.ndarray, radius: float) -> tuple[int, float] | None:
    """The lowest segment and its height when it is below ``2a`` from the wall at ``z = 0``.

    Parameters
    ----------
    positions : ndarray, shape (N, 3)
        Segment centres (length).
    radius : float
        Segment radius a (length).

    Returns
    -------
    (int, float) or None
        ``(segment, height)`` of the lowest segment if its height is below ``2a``, the
        limit of validity of the wall hydrodynamics; else None.
    """
    low = int(np.argmin(positions[:, 2]))
    z = float(positions[low, 2])
    return (low, z) if z < 2.0 * radius else None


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


def file_attributes(cfg: SimulationConfig) -> dict:
    """Root attributes of a run file (``docs/trajectory-format.md``)."""
    from flagellum import SIMULATION_TITLE, __version__

    physical = {}
    self_regulated = _self_regulated(cfg)
    scales = cfg.physical_scales
    if scales is not None:  # [physical]: how the file's units convert to µm and seconds
        physical = {"length_scale_um": float(scales.length_scale_um),
                    "time_scale_s": float(scales.time_scale_s)}
    return {
        **physical,
        "title": SIMULATION_TITLE,
        "flagellum_version": __version__,
        "config_toml": cfg.to_toml(),
        "length": float(cfg.length),
        "spacing": float(cfg.filament.spacing),
        "radius": float(cfg.filament.radius),
        "segments": int(cfg.filament.segments),
        "model": cfg.fluid.model,
        "tensors": cfg.fluid.tensors,
        "solver_method": cfg.solver.method,
        "wall": int(cfg.wall),
        "wall_height": float(cfg.fluid.wall_height) if cfg.wall else float("nan"),
        "viscosity": float(cfg.fluid.viscosity),
        "bending_stiffness": float(cfg.filament.bending_stiffness),
        "drive_S": np.asarray(cfg.driving.S, dtype=float),
        "drive_A": np.asarray(cfg.driving.A, dtype=float),
        "drive_k": np.asarray(cfg.driving.k, dtype=float),
        "drive_angular_frequency": np.asarray(cfg.angular_frequencies, dtype=float),
        # a self-regulated (sliding-controlled) Cosserat rod has no driving frequency:
        # its beat frequency is an outcome, which the analysis then measures; its motors
        # bend it about d3, as the [driving] wave along d3 does
        "drive_frequency": 0.0 if self_regulated else float(cfg.drive_frequency),
        "drive_direction": 2 if self_regulated else int(cfg.drive_direction),
    }


def _self_regulated(cfg: SimulationConfig) -> bool:
    """Whether the rod beats on its own: the Cosserat rod under ``[axoneme] driving =
    "sliding_control"`` ([driving] then only sets the time unit of the step counts)."""
    return cfg.filament.model == "cosserat" and cfg.axoneme.driving == "sliding_control"


def _stored_config(text: str) -> tuple[SimulationConfig, bool]:
    """The configuration a run file was started with (its ``config_toml``), and whether it
    was written before ``[time] order`` existed: such a run took the BDF2, which is then
    its order (the default has since become the BDF3)."""
    import tomllib

    from flagellum.config import config_from_dict

    data = tomllib.loads(text)
    before = "order" not in data.get("time", {})
    if before:
        data.setdefault("time", {})["order"] = 2
    return config_from_dict(data), before


def _same_physics(stored: SimulationConfig, given: SimulationConfig) -> list[str]:
    """Keys that differ between two configs, ignoring the run length."""
    a = stored.to_dict()
    b = given.to_dict()
    for d in (a, b):
        for key in ("steps", "beat_cycles"):
            d["time"].pop(key, None)
    diffs = []
    for section in sorted(set(a) | set(b)):
        sa, sb = a.get(section, {}), b.get(section, {})
        for key in sorted(set(sa) | set(sb)):
            if sa.get(key) != sb.get(key):
                diffs.append(f"[{section}] {key}")
    return diffs


class _Interrupt(Exception):
    pass


def run(
    cfg: SimulationConfig,
    path: str | os.PathLike[str] | None = None,
    *,
    resume: bool = False,
    force: bool = False,
    progress: Callable[[float, float, int], None] | None = None,
    commit_interval: float | None = None,
) -> RunResult:
    """Run a simulation, writing it to ``path`` as it goes.

    Parameters
    ----------
    cfg : SimulationConfig
        Settings.
    path : path-like, optional
        Output run (``RUN.nc``: a run folder of NetCDF-4 files appended as the run goes,
        ``docs/trajectory-format.md``; read it with :func:`flagellum.store.open_run`).
        Without it the trajectory is kept in memory and returned as ``RunResult.dataset``.
    resume : bool
        Continue the run in ``path`` from its checkpoint instead of starting anew.
        The configuration must match the stored one except for the run length.
    force : bool
        Replace an existing file at ``path`` (finished or not) with a new run. Without
        it (and without ``resume``) an existing file is refused.
    progress : callable, optional
        Called as ``progress(fraction_done, time, steps)`` after every step.
    commit_interval : float, optional
        Minimum wall-clock seconds between two commits to the run folder; by default the
        environment variable ``FLAGELLUM_COMMIT_INTERVAL``, else 2 s.

    Returns
    -------
    RunResult

    Raises
    ------
    OutputExistsError
        If ``path`` exists and neither ``resume`` nor ``force`` is given.
    ResumeError
        If ``resume`` is given and the file cannot be continued with ``cfg``.

    Notes
    -----
    BLAS is set to one thread for the process (:mod:`flagellum.blas_threads`): the
    solver's dense algebra is on (6N, 6N) matrices, for which threads only cost time
    (50x slower with a loaded machine), sweeps run one simulation per core, and the last
    digits of a run must not depend on where it ran.
    """
    if path is not None and not resume and not force and Path(path).exists():
        raise OutputExistsError(
            f"{path} already exists: pass force=True to replace it with a new run, or "
            "resume=True to continue it (flagellum simulate: --force / --resume)"
        )
    one_blas_thread()
    return _run(cfg, path, resume=resume, progress=progress, commit_interval=commit_interval)


def _run(cfg, path, *, resume, progress, commit_interval) -> RunResult:
    if commit_interval is None:
        commit_interval = float(os.environ.get("FLAGELLUM_COMMIT_INTERVAL", "2.0"))
    control = make_control(cfg)
    stepper = build_stepper(cfg)
    attrs = file_attributes(cfg)
    n = cfg.filament.segments
    to_file = path is not None
    target = Path(path) if to_file else None
    cosserat = cfg.filament.model == "cosserat"
    extras = frame_variables(n) if cosserat else None  # the model's per-frame variables
    if resume:
        if not to_file:
            raise ResumeError("resume needs the path of the run file to continue")
        if not target.exists():
            raise ResumeError(f"cannot resume: {target} does not exist")
        try:
            checkpoint, stored = read_checkpoint(target, CosseratState if cosserat else None)
        except RunFileError as exc:
            old = ""
            if cosserat and "no checkpoint group" in str(exc):
                old = (" (Cosserat runs written before their checkpoint existed cannot be "
                       "continued: run it again with --force)")
            raise ResumeError(f"cannot resume: {exc}{old}") from exc
        stored_cfg, before_order = _stored_config(str(stored["config_toml"]))
        diffs = _same_physics(stored_cfg, cfg)
        if diffs:
            hint = ""
            if before_order and "[time] order" in diffs:
                hint = ('; it was started before [time] order existed, with the BDF2 and the '
                        'driving at the start of each step: add [time] order = 2 and '
                        'driving_time = "start" to continue it')
            raise ResumeError(
                f"cannot resume {target}: the configuration differs from the one it was "
                f"started with in {', '.join(diffs)}; only the run length may change{hint}"
            )
        try:
            writer = RunWriter.reopen(target, checkpoint.frames, commit_interval=commit_interval,
                                      extras=extras)
        except (RunFileError, OSError) as exc:
            raise ResumeError(str(exc)) from exc
        state = checkpoint.state
        stepper.restore_jacobian(checkpoint.inverse, checkpoint.inverse_step, checkpoint.stale)
        stepper.restore_predictor(checkpoint.predictor)
        control.restore(checkpoint.control)
        unconverged_since_frame = checkpoint.unconverged_since_frame
    else:
        state = initial_state(cfg)
        if to_file:  # run() refused an existing output unless force=True
            try:
                remove_run(target)
            except RunFileError as exc:  # a folder that is not a run is never deleted
                raise OutputExistsError(str(exc)) from None
        writer = RunWriter(target, n, attrs, commit_interval=commit_interval, extras=extras)
        writer.add(state, 0, 0)
        unconverged_since_frame = 0
    retries_since_frame = 0
    status = "running"
    settle = _settle_monitor(cfg, target if resume else None, writer)

    def _checkpoint() -> Checkpoint:
        inverse, inverse_step, stale = stepper.jacobian_state()
        return Checkpoint(state=state, inverse=inverse, inverse_step=inverse_step, stale=stale,
                          frames=writer.frames, control=control.state(),
                          unconverged_since_frame=unconverged_since_frame,
                          predictor=stepper.predictor_state())

    # A SIGINT/SIGTERM is only noted here; the stepping loop looks for it between steps
    # and stops there (``_Interrupt``, caught below), so a signal never lands inside an
    # import, a write or a commit (raised there, it had left a half-imported extension
    # module behind: "KeyError: '__reduce_cython__'" in the interrupt's own commit). A
    # signal after that, or outside the loop (while the interrupt saves the run, or as it
    # ends), becomes the same KeyboardInterrupt once the run is saved.
    pending: list[str] = []

    def _on_signal(signum, frame):  # noqa: ARG001
        pending.append(signal.Signals(signum).name)

    previous_handlers = {}
    if to_file:
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                previous_handlers[sig] = signal.signal(sig, _on_signal)
            except ValueError:  # not in the main thread
                pass
    two_a = 2.0 * cfg.filament.radius
    try:
        if pending:  # a signal came before the loop could stop on it
            raise _Interrupt(pending[0])
        if to_file:
            writer.commit(_checkpoint(), status)
        while not control.finished(state):
            if pending:  # between two steps: nothing is half-done
                raise _Interrupt(pending[0])
            try:
                new, report = stepper.advance(state, control.next_time(state))
            except StepFailure as exc:
                status = f"failed: {exc}"
                break
            if not control.accept(state, new, report):
                continue
            state = new
            retries_since_frame += report.retries
            unconverged_since_frame += report.unconverged
            if control.saves(state):
                writer.add(state, report.iterations, retries_since_frame,
                           unconverged_since_frame)
                retries_since_frame = 0
                unconverged_since_frame = 0
                if to_file and writer.due():
                    writer.commit(_checkpoint(), status)
                if settle is not None:
                    settle.add(state.time, state.positions)
                    settled = settle.settled(state.time)
                    if settled is not None:
                        status = settled
                        break
            if progress is not None:
                progress(control.fraction(state), state.time, state.step)
            below = below_wall_limit(state.positions, cfg.filament.radius) if cfg.wall else None
            if below is not None:
                low, z = below
                status = (
                    f"stopped: segment {low} reached height {z:.4g} above the wall at "
                    f"t = {state.time:.6g}, below 2a = {two_a:.4g}, the limit of validity "
                    "of the wall hydrodynamics"
                )
                break
        else:
            status = "completed"
    except _Interrupt as exc:
        status = f"interrupted by {exc}"
        if to_file:
            writer.commit(_checkpoint(), status)
        raise KeyboardInterrupt(status) from None
    finally:
        for sig, handler in previous_handlers.items():
            signal.signal(sig, handler)
    if to_file:
        writer.commit(_checkpoint(), status)
    if pending:  # a signal as the run ended: saved as it is, then the interrupt
        raise KeyboardInterrupt(f"interrupted by {pending[0]} as the run ended ({status})")
    if to_file:
        return RunResult(status, writer.frames, state.step, target)
    return RunResult(status, writer.frames, state.step, None,
                     frames_dataset(writer.arrays(), {**writer.attributes, "status": status},
                                    None if extras is None else
                                    {k: dict(v[2]) for k, v in extras.variables.items()}))


def _settle_monitor(cfg: SimulationConfig, resumed: Path | None,
                    writer: RunWriter) -> SettleMonitor | None:
    """The settle stop of ``[time] settle_beats`` (None without it), fed the saved frames
    (those of the run folder ``resumed``, one chunk at a time, else the writer's)."""
    from flagellum.config import DEFAULT_SETTLE_TOLERANCE

    beats = cfg.time.settle_beats
    if beats is None or cfg.beat_period is None:
        return None
    tol = cfg.time.settle_tolerance or DEFAULT_SETTLE_TOLERANCE
    monitor = SettleMonitor(beats, tol * cfg.length, cfg.beat_period, cfg.length)
    for saved in iter_run_chunks(resumed) if resumed is not None else [writer.arrays()]:
        for t, pos in zip(saved["time"], saved["position"], strict=True):
            monitor.add(float(t), pos)
    return monitor


def simulate(cfg: SimulationConfig, path: str | os.PathLike[str] | None = None,
             **kwargs) -> xr.Dataset:
    """Run a simulation and return its trajectory as an :class:`xarray.Dataset`.

    Parameters
    ----------
    cfg : SimulationConfig
        Settings.
    path : path-like, optional
        Also write the run folder there (as ``flagellum simulate`` does).
    **kwargs
        Passed to :func:`run` (``resume``, ``force``, ``progress``). An existing file at
        ``path`` is refused (:class:`OutputExistsError`) unless ``resume=True`` or
        ``force=True``.

    Returns
    -------
    xarray.Dataset
        ``position`` (time, segment, xyz), ``quaternion`` (time, segment, wxyz),
        ``iterations``, ``retries``, ``step``; attributes as in the file, with ``status``.
        A ``[filament] model = "cosserat"`` run also has ``sliding``, ``active_force``
        (time, segment) and ``shear`` (time, joint, d123) (:mod:`flagellum.cosserat.store`).
    """
    result = run(cfg, path, **kwargs)
    if result.dataset is not None:
        return result.dataset
    return open_run(result.path)
