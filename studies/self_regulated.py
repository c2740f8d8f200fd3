"""The self-regulated flagellum of thesis ch. 8 against viscosity and near a wall.

Reads a filled catalogue of ``examples/sweeps/self-regulated-viscosity.toml`` or
``self-regulated-wall.toml`` (the sliding-controlled Cosserat rod, docs/reports/cosserat.md) and
tables, per run, what the sweep's analysis says (beat type, measured beat frequency,
swimming speed, out-of-plane extent) beside what only the Cosserat run file holds: the
amplitude of the sliding Δ and of the motors' force over the analysed beats. The
emergent beat is placed on the thesis's maps by its sperm number
``S_beat = L (μ ω / K_B)^(1/4)`` with ω = 2π × the measured frequency (the thesis's S
is the driving frequency's; here nothing drives at a set frequency), and by the
Camalet–Jülicher frequency ``ω̄ = ω ζ⊥ L⁴ / K_B`` (ζ⊥ the RFT normal drag).

    python -m studies.self_regulated CATALOGUE [--json OUT.json] [--figure OUT.png]
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from studies._common import catalogue_arguments


def run_row(catalogue: Path, row: dict[str, str], axes: list[str]) -> dict[str, Any]:
    """One run: its axis values, the analysis's entries and the sliding amplitudes.

    Parameters
    ----------
    catalogue : Path
        The sweep's catalogue folder.
    row : dict
        Its row of ``runs.csv`` (values parsed, :func:`flagellum.sweep.read_table`).
    axes : list of str
        The sweep's axis keys (the first columns of the table).

    Returns
    -------
    dict
        The axis values; ``status``, ``reason``, ``beat_type``, ``beat_frequency``
        (cycles per time unit), ``S_beat``, ``omega_bar``, ``swimming_speed`` (L per
        time unit), ``out_of_plane_extent`` (σ3/L), ``mean_curvature`` (1/L),
        ``sliding_amplitude`` (max |Δ| over the analysed frames, L), ``force_amplitude``
        (max |f^a|, force/length; both None for a Kirchhoff run), ``final_head_height``
        (L, mean of the last 10 % of the frames; None in free space) and
        ``steps_failed`` (retries over the run).
    """
    from flagellum.config import config_from_toml
    from flagellum.cosserat.onset import rft_normal_drag
    from flagellum.store import open_run

    out: dict[str, Any] = {key: row[key] for key in axes}
    out.update(status=row["status"], reason=row.get("reason"), beat_type=row.get("beat_type"))
    f = row.get("beat_frequency_per_time")
    out["beat_frequency"] = f
    out["swimming_speed"] = row.get("swimming_speed_per_time")
    out["out_of_plane_extent"] = row.get("out_of_plane_extent")
    out["mean_curvature"] = row.get("mean_curvature")
    for key in ("S_beat", "omega_bar", "sliding_amplitude", "force_amplitude",
                "final_head_height", "steps_failed"):
        out[key] = None
    if not row.get("run_file"):
        return out
    ds = open_run(catalogue / row["run_file"])
    cfg = config_from_toml(ds.attrs["config_toml"])
    mu, kb, length = cfg.fluid.viscosity, cfg.filament.bending_stiffness, cfg.length
    if f:
        omega = 2.0 * math.pi * f
        out["S_beat"] = length * (mu * omega / kb) ** 0.25
        out["omega_bar"] = omega * rft_normal_drag(cfg.filament.radius, length, mu) \
            * length**4 / kb
    t0 = float(row.get("time_start") or 0.0)
    use = ds.time.values >= t0
    if "sliding" in ds:  # a Cosserat run (the prescribed-moment Kirchhoff rod has none)
        out["sliding_amplitude"] = float(np.abs(ds.sliding.values[use]).max())
        out["force_amplitude"] = float(np.abs(ds.active_force.values[use]).max())
    out["steps_failed"] = int(ds.retries.values.sum())
    if cfg.wall:
        z = ds.position.values[:, 0, 2]
        out["final_head_height"] = float(z[-max(1, z.size // 10):].mean() / length)
    return out


def table(catalogue: Path) -> tuple[list[str], list[dict[str, Any]]]:
    """The sweep's axis keys and :func:`run_row` for every point of the catalogue."""
    from flagellum.sweep import read_table

    rows, spec = read_table(catalogue)
    axes = list(spec.get("keys") or spec["axes"])
    return axes, [run_row(catalogue, row, axes) for row in rows]


def figure(axes: list[str], rows: list[dict[str, Any]], path: Path) -> None:
    """Beat frequency, sliding amplitude and swimming speed against the last axis (the
    runs that are done; a failed run's partial record is left out)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x_key = axes[-1]
    groups = sorted({tuple(r[k] for k in axes[:-1]) for r in rows})
    fig, panels = plt.subplots(1, 3, figsize=(11, 3.4))
    for i, group in enumerate(groups):
        pts = sorted(((r[x_key], r) for r in rows if r["status"] == "done"
                      and tuple(r[k] for k in axes[:-1]) == group), key=lambda p: p[0])
        label = ", ".join(str(g) for g in group) or None
        for ax, key, name in zip(panels, ("beat_frequency", "sliding_amplitude",
                                          "swimming_speed"),
                                 ("beat frequency (cycles per time unit)",
                                  "max |Δ| (L)", "swimming speed (L per time unit)"),
                                 strict=True):
            xs = [x for x, r in pts if r[key] is not None]
            ys = [r[key] for _, r in pts if r[key] is not None]
            ax.plot(xs, ys, "o-", color=f"C{i}", label=label)
            for x, r in pts:
                if r[key] is not None and r["beat_type"] not in ("planar", None):
                    ax.annotate(str(r["beat_type"]), (x, r[key]), fontsize=6)
            ax.set_xlabel(x_key)
            ax.set_ylabel(name)
    if groups and groups[0]:
        panels[0].legend(fontsize=7)
    fig.suptitle("self-regulated Cosserat flagellum (ch. 8): the emergent beat")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    args = catalogue_arguments(__doc__, "self-regulated", argv)
    axes, rows = table(args.catalogue)
    for r in rows:
        print("  ".join(f"{k}={r[k]}" for k in axes), r["status"], r["beat_type"],
              *(f"{k}={r[k]:.4g}" for k in ("beat_frequency", "S_beat", "omega_bar",
                                             "sliding_amplitude", "swimming_speed",
                                             "out_of_plane_extent", "final_head_height")
                if isinstance(r[k], float)), r["reason"] or "")
    if args.json is not None:
        args.json.write_text(json.dumps({"axes": axes, "runs": rows}, indent=1) + "\n")
    if args.figure is not None:
        figure(axes, rows, args.figure)


if __name__ == "__main__":
    main()
