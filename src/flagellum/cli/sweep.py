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
) -> None:
    """Run a phase map or parameter walk: one run per point, one table (CATALOGUE/runs.csv).

    Finished runs are skipped, interrupted ones resumed, failed ones recorded with their
    reason. Exit codes: 0 every point done or failed (see the table), 2 bad sweep file or
    options, 4 catalogue not writable, 130 interrupted (run the same command to go on).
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
