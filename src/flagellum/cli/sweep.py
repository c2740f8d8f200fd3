"""``flagellum sweep``: expand a sweep file into runs, execute the missing ones, keep the table."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from flagellum.cli._app import app
from flagellum.cli._errors import fail
from flagellum.cli._output import terminate_as_interrupt


@app.command()
def sweep(
    sweep_file: Annotated[Path, typer.Argument(help="Sweep file (TOML): base, catalogue, "
                                               "skip_cycles, \\[axes]; see docs/sweeps.md.")],
    catalogue: Annotated[Path | None, typer.Option(
        "--catalogue", "-c", help="Catalogue directory, instead of the sweep file's "
                                  "'catalogue' (e.g. on a scratch file system).")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", "-j", min=1, help="Local worker processes (default: every core).")] = None,
    serial: Annotated[bool, typer.Option(
        "--serial", help="Run in this process, one run after another.")] = False,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", help="Address of a running Dask scheduler (tcp://host:8786): run "
                            "there instead of on the local cores.")] = None,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="Delete the failed points' files and run them again.")] = False,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="Print the plan (points, done, to run) and run nothing.")] = False,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print the outcome (counts, table path) as JSON on stdout.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress display.")] = False,
    full_run: Annotated[str | None, typer.Option(
        "--full-run", help="Simulate the whole run of the point with this run key (the "
                           "table's 'key' column) again, into --output, instead of the "
                           "sweep: what keep = \"analysed\" or \"record\" did not keep, "
                           "bitwise the same.")] = None,
    output: Annotated[Path | None, typer.Option(
        "--output", "-o", help="The run file of --full-run (RUN.nc).")] = None,
) -> None:
    """Run a phase map or parameter walk: one run per point, one table (CATALOGUE/runs.csv).

    Finished runs are skipped, interrupted ones resumed, failed ones recorded with their
    reason. Exit codes: 0 every point done or failed (see the table), 2 bad sweep file or
    options, 4 catalogue not writable, 130 interrupted (run the same command to go on).
    With --full-run KEY -o RUN.nc: the point's whole run only (exit 0, or 3 if it ended
    early as in the sweep).
    """
    from flagellum.config import ConfigError
    from flagellum.sweep import CatalogueError, load_sweep, run_sweep
    from flagellum.sweep.catalogue import build_table, counts
    from flagellum.sweep.runner import plan

    if sum([serial, scheduler is not None, workers is not None]) > 1:
        fail("choose one of --serial, --workers N and --scheduler ADDRESS", code=2)
    try:
        spec = load_sweep(sweep_file)
    except ConfigError as exc:
        fail(str(exc), code=2)
    if catalogue is not None:
        import dataclasses

        spec = dataclasses.replace(spec, catalogue=catalogue.resolve())
    if (full_run is None) != (output is None):
        fail("--full-run KEY and --output RUN.nc go together: the point's whole run is "
             "written to RUN.nc", code=2)
    if full_run is not None:
        _full_run(spec, full_run, output, quiet)
        return
    if dry_run:
        points = spec.points()
        todo = plan(spec, points) if spec.catalogue.exists() else points
        rows = build_table(spec, points) if spec.catalogue.exists() else []
        out = {"points": len(points), "to_run": len(todo), "catalogue": str(spec.catalogue),
               "counts": counts(rows) if rows else None,
               "invalid": [p.error for p in points if p.error]}
        typer.echo(json.dumps(out, indent=1))
        return
    try:
        # SIGTERM (a cluster job's time limit, `kill`) stops the sweep as Ctrl-C does: the
        # workers are asked to commit their runs, and the exit says what was kept
        with terminate_as_interrupt():
            result = run_sweep(spec, workers=workers, serial=serial, scheduler=scheduler,
                               retry_failed=retry_failed, quiet=quiet, stream=sys.stderr)
    except CatalogueError as exc:
        fail(str(exc), code=4)
    except KeyboardInterrupt:
        fail(f"interrupted; every saved step is in {spec.catalogue}; run the same command "
             "to go on", code=130)
    except OSError as exc:  # e.g. no Dask scheduler at that address
        fail(f"sweep failed: {exc}", code=2 if scheduler else 1)
    c = result.counts
    if as_json:
        typer.echo(json.dumps({"table": str(result.table), "counts": c,
                               "executed": result.executed}, indent=1))
    if not quiet:
        failed = [r for r in result.rows if r["status"] == "failed"]
        for r in failed[:10]:
            typer.echo(f"failed: {' '.join(f'{k}={r[k]}' for k in spec.keys)}: {r.get('reason')}",
                       err=True)
        typer.echo(f"{c['done']} done, {c['failed']} failed of {len(result.rows)} points "
                   f"({result.executed} run now); table {result.table}", err=True)


def _full_run(spec, key: str, output: Path, quiet: bool) -> None:
    """Simulate the whole run of the sweep point with run key ``key`` into ``output``."""
    from flagellum.blas_threads import one_blas_thread
    from flagellum.cli._errors import EXIT_EARLY_STOP
    from flagellum.simulation import OutputExistsError, run
    from flagellum.stops import stop_reason

    points = [p for p in spec.points() if p.key == key]
    if not points:
        fail(f"no point of {spec.source} has the run key {key!r}; the keys are the 'key' "
             f"column of {spec.catalogue / 'runs.csv'}", code=2)
    point = points[0]
    if point.config is None:
        fail(f"the point {key} has an invalid setting: {point.error}", code=2)
    if spec.stability is not None:
        fail("--full-run: a [stability] sweep simulates nothing; there is no run to make",
             code=2)
    one_blas_thread()  # as the sweep's workers: the same bits
    try:
        result = run(point.config, output)
    except OutputExistsError as exc:
        fail(str(exc), code=2)
    if not result.completed and stop_reason(result.status) not in ("settled", "periodic"):
        fail(f"the run ended early: {result.status} ({result.frames} frames in {output})",
             code=EXIT_EARLY_STOP)
    if not quiet:
        typer.echo(f"{result.status}: {result.frames} frames written to {output.resolve()}",
                   err=True)
