"""Linear stability maps (thesis fig. 5.5(a)) from sweep catalogues, against nonlinear maps.

    flagellum sweep maps.toml                 # a sweep file with a [stability] table
    python -m studies.stability.sweep_maps CATALOGUE [CATALOGUE ...] \
        [--nonlinear MAP_CATALOGUE ...] [--json OUT.json] [--figure OUT.png]

Reads each catalogue's ``runs.csv`` (one column per key of ``flagellum stability --json``),
keeps the finished points, and writes (by default ``docs/reports/stability/sweep_maps.json``
and ``.png``):

* per point: S, A, k, model, the leading multiplier's modulus and argument, ln|μ| a
  beat, the verdict, the thesis's 5-beat norm growth, the wall and CPU seconds, and the
  label and growth rate per beat of our nonlinear 3D RPY run at the same point where
  ``docs/reports/thesis_labels/stability_map.json`` has one;
* with ``--nonlinear``: for every nonlinear (simulated) sweep catalogue given, its label
  at each point of the linear map, and a summary per wavenumber: the verdict against
  the label (stable/unstable × planar/three-dimensional/undetermined), for each S the
  lowest unstable A against the lowest A of a three-dimensional beat, and the checks of
  what the thesis's text says of fig. 5.5 (ch. 5): unstable at low to intermediate S and
  high A, stable again at high S and high A, the unstable region overlapping the
  three-dimensional one, linear instability where the nonlinear beat stays planar at
  low S, and three-dimensional beats from lower A than linear theory predicts;
* the figure: one panel per wavenumber and model, stable points yellow, unstable red,
  ringed where the (first) nonlinear map's beat is not planar.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

from flagellum.sweep.catalogue import read_table
from studies._common import STABILITY, THESIS_LABELS
from studies.thesis_maps import THREE_D, beat_grid

RESULTS = STABILITY / "sweep_maps.json"
FIGURE = STABILITY / "sweep_maps.png"
NONLINEAR = THESIS_LABELS / "stability_map.json"


def _key(s: float, a: float, k_over_pi: float) -> tuple[float, float, float]:
    return (round(s, 6), round(a, 6), round(k_over_pi, 6))


def read_points(catalogues: list[Path]) -> list[dict[str, Any]]:
    """Finished points of the linear-stability catalogues, as compact dictionaries."""
    old = json.loads(NONLINEAR.read_text()) if NONLINEAR.exists() else {}
    points = []
    for folder in catalogues:
        rows, _ = read_table(folder)
        for row in rows:
            if row["status"] != "done":
                continue
            s, a, k = float(row["S"]), float(row["A"]), float(row["k"])
            lead = row["leading_multiplier_complex"]
            lead = json.loads(lead) if isinstance(lead, str) else lead
            k_over_pi = round(k / math.pi, 6)
            run = old.get(f"swan-brady/k{k_over_pi:g}pi/S{s:g}/A{a:g}")
            points.append({
                "S": s, "A": a, "k_over_pi": k_over_pi, "model": row["model"],
                "tensors": row["tensors"],
                "leading_multiplier": float(row["leading_multiplier"]),
                "argument": math.atan2(lead[1], lead[0]),
                "growth_rate_per_beat": float(row["growth_rate_per_beat"]),
                "stable": str(row["stable"]).lower() == "true",
                "growth_5_beats": float(row["growth"]),
                "seconds": float(row["seconds"]),
                "cpu_seconds": float(row["cpu_seconds"]) if row.get("cpu_seconds") else None,
                "rpy_3d_label": run["label"] if run else None,
                "rpy_3d_growth_per_beat": run["growth_per_beat"] if run else None,
                "rpy_3d_trend": run["trend"] if run else None,
            })
    return sorted(points, key=lambda p: (p["model"], p["k_over_pi"], p["S"], p["A"]))


def nonlinear_labels(folder: Path) -> dict[tuple[float, float, float], str]:
    """``{(S, A, k/π): beat}`` of a simulated sweep catalogue (``[status]`` if not done)."""
    rows, _ = read_table(folder)
    return {_key(s, a, k / math.pi): label for k, points in beat_grid(rows).items()
            for (s, a), label in points.items()}


def _kind(label: str | None) -> str:
    if label == "planar":
        return "planar"
    if label in THREE_D:
        return "3d"
    return "undetermined"


def compare(points: list[dict[str, Any]], labels: dict[tuple[float, float, float], str]
            ) -> dict[str, Any]:
    """The linear verdicts of ``points`` against one nonlinear map, per wavenumber."""
    out: dict[str, Any] = {}
    for kp in sorted({p["k_over_pi"] for p in points}):
        mine = [p for p in points if p["k_over_pi"] == kp
                and _key(p["S"], p["A"], kp) in labels]
        if not mine:
            continue
        table = Counter()
        onset = {}
        for p in mine:
            kind = _kind(labels[_key(p["S"], p["A"], kp)])
            table[f"{'stable' if p['stable'] else 'unstable'}/{kind}"] += 1
        for s in sorted({p["S"] for p in mine}):
            col = sorted((p for p in mine if p["S"] == s), key=lambda p: p["A"])
            unstable = [p["A"] for p in col if not p["stable"]]
            three_d = [p["A"] for p in col if _kind(labels[_key(s, p["A"], kp)]) == "3d"]
            onset[f"{s:g}"] = {"lowest_unstable_A": unstable[0] if unstable else None,
                               "lowest_3d_A": three_d[0] if three_d else None}
        unstable_planar = sorted((p["S"], p["A"]) for p in mine if not p["stable"]
                                 and _kind(labels[_key(p["S"], p["A"], kp)]) == "planar")
        stable_3d = sorted((p["S"], p["A"]) for p in mine if p["stable"]
                           and _kind(labels[_key(p["S"], p["A"], kp)]) == "3d")
        n_unstable = sum(not p["stable"] for p in mine)
        n_3d = sum(_kind(labels[_key(p["S"], p["A"], kp)]) == "3d" for p in mine)
        both = table["unstable/3d"]
        out[f"{kp:g}pi"] = {
            "points": len(mine),
            "verdict_against_label": dict(table),
            "agree": table["stable/planar"] + table["unstable/3d"],
            "unstable_points": n_unstable,
            "three_d_points": n_3d,
            "unstable_that_are_3d": both,
            "unstable_but_planar": unstable_planar,
            "stable_but_3d": stable_3d,
            "onset_per_S": onset,
        }
    return out


def thesis_checks(points: list[dict[str, Any]]) -> dict[str, Any]:
    """What the thesis's text says of fig. 5.5(a), on the linear map alone, per wavenumber.

    *Low to intermediate S and high A unstable* (point (b)): the unstable share of the
    points with A ≥ 25 at S ≤ 12. *High S and high A stable* (point (c)): the stable share
    of the points with A ≥ 25 at S ≥ 17. The S range of the unstable points at each A.
    """
    out: dict[str, Any] = {}
    for kp in sorted({p["k_over_pi"] for p in points}):
        mine = [p for p in points if p["k_over_pi"] == kp]
        low = [p for p in mine if p["A"] >= 25 and p["S"] <= 12]
        high = [p for p in mine if p["A"] >= 25 and p["S"] >= 17]
        bands = {}
        for a in sorted({p["A"] for p in mine}):
            unstable = sorted(p["S"] for p in mine if p["A"] == a and not p["stable"])
            bands[f"{a:g}"] = [unstable[0], unstable[-1], len(unstable)] if unstable else None
        out[f"{kp:g}pi"] = {
            "unstable_low_intermediate_S_high_A": [sum(not p["stable"] for p in low), len(low)],
            "stable_high_S_high_A": [sum(p["stable"] for p in high), len(high)],
            "unstable_S_range_per_A": bands,
        }
    return out


def letter_grid(points: list[dict[str, Any]], kp: float,
                labels: dict[tuple[float, float, float], str] | None = None) -> str:
    """The map as text, rows A from the top: ``U`` unstable, ``s`` stable; with
    ``labels``, a ``*`` after the letter where the nonlinear beat is three-dimensional."""
    mine = {(p["S"], p["A"]): p for p in points if p["k_over_pi"] == kp}
    s_values = sorted({s for s, _ in mine})
    a_values = sorted({a for _, a in mine}, reverse=True)
    lines = ["A \\ S " + " ".join(f"{s:>3g}" for s in s_values)]
    for a in a_values:
        cells = []
        for s in s_values:
            p = mine.get((s, a))
            cell = "x" if p is None else ("s" if p["stable"] else "U")
            if p is not None and labels is not None:
                kind = _kind(labels.get(_key(s, a, kp)))
                cell += "*" if kind == "3d" else ("?" if kind == "undetermined" else "")
            cells.append(cell)
        lines.append(f"{a:5g} " + " ".join(f"{c:>3}" for c in cells))
    return "\n".join(lines)


def figure(points: list[dict[str, Any]], path: Path,
           labels: dict[tuple[float, float, float], str] | None = None) -> None:
    """One panel per (model, k): stable yellow, unstable red, |μ| under each point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = sorted({(p["model"], p["k_over_pi"]) for p in points})
    dense = len(points) > 60
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels) if dense else
                                                     4.6 * len(panels), 5.2 if dense else 4.2),
                             squeeze=False)
    for ax, (model, kp) in zip(axes[0], panels, strict=True):
        mine = [p for p in points if (p["model"], p["k_over_pi"]) == (model, kp)]
        for p in mine:
            ax.scatter(p["S"], p["A"], s=70 if dense else 150,
                       c="gold" if p["stable"] else "crimson",
                       edgecolors="k", linewidths=0.5, zorder=2)
            if not dense:
                ax.annotate(f"{p['leading_multiplier']:.3g}", (p["S"], p["A"]), fontsize=6,
                            xytext=(0, -13), textcoords="offset points", ha="center")
            label = (labels.get(_key(p["S"], p["A"], kp)) if labels is not None
                     else p["rpy_3d_label"])
            if label is not None and _kind(label) == "3d":
                ax.scatter(p["S"], p["A"], s=170 if dense else 330, facecolors="none",
                           edgecolors="b", linewidths=1.2, zorder=3)
        ax.set(title=f"{model}, k = {kp:g}π: linear stability (red: unstable)",
               xlabel="S", ylabel="A")
        ax.margins(0.06)
    ring = ("the nonlinear map's beat is three-dimensional" if labels is not None
            else "our nonlinear 3D RPY run (swan-brady) is not planar")
    fig.text(0.01, 0.01, f"blue ring: {ring}", fontsize=7)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    """Read the catalogues, print the grids and comparisons, write the JSON and figure."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("catalogues", nargs="+", type=Path)
    p.add_argument("--nonlinear", nargs="*", type=Path, default=[],
                   help="simulated sweep catalogues (fig. 5.1, 4.12) to compare with")
    p.add_argument("--json", type=Path, default=RESULTS)
    p.add_argument("--figure", type=Path, default=FIGURE)
    args = p.parse_args(argv)
    points = read_points(args.catalogues)
    maps = {folder.name: nonlinear_labels(folder) for folder in args.nonlinear}
    result: dict[str, Any] = {"points": points}
    if maps:
        result["thesis_checks"] = thesis_checks(points)
        result["against"] = {name: compare(points, labels) for name, labels in maps.items()}
        seconds = [q["cpu_seconds"] for q in points if q["cpu_seconds"] is not None]
        if seconds:
            seconds.sort()
            result["cpu_seconds"] = {"mean": sum(seconds) / len(seconds),
                                     "median": seconds[len(seconds) // 2],
                                     "min": seconds[0], "max": seconds[-1],
                                     "total": sum(seconds)}
    args.json.write_text(json.dumps(result if maps else points, indent=1) + "\n")
    first = next(iter(maps.values()), None)
    figure(points, args.figure, first)
    for kp in sorted({q["k_over_pi"] for q in points}):
        for name, labels in maps.items() or [("", None)]:
            print(f"k = {kp:g}π" + (f", * = three-dimensional in {name}" if name else ""))
            print(letter_grid(points, kp, labels))
    if maps:
        print(json.dumps({k: v for k, v in result.items() if k != "points"}, indent=1))
    else:
        for q in points:
            print(f"{q['model']} k={q['k_over_pi']:g}π S={q['S']:g} A={q['A']:g}: "
                  f"|μ| = {q['leading_multiplier']:.4g} "
                  f"({'stable' if q['stable'] else 'UNSTABLE'}), RPY 3D: {q['rpy_3d_label']}")


if __name__ == "__main__":
    main()
