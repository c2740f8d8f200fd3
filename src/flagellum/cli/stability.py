"""``flagellum stability``: linear out-of-plane stability of the planar beat at one point."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import typer

from flagellum.cli._app import app
from flagellum.cli._errors import fail
from flagellum.cli._output import check_output, write_failed
from flagellum.store.atomic import replaced_atomically


@app.command()
def stability(
    s: Annotated[float, typer.Option("--S", help="Sperm number S of the driving along d3.")],
    a: Annotated[float, typer.Option("--A", help="Dimensionless amplitude A.")],
    k: Annotated[float, typer.Option("--k", help="Wavenumber k (rad per length, e.g. 12.566).")],
    model: Annotated[str, typer.Option(
        "--model", help="Hydrodynamics: rft (local drag) or rpy (free space).")] = "rft",
    tensors: Annotated[str | None, typer.Option(
        "--tensors", help="RPY couplings: swan-brady or authors (only with --model rpy).")] = None,
    beats: Annotated[int, typer.Option(
        "--beats", help="Beats over which the thesis's norm growth is measured.")] = 5,
    config: Annotated[Path | None, typer.Option(
        "--config", help="TOML configuration for the filament and fluid (driving from the flags).",
    )] = None,
    steps: Annotated[int, typer.Option("--steps", help="Radau IIA steps per period.")] = 200,
    figure: Annotated[Path | None, typer.Option(
        "--figure", help="PNG of the leading mode's shape and the norm history.")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite --figure.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Floquet multipliers of the out-of-plane dynamics about the periodic planar beat."""
    from flagellum.config import ConfigError, SimulationConfig, load_config
    from flagellum.stability.point import stability_point

    if model not in ("rft", "rpy"):
        fail(f"--model must be rft or rpy; got {model!r}", code=2)
    if tensors is not None and tensors not in ("swan-brady", "authors"):
        fail(f"--tensors must be swan-brady or authors; got {tensors!r}", code=2)
    for name, value in (("--S", s), ("--A", a), ("--k", k)):
        if not math.isfinite(value):
            fail(f"{name} must be a finite number; got {value!r}", code=2)
    if figure is not None:
        if figure.suffix.lower() != ".png":
            fail(f"--figure {figure} must end in .png", code=2)
        check_output(figure, force=force)
    try:
        base = load_config(config).to_dict() if config is not None else {}
        fluid = dict(base.get("fluid", {}), model=model)
        if tensors is not None:
            fluid["tensors"] = tensors
        base.update(fluid=fluid, driving={"S": [0.0, 0.0, s], "A": [0.0, 0.0, a],
                                          "k": [0.0, 0.0, k]})
        cfg = SimulationConfig(**{key: base[key] for key in ("filament", "fluid", "driving")
                                  if key in base})
        result = stability_point(cfg, beats=beats, steps=steps, details=figure is not None)
    except ConfigError as exc:
        fail(str(exc), code=2)
    except RuntimeError as exc:
        fail(str(exc), code=3)
    if figure is not None:
        from flagellum.viz.stability import mode_figure

        result, orbit, _, spectrum, history = result
        try:
            with replaced_atomically(figure, sync=False, keep_ending=True) as partial:
                mode_figure(result, orbit, spectrum, history, partial)
        except OSError as exc:
            write_failed(figure, exc)
    if as_json:
        typer.echo(json.dumps(result, indent=2))
        return
    verdict = "stable" if result["stable"] else "UNSTABLE"
    typer.echo(
        f"S = {s:g}, A = {a:g}, k = {k:.6g} ({model}): planar beat {verdict}; leading Floquet "
        f"multiplier |μ| = {result['leading_multiplier']:.6g} per beat "
        f"(rate {result['growth_rate_per_beat']:+.4g}); thesis's norm growth over {beats} "
        f"beats {result['growth']:.4g}; rigid-body multipliers "
        + ", ".join(f"{m:.6f}" for m in result["rigid_body_multipliers"])
    )
