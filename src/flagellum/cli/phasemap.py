"""``flagellum phasemap``: draw a sweep catalogue as a phase map, or two as a difference map."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from flagellum.cli._app import app
from flagellum.cli._errors import fail
from flagellum.cli._output import check_output, write_failed
from flagellum.store.atomic import replaced_atomically

_SUFFIXES = (".png", ".pdf", ".svg")


@app.command()
def phasemap(
    catalogue: Annotated[Path, typer.Argument(help="Sweep catalogue (directory with runs.csv).")],
    other: Annotated[Path | None, typer.Argument(
        help="A second catalogue: draw where the two differ (RPY vs RFT, two "
             "resolutions, authors' vs correct couplings).")] = None,
    output: Annotated[Path | None, typer.Option(
        "--output", "-o", help="Image to write (.png, .pdf or .svg).")] = None,
    x: Annotated[str, typer.Option("--x", help="Dotted key on the horizontal axis.")]
        = "driving.S",
    y: Annotated[str, typer.Option("--y", help="Dotted key on the vertical axis.")]
        = "driving.A",
    growth: Annotated[bool, typer.Option(
        "--growth", help="Overlay the zero contour of the out-of-plane growth rate "
                         "(where the planar beat turns unstable).")] = False,
    no_highlight: Annotated[bool, typer.Option(
        "--no-highlight", help="Leave out the sweep file's \\[\\[highlight]] paths.")] = False,
    stability: Annotated[Path | None, typer.Option(
        "--stability", help="A \\[stability] sweep's catalogue: overlay the linear stability "
                            "boundary (leading Floquet multiplier = 1) and its unstable "
                            "points; --json gives it as stability_boundary.")] = None,
    title: Annotated[str | None, typer.Option("--title", help="Figure title.")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print the map's points as JSON on stdout.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Overwrite OUTPUT.")] = False,
) -> None:
    """Draw the beat type over two settings (S and A by default), one panel per k.

    Exit codes: 0 done, 2 bad input (no catalogue, unknown key), 4 OUTPUT exists (use
    --force) or cannot be written.
    """
    from flagellum.viz.phasemap import Catalogue, MapError, draw, points, stability_boundary

    if output is None and not as_json:
        fail("give --output/-o MAP.png, or --json for the points", code=2)
    if output is not None:
        if output.suffix.lower() not in _SUFFIXES:
            fail(f"output {output} must end in {', '.join(_SUFFIXES)}; got {output.suffix!r}",
                 code=2)
        check_output(output, force=force)
    try:
        cats = [Catalogue(catalogue)] + ([Catalogue(other)] if other is not None else [])
        for c in cats:
            c.check(x, y)
        linear = None if stability is None else Catalogue(stability)
        boundary = None if linear is None else stability_boundary(cats[0], linear, x, y)
        if as_json:
            out = {"catalogues": [str(c.path) for c in cats], "x": x, "y": y,
                   "points": points(cats, x, y)}
            if linear is not None:
                out["stability"] = str(linear.path)
                out["stability_boundary"] = boundary
            typer.echo(json.dumps(out, indent=1))
        if output is not None:
            try:
                with replaced_atomically(output, sync=False, keep_ending=True) as partial:
                    draw(cats, partial, x=x, y=y, growth=growth, highlight=not no_highlight,
                         title=title, stability=linear)
            except OSError as exc:
                write_failed(output, exc)
            typer.echo(f"map written to {output.resolve()}", err=True)
    except MapError as exc:
        fail(str(exc), code=2)
