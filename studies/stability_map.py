"""Is the planar beat stable at low S?  A small phase map with out-of-plane growth rates.

    python -m studies.stability_map                     # k = 2π, S 2..9 × A 5..20, both tensors
    python -m studies.stability_map --k-over-pi 4 --tensors authors
    python -m studies.stability_map --S 2 5 --A 5 --beats 80 --tensors authors
    python -m studies.stability_map --figure-only       # redraw from the JSON

The thesis labels S = 5, A = 5, k = 2π rolling-planar (fig. 4.7(b)), and puts the
rolling-planar region of its k = 2π phase map (fig. 4.12) at S ≈ 2-3, A ≈ 5-10
(ch. 6) with rolling-planar also at S = 2, A = 5 (fig. 7.8(a)); it calls S = 7,
A = 5 planar (fig. 4.7(a)). Our 150-beat run at S = 5, A = 5 is planar (see
docs/reports/thesis-labels.md). This maps the neighbourhood: for every (S, A) it simulates
``--beats`` beat cycles from the straight rod with seeded tilts of ``--perturbation``
rad (default 1e-4: σ3/L starts near 1e-6, well above the solver's noise floor of
about 5e-9) and the default step, records the out-of-plane extent σ3/L of the
centred centreline per beat (median over the beat), fits its exponential growth
rate (per beat) while it is between 2e-8 and 1e-3, and classifies the last
``--beats - --skip`` cycles with ``flagellum.analysis.beat_report``.

Results go to ``docs/reports/thesis_labels/stability_map.json`` (merged, keyed
``tensors/kKπ/S/A``) and ``docs/reports/thesis_labels/stability_map.png`` (one panel per
coupling and wavenumber); trajectories to ``out/stability_map/``.

The same grid is now also a sweep file, ``src/flagellum/examples/sweeps/stability-map.toml``
(``flagellum sweep`` it, then ``flagellum phasemap --growth``; docs/sweeps.md); this script
stays as the record of how ``docs/reports/thesis_labels/stability_map.json`` was made.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time

import numpy as np

# one copy of the growth-rate computation, flagellum.analysis.growth (``flagellum sweep``
# uses it too)
from flagellum.analysis.growth import growth_rate
from studies._common import (
    PER_BEAT,
    THESIS_LABELS,
    d3_driving,
    extent_per_beat,
    k_label,
    load_results,
    read_run,
    runs_dir,
)

OUT = THESIS_LABELS
RESULTS = OUT / "stability_map.json"


def config(s: float, a: float, k: float, tensors: str, beats: int, perturbation: float):
    """Default filament, RPY, driving along d3, default step, seeded perturbation."""
    from flagellum import SimulationConfig

    return SimulationConfig(
        fluid={"model": "rpy", "tensors": tensors},
        driving=d3_driving(s, a, k),
        time={"beat_cycles": beats},
        initial={"perturbation": perturbation},
        # the start from a straight rod at low S and large A needs a few more halvings
        # of the first steps than the default 3
        solver={"max_retries": 8},
        output={"per_beat": PER_BEAT},
    )


def one(s: float, a: float, k: float, tensors: str, beats: int, skip: int,
        perturbation: float, reuse: bool = False) -> dict:
    """Simulate (or, with ``reuse``, re-read) one point and analyse it."""
    from flagellum.analysis import beat_report
    from flagellum.simulation import run
    from flagellum.store import remove_run

    path = runs_dir("stability_map") / f"{tensors}_S{s:g}_A{a:g}_{k_label(k)}.nc"
    seconds = None
    if not (reuse and path.exists()):
        remove_run(path)
        t0 = time.perf_counter()
        run(config(s, a, k, tensors, beats, perturbation), path)
        seconds = time.perf_counter() - t0
    pos, attrs = read_run(path)
    status = str(attrs["status"])
    ext = extent_per_beat(pos, 1.0)
    if status != "completed" or len(ext) < 2:
        rate, trend, rep = None, "failed", {"beat_type": "failed"}
    else:
        rate, trend = growth_rate(ext)
        rep = beat_report(str(path), skip_cycles=skip).to_dict()
    return {
        "S": s, "A": a, "k_over_pi": k / math.pi, "tensors": tensors, "beats": beats,
        "skip": skip, "perturbation": perturbation, "status": status, "seconds": seconds,
        "label": rep["beat_type"], "confidence": rep.get("beat_type_confidence"),
        "roll_rate": rep.get("roll_rate"), "out_of_plane": rep.get("out_of_plane"),
        "growth_per_beat": rate, "trend": trend,
        "extent_per_beat": [float(f"{x:.3g}") for x in ext],
    }


#: thesis examples (S, A, figure) per k/π, marked on the map: rolling-planar 4.7(b) and
#: 7.8(a), planar 4.7(a), rolling-planar 7.3; planar 4.10, helical 4.7(c)/4.10, complex 4.7(d)
THESIS_MARKS = {
    2.0: [(5, 5, "4.7b R"), (2, 5, "7.8a R"), (7, 5, "4.7a P"), (7, 18, "7.3 R")],
    4.0: [(9, 10, "4.10 P"), (12, 20, "4.7c H"), (12, 15, "4.10 H"), (15, 20, "4.7d C")],
}
COLOURS = {"planar": "#e8c31c", "rolling-planar": "#7b3294", "helical": "#2c7bb6",
           "complex": "#d7191c", "quasi-planar": "#f28e2b", "undetermined": "#999999",
           "failed": "#ffffff"}


def write_results(results: dict) -> None:
    """The JSON, one point per line."""
    lines = [f"{json.dumps(k)}: {json.dumps(v)}" for k, v in sorted(results.items())]
    RESULTS.write_text("{\n" + ",\n".join(lines) + "\n}\n")


def figure(results: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ks = sorted({r["k_over_pi"] for r in results.values()})
    ts = sorted({r["tensors"] for r in results.values()})
    fig, axes = plt.subplots(len(ks), len(ts), figsize=(6.4 * len(ts), 4.4 * len(ks)),
                             squeeze=False)
    for (i, kpi), (j, t) in itertools.product(enumerate(ks), enumerate(ts)):
        ax = axes[i, j]
        rs = [r for r in results.values() if r["tensors"] == t and r["k_over_pi"] == kpi]
        for lab, c in COLOURS.items():
            pts = [(r["S"], r["A"]) for r in rs if r["label"] == lab]
            if pts:
                ax.scatter(*zip(*pts, strict=True), s=160, c=c, label=lab, edgecolors="k",
                           linewidths=0.5)
        for r in rs:
            g = r["growth_per_beat"]
            if r["trend"] == "decays within a beat":
                txt = "≪0"
            elif g is None:
                continue
            else:
                txt = f"{g:+.2f}"
            ax.annotate(txt, (r["S"], r["A"]), fontsize=6, ha="center", va="center")
        marks = THESIS_MARKS.get(kpi, [])
        for s, a, lab in marks:
            ax.annotate(lab, (s, a), xytext=(6, 8), textcoords="offset points", fontsize=7,
                        color="0.3")
        ax.set_xlabel("S")
        ax.set_ylabel("A")
        ax.set_title(f"k = {kpi:g}π, tensors = {t}\n(out-of-plane growth rate per beat; "
                     "≪0: gone within the first beat)", fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(OUT / "stability_map.png", dpi=110)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--S", type=float, nargs="+", default=[2, 3, 4, 5, 6, 7, 9])
    p.add_argument("--A", type=float, nargs="+", default=[5, 8, 10, 12, 15, 18, 20])
    p.add_argument("--k-over-pi", type=float, default=2.0)
    p.add_argument("--tensors", nargs="+", default=["authors", "swan-brady"])
    p.add_argument("--beats", type=int, default=80)
    p.add_argument("--skip", type=int, default=50)
    p.add_argument("--perturbation", type=float, default=1e-4,
                   help="seeded tilts (rad); 1e-4 puts σ3/L near 1e-6, above the floor")
    p.add_argument("--figure-only", action="store_true")
    p.add_argument("--reuse", action="store_true",
                   help="re-analyse the run files in out/stability_map/ instead of simulating")
    args = p.parse_args()
    results = load_results(RESULTS)
    for r in results.values():  # re-derive the rates (cheap) in case WINDOW changed
        if r["trend"] != "failed":
            r["growth_per_beat"], r["trend"] = growth_rate(np.array(r["extent_per_beat"]))
    if not args.figure_only:
        for t in args.tensors:
            for s in args.S:
                for a in args.A:
                    key = f"{t}/k{args.k_over_pi:g}pi/S{s:g}/A{a:g}"
                    r = one(s, a, args.k_over_pi * math.pi, t, args.beats, args.skip,
                            args.perturbation, args.reuse)
                    if r["seconds"] is None:  # reused: keep the timing
                        r["seconds"] = results.get(key, {}).get("seconds")
                    results[key] = r
                    write_results(results)
                    print(f"{t:10s} S={s:g} A={a:g}: {r['label']:14s} growth "
                          f"{r['growth_per_beat']} ({r['trend']}) roll {r['roll_rate']} "
                          f"[{r['seconds'] or float('nan'):.0f} s]", flush=True)
    figure(results)


if __name__ == "__main__":
    main()
