"""The time loop: schedule, stopping events, saving and resuming.

The problem a run solves (stepper, starting state, time grid) is assembled by
:func:`flagellum.problem.assemble`; this module steps it and writes it.

>>> from flagellum import SimulationConfig, simulate
>>> cfg = SimulationConfig(filament={"segments": 20}, time={"steps": 5})
>>> ds = simulate(cfg)          # an xarray.Dataset, or write a file with path=...
>>> ds.position.shape
(6, 20, 3)

Time grid (:mod:`flagellum.solver.control`). Without ``[output] per_beat`` the
run takes fixed steps of ``dt`` (an explicit ``dt``, the reference
``μΔL⁴/K_B``, or one period over ``steps_per_beat``); step ``k`` ends at exactly
``k · dt`` and every ``every``-th state is saved. With ``per_beat = P``
the frames are at exactly ``j T / P`` (``T`` the period of the fastest driving
component) and each frame interval is split into the fewest equal steps no
larger than ``dt``. With ``[time] adaptive = true`` the steps follow a
local error estimate and still land exactly on the frame times. The state at
``t = 0`` is always the first frame.
"""

from __future__ import annotations

import os
import signal
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from flagellum.blas_threads import one_blas_thread
from flagellum.config import SimulationConfig
from flagellum.problem import assemble
from flagellum.solver.stepper import StepFailure
from flagellum.stops import (
    PeriodicMonitor,
    SettleMonitor,
    below_wall_limit,
    head_below_wall_limit,
)
from flagellum.store import (
    Checkpoint,
    RunFileError,
    RunWriter,
    finish_run,
    frames_dataset,
    iter_run_chunks,
    open_run,
    partial_folder,
    prepare_resume,
    read_checkpoint,
    remove_run,
    run_exists,
    run_source,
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
        **_head_attributes(cfg),
    }


def _head_attributes(cfg: SimulationConfig) -> dict:
    """The head's attributes of a run file (none without a head)."""
    from flagellum.head import head_geometry

    head = head_geometry(cfg)
    if head is None:
        return {}
    out = head.to_attributes()
    out["head_semi_axes"] = np.asarray(out["head_semi_axes"], dtype=float)
    return out


def _self_regulated(cfg: SimulationConfig) -> bool:
    """Whether the rod beats on its own: the Cosserat rod under ``[driving] law =
    "sliding_control"`` ([driving] S then only sets the time unit of the step counts)."""
    return cfg.driving.law == "sliding_control"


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
    with warnings.catch_warnings():  # a stored old spelling is the file's, not the user's
        warnings.simplefilter("ignore", FutureWarning)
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
        Output run ``RUN.nc``: while the run goes, the folder ``RUN.nc.partial`` of
        NetCDF-4 files appended to (what a kill leaves, and ``resume`` continues); when
        it ends (completed, stopped or failed), one NetCDF-4 file ``RUN.nc`` in its place
        (``docs/trajectory-format.md``; ``xarray.open_dataset`` opens it, and
        :func:`flagellum.store.open_run` either form). Without it the trajectory is kept
        in memory and returned as ``RunResult.dataset``.
    resume : bool
        Continue the run at ``path`` from its checkpoint instead of starting anew: its
        in-progress folder, or a finished run's file (extended, e.g. to a later end time;
        a finished run with nothing left to do is left as it is). The configuration must
        match the stored one except for the run length.
    force : bool
        Replace an existing run at ``path`` (finished or not) with a new run. Without
        it (and without ``resume``) an existing run is refused.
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
    if path is not None and not resume and not force and run_exists(path):
        raise OutputExistsError(
            f"{path} already exists: pass force=True to replace it with a new run, or "
            "resume=True to continue it (flagellum simulate: --force / --resume)"
        )
    one_blas_thread()
    return _run(cfg, path, resume=resume, progress=progress, commit_interval=commit_interval)


def _run(cfg, path, *, resume, progress, commit_interval) -> RunResult:
    if commit_interval is None:
        commit_interval = float(os.environ.get("FLAGELLUM_COMMIT_INTERVAL", "2.0"))
    problem = assemble(cfg)
    control = problem.time_grid()
    stepper = problem.stepper
    attrs = file_attributes(cfg)
    n = cfg.filament.segments
    to_file = path is not None
    target = Path(path) if to_file else None
    rod = problem.bodies[0]
    head = getattr(problem.hydrodynamics, "head", None)
    extras = problem.frame_variables  # the rod model's or the head's per-frame variables
    if resume:
        if not to_file:
            raise ResumeError("resume needs the path of the run file to continue")
        if not run_exists(target):
            raise ResumeError(f"cannot resume: {target} does not exist")
        try:
            finish_run(target)  # a run killed as it was being made one file: finish that
        except RunFileError as exc:
            raise ResumeError(f"cannot resume: {exc}") from exc
        try:
            checkpoint, stored = read_checkpoint(target, rod.state_type)
        except RunFileError as exc:
            old = ""
            if cfg.filament.model == "cosserat" and "no checkpoint group" in str(exc):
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
        state = checkpoint.state
        stepper.restore_jacobian(checkpoint.inverse, checkpoint.inverse_step, checkpoint.stale)
        stepper.restore_predictor(checkpoint.predictor)
        stepper.restore_halving(checkpoint.halving)
        control.restore(checkpoint.control)
        unconverged_since_frame = checkpoint.unconverged_since_frame
        if run_source(target).is_file() and control.finished(state) and \
                stored.get("status") == "completed":  # a finished run, nothing to add
            return RunResult("completed", checkpoint.frames, state.step, target)
        try:
            writer = RunWriter.reopen(prepare_resume(target), checkpoint.frames,
                                      commit_interval=commit_interval, extras=extras)
        except (RunFileError, OSError) as exc:
            raise ResumeError(str(exc)) from exc
    else:
        state = problem.initial_state()
        if to_file:  # run() refused an existing output unless force=True
            try:
                remove_run(target)
            except RunFileError as exc:  # a folder that is not a run is never deleted
                raise OutputExistsError(str(exc)) from None
        writer = RunWriter(None if target is None else partial_folder(target), n, attrs,
                           commit_interval=commit_interval, extras=extras)
        writer.add(state, 0, 0)
        unconverged_since_frame = 0
    retries_since_frame = 0
    status = "running"
    settle = _fed(problem.settle_monitor(), writer.path if resume else None, writer)
    periodic = _fed(problem.periodic_monitor(), writer.path if resume else None, writer)

    def _checkpoint() -> Checkpoint:
        inverse, inverse_step, stale = stepper.jacobian_state()
        return Checkpoint(state=state, inverse=inverse, inverse_step=inverse_step, stale=stale,
                          frames=writer.frames, control=control.state(),
                          unconverged_since_frame=unconverged_since_frame,
                          predictor=stepper.predictor_state(),
                          halving=stepper.halving_state())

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
                    settle.add(state.time, state.positions, state.quaternions)
                    settled = settle.settled(state.time)
                    if settled is not None:
                        status = settled
                        break
                if periodic is not None:
                    periodic.add(state.time, state.positions, state.quaternions)
                    repeated = periodic.periodic(state.time)
                    if repeated is not None:
                        status = repeated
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
            gap = (head_below_wall_limit(state.positions, state.quaternions,
                                         cfg.filament.spacing, head, cfg.filament.radius)
                   if cfg.wall and head is not None else None)
            if gap is not None:
                status = (
                    f"stopped: the head came within {gap:.4g} of the wall at "
                    f"t = {state.time:.6g}, below a = {cfg.filament.radius:.4g} (contact)"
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
        # ended (completed, stopped, failed): the folder becomes the one file RUN.nc
        finish_run(target)
    if pending:  # a signal as the run ended: saved as it is, then the interrupt
        raise KeyboardInterrupt(f"interrupted by {pending[0]} as the run ended ({status})")
    if to_file:
        return RunResult(status, writer.frames, state.step, target)
    return RunResult(status, writer.frames, state.step, None,
                     frames_dataset(writer.arrays(), {**writer.attributes, "status": status},
                                    None if extras is None else
                                    {k: dict(v[2]) for k, v in extras.variables.items()}))


def _fed(monitor: SettleMonitor | PeriodicMonitor | None, resumed: Path | None,
         writer: RunWriter) -> SettleMonitor | PeriodicMonitor | None:
    """A stop fed the saved frames (those of the resumed run folder ``resumed``, one chunk
    at a time, else the writer's)."""
    if monitor is None:
        return None
    for saved in iter_run_chunks(resumed) if resumed is not None else [writer.arrays()]:
        for t, pos, quat in zip(saved["time"], saved["position"], saved["quaternion"],
                                strict=True):
            monitor.add(float(t), pos, quat)
    return monitor


def simulate(cfg: SimulationConfig, path: str | os.PathLike[str] | None = None,
             **kwargs) -> xr.Dataset:
    """Run a simulation and return its trajectory as an :class:`xarray.Dataset`.

    Parameters
    ----------
    cfg : SimulationConfig
        Settings.
    path : path-like, optional
        Also write the run there (as ``flagellum simulate`` does: one NetCDF-4 file once
        it ends, the folder ``RUN.nc.partial`` while it runs).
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
