"""``flagellum units``: a sperm in µm, mPa·s, pN·µm² and Hz to the model's S and A, and back."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from flagellum.cli._app import app
from flagellum.cli._errors import EXIT_BAD_INPUT, fail

_FLAGS = {"length_um": "--length", "viscosity_mpas": "--viscosity",
          "bending_stiffness_pn_um2": "--stiffness", "frequency_hz": "--frequency",
          "moment_amplitude_pn_um": "--moment", "S": "--S", "A": "--A"}


@app.command("units")
def units_command(
    length: Annotated[float, typer.Option("--length", help="Flagellum length L, µm.")],
    stiffness: Annotated[
        float, typer.Option("--stiffness", help="Bending stiffness K_B, pN·µm² (1e-24 N·m²).")
    ],
    viscosity: Annotated[
        float, typer.Option("--viscosity", help="Fluid viscosity μ, mPa·s (= cP; water 1).")
    ] = 1.0,
    frequency: Annotated[
        float | None, typer.Option("--frequency", help="Drive (beat) frequency f, Hz.")
    ] = None,
    moment: Annotated[
        float | None, typer.Option("--moment", help="Active moment amplitude M0, pN·µm.")
    ] = None,
    s: Annotated[
        float | None, typer.Option("--S", help="Sperm number, instead of --frequency.")
    ] = None,
    a: Annotated[
        float | None, typer.Option("--A", help="Moment amplitude number, instead of --moment.")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Convert between a physical sperm and the dimensionless model (S, A, scales).

    S = L (μ 2π f / K_B)^(1/4), A = M0 L / K_B; the time unit of the thesis's
    configuration (L = μ = K_B = 1) is μ L⁴ / K_B. Give --frequency or --S, and
    --moment or --A; the other of each pair is computed.
    """
    from flagellum.units import scales

    if frequency is None and s is None:
        fail("give the drive frequency (--frequency HZ) or the sperm number (--S)",
             code=EXIT_BAD_INPUT)
    try:
        sc = scales(length, viscosity, stiffness, frequency, moment, S=s, A=a)
    except ValueError as exc:
        message = str(exc)
        for name, flag in _FLAGS.items():
            message = message.replace(f"{name} must", f"{flag} must")
        fail(message, code=EXIT_BAD_INPUT)
    out = {"length_um": length, "viscosity_mpas": viscosity,
           "bending_stiffness_pn_um2": stiffness, **sc.to_dict()}
    if as_json:
        typer.echo(json.dumps(out))
        return
    typer.echo(f"S = {sc.S:.4g}   (drive {sc.frequency_hz:.4g} Hz, period {sc.period_s:.4g} s)")
    if sc.A is not None:
        typer.echo(f"A = {sc.A:.4g}   (moment amplitude {sc.moment_amplitude_pn_um:.4g} pN·µm)")
    typer.echo(f"time: μ L⁴ / K_B = {sc.elastohydrodynamic_time_s:.4g} s, the time unit of a "
               f"configuration with L = μ = K_B = 1")
    typer.echo(f"length: {sc.length_scale_um:.4g} µm per unit (L = 1)")
    typer.echo(f"[physical] length_um = {length:g}, viscosity_mpas = {viscosity:g}, "
               f"bending_stiffness_pn_um2 = {stiffness:g}, frequency_hz = {sc.frequency_hz:.6g}"
               + (f", moment_amplitude_pn_um = {sc.moment_amplitude_pn_um:.6g}"
                  if sc.moment_amplitude_pn_um else ""))
