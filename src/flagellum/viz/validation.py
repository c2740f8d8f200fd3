"""Figures of the validations (matplotlib without pyplot state), one per validation."""

from __future__ import annotations

import os
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["validation_figure"]

_STYLE = {"swan-brady": ("-", "o"), "authors": ("--", "x")}


def _figure(width: float, height: float, ncols: int) -> tuple[Figure, Any]:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(1, ncols, squeeze=False)[0]


def _doublet(result: dict[str, Any]) -> Figure:
    cases = list(dict.fromkeys((r["tensors"], r["radius"]) for r in result["rows"]))
    correct = [r for r in result["rows"] if r["tensors"] == "swan-brady"
               and r.get("reference_rotation_rate") is not None]
    correct = [r for r in correct if r["radius"] == correct[0]["radius"]] if correct else []
    fig, axes = _figure(5.0 * (len(cases) + bool(correct)), 4.0, len(cases) + bool(correct))
    colours: dict[float, Any] = {}
    for ax, (tensors, radius) in zip(axes, cases, strict=False):
        rows = [r for r in result["rows"] if r["tensors"] == tensors and r["radius"] == radius]
        for sep in sorted({r["r_over_a"] for r in rows}):
            mine = [r for r in rows if r["r_over_a"] == sep]
            (line,) = ax.plot([r["h_over_a"] for r in mine],
                              [r["rotation_rate"] for r in mine], marker=".",
                              label=f"r/a = {sep:g}")
            colours.setdefault(sep, line.get_color())
            ref = [r for r in mine if r.get("reference_rotation_rate") is not None]
            if tensors == "swan-brady" and ref:
                ax.errorbar([r["h_over_a"] for r in ref],
                            [r["reference_rotation_rate"] for r in ref],
                            yerr=[r["reference_error"] for r in ref], ls=":", marker="s",
                            ms=3, mfc="none", color=line.get_color(), capsize=1.5)
        ax.set_xscale("log")
        ax.set_xlabel("h / a")
        ax.set_ylabel("8πμa³Ω / T")
        ax.set_title(f"twisted doublet, {tensors}, a = {radius:g}")
        ax.axhline(0.0, color="0.6", lw=0.5)
    if correct:
        axes[0].plot([], [], "k:s", ms=3, mfc="none", label="multiblob reference (642 blobs)")
        ax = axes[-1]
        for sep in sorted({r["r_over_a"] for r in correct}):
            mine = [r for r in correct if r["r_over_a"] == sep]
            ax.plot([r["h_over_a"] for r in mine],
                    [r["rotation_rate"] / r["reference_rotation_rate"] for r in mine],
                    marker=".", color=colours.get(sep), label=f"r/a = {sep:g}")
        ax.axhline(1.0, color="k", lw=0.5)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("h / a")
        ax.set_ylabel("F-T rate / multiblob reference")
        ax.set_title("swan-brady F-T against the multiblob reference")
        ax.legend(fontsize=8)
    axes[0].legend(fontsize=8)
    return fig


def _rod_drag(result: dict[str, Any]) -> Figure:
    fig, axes = _figure(11.0, 4.0, 3)
    keys = ("tangential", "normal_over_tangential", "binormal_over_tangential")
    for ax, key in zip(axes, keys, strict=True):
        for tensors, (ls, mk) in _STYLE.items():
            rows = [r for r in result["rows"] if r["tensors"] == tensors]
            ax.plot([r["h_over_L"] for r in rows], [r[key] for r in rows], ls=ls, marker=mk,
                    label=f"RPY {tensors}")
        sbt = [r for r in result["rows"] if r["tensors"] == "swan-brady"
               and f"sbt_{key}" in r]
        ax.plot([r["h_over_L"] for r in sbt], [r[f"sbt_{key}"] for r in sbt], ":", color="k",
                label="slender body (Katz et al. 1975)")
        rft_key = f"rft_{key}" if key != "binormal_over_tangential" else \
            "rft_normal_over_tangential"
        rows = [r for r in result["rows"] if r["tensors"] == "swan-brady"]
        ax.plot([r["h_over_L"] for r in rows], [r[rft_key] for r in rows], "-.", color="0.5",
                label="wall RFT (as the reference)")
        ax.set_xscale("log")
        ax.set_xlabel("h / L")
        ax.set_title(key.replace("_", " "))
    axes[0].legend(fontsize=7)
    return fig


def _wall_limits(result: dict[str, Any]) -> Figure:
    fig, axes = _figure(10.0, 4.0, 2)
    for ax, tensors in zip(axes, ("swan-brady", "authors"), strict=True):
        rows = [r for r in result["rows"] if r["tensors"] == tensors]
        for name in dict.fromkeys(r["configuration"] for r in rows):
            mine = [r for r in rows if r["configuration"] == name]
            ax.plot([r["h_over_a"] for r in mine], [r["min_eigenvalue"] for r in mine],
                    marker=".", label=name)
        ax.set_xscale("log")
        if tensors == "authors":
            ax.set_yscale("symlog", linthresh=1e-2)
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel("h / a (lowest centre)")
        ax.set_ylabel("smallest eigenvalue of sym. part (bulk-scaled)")
        ax.set_title(f"wall mobility, tensors = {tensors}")
    axes[0].legend(fontsize=7)
    return fig


_MAKERS = {"doublet": _doublet, "rod-drag": _rod_drag, "wall-limits": _wall_limits}


def validation_figure(result: dict[str, Any], path: str | os.PathLike[str],
                      dpi: int = 120) -> None:
    """Write the figure of a validation result as a PNG.

    Parameters
    ----------
    result : dict
        From :func:`flagellum.validation.run_validation`.
    path : path-like
        Output PNG file (overwritten).
    dpi : int
        Resolution.
    """
    fig = _MAKERS[result["name"]](result)
    fig.savefig(os.fspath(path), dpi=dpi, format="png")
