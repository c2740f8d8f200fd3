"""Every figure of the package (matplotlib, Agg; no pyplot state), one module per kind:

* :mod:`~flagellum.viz.plots` and :mod:`~flagellum.viz.animate`: a beat analysis
  (``flagellum plot``, ``flagellum animate``);
* :mod:`~flagellum.viz.phasemap`: phase maps of sweep catalogues (``flagellum phasemap``);
* :mod:`~flagellum.viz.stability`: one stability point's leading mode (``flagellum
  stability --figure``);
* :mod:`~flagellum.viz.validation`: the near-wall validations (``flagellum validate -o``);
* :mod:`~flagellum.viz.overlay`: tracked centrelines over the video (``flagellum track
  --overlay``).

Only the first two are imported here; the others load their own subjects (catalogues,
the stability operator, tracks) when imported.
"""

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
