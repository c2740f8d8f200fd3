"""``flagellum simulate``: run a configuration and write its trajectory file."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from flagellum.cli._app import app
from flagellum.cli._errors import EXIT_BAD_INPUT, EXIT_CANNOT_WRITE, EXIT_EARLY_STOP, fail
from flagellum.cli._output import check_output, interrupted, write_failed
from flagellum.stops import stop_reason
from flagellum.store import is_resumable, is_run_folder, partial_folder, run_exists


def _progress_bar(period: float | None):
    """A rich progress bar on a terminal (stderr); ``None`` when not a terminal."""
    if not sys.stderr.isatty():
        return None, None
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    progress = Progress(
        TextColumn("[bold]simulate"),
        BarColumn(),
        TaskProgressColumn(),
        TextColumn("{task.fields[steps]} steps"),
        TextColumn("{task.fields[beats]}"),
        TimeElapsedColumn(),
        TextColumn("elapsed,"),
        TimeRemainingColumn(),
        TextColumn("left"),
        console=Console(stderr=True),
        transient=False,
    )
    task = progress.add_task("run", total=1.0, beats="", steps=0)

    def update(fraction: float, t: float, steps: int) -> None:
        beats = f"{t / period:.2f} beats" if period else f"t = {t:.4g}"
        progress.update(task, completed=fraction, beats=beats, steps=steps)

    return progress, update


@app.command()
def simulate(
    config: Annotated[
        Path | None,
        typer.Argument(help="TOML configuration; every key has a default, so it may be left out."),
    ] = None,
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="NetCDF-4 file to write (default: CONFIG's name, "
                     ".nc); while the run goes, the folder OUTPUT.partial."),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue an interrupted run (OUTPUT.partial), "
                                            "or extend a finished one (OUTPUT).")
    ] = False,
    force: Annotated[
        bool, typer.Option("--force", help="Replace an existing OUTPUT with a new run.")
    ] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Simulate an internally driven Kirchhoff rod and write its trajectory (NetCDF-4)."""
    from flagellum.config import ConfigError, SimulationConfig, load_config

    try:
        cfg = load_config(config) if config is not None else SimulationConfig()
    except ConfigError as exc:
        fail(str(exc), code=2)
    if output is None:
        output = Path(config.stem + ".nc") if config is not None else Path("run.nc")
    if output.suffix.lower() not in (".nc", ".nc4", ".h5", ".hdf5"):
        fail(f"output {output} must end in .nc (NetCDF-4); got suffix {output.suffix!r}", code=2)
    if resume and force:
        fail("--resume and --force contradict each other: --resume continues OUTPUT, "
             "--force replaces it", code=EXIT_BAD_INPUT)
    # the run is OUTPUT once it has ended, OUTPUT.partial (a folder) while it is in progress
    exists = run_exists(output)
    if resume and not exists:
        fail(f"cannot resume: {output} does not exist", code=EXIT_BAD_INPUT)
    if resume:
        check_output(output.parent, force=True, folder=True)
    elif exists and not force and is_resumable(output):
        fail(f"cannot write {output}: an unfinished run of it is in {partial_folder(output)}; "
             "continue it with --resume, or pass --force to replace it with a new run",
             code=EXIT_CANNOT_WRITE)
    elif exists and not force and not output.exists():  # only a folder no commit completed
        write_failed(output, f"{partial_folder(output)} is in the way; pass --force to "
                             "replace it with a new run")
    elif is_run_folder(output):  # a run folder of an earlier version: replaced whole
        check_output(output.parent, force=True, folder=True)
        if not force:
            write_failed(output, "it already exists; pass --force to replace it "
                                 "(or --resume to continue it)")
    else:
        check_output(output, force=force, hint="(or --resume to continue it)")

    from flagellum.simulation import ResumeError, run

    bar, update = (None, None) if quiet else _progress_bar(cfg.beat_period)
    try:
        if bar is not None:
            with bar:
                result = run(cfg, output, resume=resume, force=force, progress=update)
        else:
            result = run(cfg, output, resume=resume, force=force)
    except (ResumeError, ConfigError) as exc:  # ConfigError: an unusable [initial] start_from
        fail(str(exc), code=EXIT_BAD_INPUT)
    except KeyboardInterrupt as exc:
        kept = partial_folder(output) if partial_folder(output).exists() else output
        interrupted(f"every saved step is in {kept}; continue with --resume", how=str(exc))
    except OSError as exc:  # the disk filled up, the folder went away...
        write_failed(output, exc)
    # the optional settle and periodic stops: the run ended as asked
    settled = stop_reason(result.status) in ("settled", "periodic")
    if not result.completed and not settled:  # wall contact, or no convergence: status says why
        fail(f"the run ended early: {result.status}. The {result.frames} frames computed are "
             f"in {output} (its status attribute says why).", code=EXIT_EARLY_STOP)
    typer.echo(f"{result.status}: {result.steps} steps, {result.frames} frames written to "
               f"{output.resolve()}", err=True)

