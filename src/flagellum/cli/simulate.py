"""``flagellum simulate``: run a configuration and write its trajectory file."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from flagellum.cli import app
from flagellum.cli._errors import fail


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
        typer.Option("--output", "-o", help="NetCDF file to write (default: CONFIG's name, .nc)."),
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue an interrupted run in OUTPUT.")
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
    if not output.parent.exists():
        fail(f"cannot write {output}: the folder {output.parent} does not exist", code=2)
    if resume and not output.exists():
        fail(f"cannot resume: {output} does not exist", code=2)
    if not resume and output.exists() and _resumable(output):
        fail(
            f"{output} holds an unfinished run; continue it with --resume, or delete it first "
            "to start again",
            code=2,
        )

    from flagellum.simulation import ResumeError, run

    bar, update = (None, None) if quiet else _progress_bar(cfg.beat_period)
    try:
        if bar is not None:
            with bar:
                result = run(cfg, output, resume=resume, progress=update)
        else:
            result = run(cfg, output, resume=resume)
    except (ResumeError, ConfigError) as exc:  # ConfigError: an unusable [initial] start_from
        fail(str(exc), code=2)
    except KeyboardInterrupt as exc:
        fail(f"{exc}; every saved step is in {output}; continue with --resume", code=130)
    if result.status.startswith("failed"):
        fail(f"{result.status}. The {result.frames} frames saved so far are in {output}.", code=1)
    typer.echo(f"{result.status}: {result.steps} steps, {result.frames} frames written to "
               f"{output.resolve()}", err=True)


def _resumable(path: Path) -> bool:
    """Whether ``path`` is a flagellum run file that did not finish."""
    try:
        import h5py

        with h5py.File(path, "r") as f:
            status = f.attrs.get("status")
            has_checkpoint = "checkpoint" in f
    except OSError:
        return False
    if isinstance(status, bytes):
        status = status.decode()
    return bool(has_checkpoint) and status is not None and not (
        str(status) == "completed" or str(status).startswith(("stopped", "failed"))
    )
