"""Figures and animations of beat analyses (matplotlib, Agg; no pyplot state)."""

from flagellum.viz.animate import animate
from flagellum.viz.plots import (
    FIGURES,
    plot_beat_cycle,
    plot_head_trajectory,
    plot_kymographs,
    plot_limit_cycle,
    plot_pod_modes,
    plot_roll,
    plot_spectra,
    save_figures,
    swimmer_frame,
)

__all__ = [
    "FIGURES",
    "animate",
    "plot_beat_cycle",
    "plot_head_trajectory",
    "plot_kymographs",
    "plot_limit_cycle",
    "plot_pod_modes",
    "plot_roll",
    "plot_spectra",
    "save_figures",
    "swimmer_frame",
]
