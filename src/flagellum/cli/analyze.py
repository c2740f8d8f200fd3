"""``flagellum analyze``, ``flagellum plot`` and ``flagellum animate``.

All three read any NetCDF/HDF5 file with ``time`` and ``position`` in its root
group (see ``docs/analysis.md``). Bad input gives a one-paragraph message on
stderr and exit status 2; an unexpected failure exit status 1 (set
``FLAGELLUM_DEBUG=1`` for the traceback).
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer

from flagellum.cli import app

SKIP_HELP = "Beat cycles discarded at the start (transient) before analysing."
DRIVE_HELP = (
    "Angular driving frequency (rad per time unit of the file, like the thesis's "
    "omega = S^4 K_B / (mu L^4)); overrides the file's drive_frequency attribute."
)


def _fail(message: str, code: int = 2) -> None:
    message = " ".join(str(message).split())  # one paragraph
    typer.echo(f"flagellum: {message}", err=True)
    raise typer.Exit(code)


def _guard(fn: Callable[[], Any]) -> Any:
    from flagellum.analysis.io import TrajectoryError

    try:
        return fn()
    except typer.Exit:
        raise
    except TrajectoryError as exc:
        _fail(f"cannot analyse this input: {exc}")
    except (OSError, KeyError, ValueError) as exc:
        if os.environ.get("FLAGELLUM_DEBUG"):
            raise
        _fail(f"cannot analyse this input: {type(exc).__name__}: {exc}")
    except Exception as exc:  # a bug: say so, without a traceback unless asked
        if os.environ.get("FLAGELLUM_DEBUG"):
            raise
        _fail(
            f"unexpected error ({type(exc).__name__}: {exc}); rerun with FLAGELLUM_DEBUG=1 "
            "for the traceback and report it.",
            code=1,
        )
    return None


def _summary(report: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    def fmt(v: Any) -> str:
        if v is None:
            return "n/a"
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v[:4]) + (", ..." if len(v) > 4 else "") + "]"
        return str(v)

    table = Table(title=f"beat analysis of {report.get('source') or 'data'}", show_header=False)
    table.add_column("quantity", style="bold")
    table.add_column("value")
    rows = [
        ("beat type", f"{report['beat_type']} (confidence {fmt(report['beat_type_confidence'])})"),
        ("reason", report["beat_type_reason"]),
        ("beat frequency / drive", fmt(report["beat_frequency"])),
        ("beat frequency (cycles/time)", fmt(report["beat_frequency_hz"])),
        ("curvature used for POD", report["curvature_source"]),
        ("POD variance", fmt(report["pod_variance"])),
        ("swimming speed (L/beat)", fmt(report["swimming_speed"])),
        ("roll rate (turns/beat)", f"{fmt(report['roll_rate'])} ({report['roll_direction']})"),
        ("mean curvature", fmt(report["mean_curvature"])),
        ("mean |torsion|", fmt(report["mean_abs_torsion"])),
        ("out-of-plane extent", fmt(report["out_of_plane"])),
        ("cycles analysed", fmt(report["cycles_analysed"])),
    ]
    if report.get("wall"):
        rows += [
            ("beat plane / wall angle (deg)", fmt(report["beat_plane_wall_angle_deg"])),
            ("accumulation height (L)", fmt(report["accumulation_height"])),
            ("", report.get("accumulation_reason") or ""),
        ]
    for k, v in rows:
        table.add_row(k, v)
    Console().print(table)
    for note in report.get("notes", []):
        Console(stderr=True).print(f"note: {note}")


Skip = Annotated[float, typer.Option("--skip-cycles", min=0.0, help=SKIP_HELP)]
Drive = Annotated[float | None, typer.Option("--drive-frequency", help=DRIVE_HELP)]


@app.command("analyze")
def analyze_command(
    path: Annotated[
        Path, typer.Argument(help="Trajectory file (NetCDF/HDF5 with time and position).")
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    skip_cycles: Skip = 0.0,
    drive_frequency: Drive = None,
) -> None:
    """Classify the beat and measure frequency, POD, swimming, roll and wall height."""
    from flagellum.analysis import analyze

    report = _guard(lambda: analyze(path, skip_cycles=skip_cycles, drive_frequency=drive_frequency))
    if as_json:
        sys.stdout.write(json.dumps(report, allow_nan=False) + "\n")
    else:
        _summary(report)


@app.command("plot")
def plot_command(
    path: Annotated[Path, typer.Argument(help="Trajectory file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Output directory.")] = Path(
        "figures"
    ),
    skip_cycles: Skip = 0.0,
    drive_frequency: Drive = None,
    dpi: Annotated[int, typer.Option("--dpi", min=20, help="Resolution of the PNGs.")] = 120,
) -> None:
    """Write the paper figures (beat cycle, kymographs, POD, limit cycle, spectra, head) as PNG."""
    from flagellum.analysis import compute
    from flagellum.viz.plots import save_figures

    def run() -> list[Path]:
        a = compute(path, skip_cycles=skip_cycles, drive_frequency=drive_frequency)
        return save_figures(a, output, dpi=dpi)

    for p in _guard(run):
        typer.echo(str(p))


@app.command("animate")
def animate_command(
    path: Annotated[Path, typer.Argument(help="Trajectory file.")],
    output: Annotated[
        Path, typer.Option("-o", "--output", help="Output .mp4 (ffmpeg) or .gif (pillow).")
    ] = Path("beat.mp4"),
    fps: Annotated[int, typer.Option("--fps", min=1, help="Frames per second.")] = 20,
    cycles: Annotated[
        float | None,
        typer.Option("--cycles", min=0.0, help="Show only the last CYCLES beat cycles."),
    ] = None,
    max_frames: Annotated[
        int, typer.Option("--max-frames", min=2, help="At most this many frames.")
    ] = 240,
    skip_cycles: Skip = 0.0,
    drive_frequency: Drive = None,
) -> None:
    """Animate the beat in the lab frame and in the swimmer's frame."""
    from flagellum.viz.animate import animate

    if output.suffix.lower() not in (".mp4", ".m4v", ".mov", ".gif"):
        _fail(f"cannot write '{output}': the animation must be a .mp4 or .gif file.")
    done = _guard(
        lambda: animate(
            path,
            output,
            fps=fps,
            cycles=cycles,
            max_frames=max_frames,
            skip_cycles=skip_cycles,
            drive_frequency=drive_frequency,
        )
    )
    typer.echo(str(done))
