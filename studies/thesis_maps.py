"""Read a filled fig. 4.12 (or 5.1) catalogue against what the thesis says of its maps.

    python -m studies.thesis_maps CATALOGUE [CATALOGUE ...] [--json OUT.json]

Our copy of the thesis has the captions and the text of figs. 4.12, 5.1 and 6.3 but
not the figures, so "point by point" means: every statement the text makes about a
point or a region, tested on the catalogue's points. For each catalogue and each
wavenumber this prints the map as a letter grid (rows A from the top, columns S) and
the counts of each beat, then checks:

1. *Rolling-planar beats only at k = 2π* (ch. 4): the rolling-planar points at 4π.
2. *Three-dimensional beats over a much broader range at k = 2π* (ch. 4, 4.7): the
   fraction of non-planar points at each k.
3. *At k = 4π three-dimensional beating (helical, largely) in a small area* (ch. 4).
4. *Complex beats at interfaces between planar and helical beats* (ch. 4): the complex
   points with both a planar and a helical (or rolling-planar) point among their eight
   grid neighbours.
5. *Sea urchin* (fig. 4.12 dashed boxes, ch. 4): at k = 4π, A = 20…30, initial
   S0 = 2…3: planar at S0, helical at about 6 S0, planar again at about 8 S0. For each
   A: the helical interval in S, where planar resumes, and those over S0; it agrees when
   some S0 in {2, 3} is planar with a helical point within 6 S0 ± 1 and planar resumes
   by 8 S0 + 1.
6. *Bull* (fig. 4.12 solid boxes, ch. 6): at k = 2π, a rolling-planar beat "for S
   between 2 and 3 and A between 5 and 10", and planar "only beyond 3.5 times" the
   initial S.
7. *RFT, fig. 5.1* (ch. 5): with local drag three-dimensional beats "still emerge, the
   range of parameters over which they occur has diminished" (compare the fraction of
   item 2 between an RFT and an RPY catalogue given together).

Undetermined, failed and unfinished points are counted apart and never as agreement.
"""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path
from typing import Any

from flagellum.sweep.catalogue import read_table

#: One letter per beat type in the printed grids.
LETTERS = {"planar": "P", "rolling-planar": "R", "helical": "H", "complex": "C",
           "quasi-planar": "Q", "undetermined": "?"}
THREE_D = ("rolling-planar", "helical", "complex", "quasi-planar")
K_NAMES = {round(2 * math.pi, 6): "2π", round(4 * math.pi, 6): "4π"}


def beat_grid(rows: list[dict[str, Any]]) -> dict[float, dict[tuple[float, float], str]]:
    """``{k: {(S, A): beat}}``; a point without a label gets its status in brackets."""
    out: dict[float, dict[tuple[float, float], str]] = {}
    for r in rows:
        k = round(float(r["driving.k"]), 6)
        beat = r.get("beat_type") if r.get("status") == "done" else None
        label = beat if beat else f"[{r.get('status')}]"
        out.setdefault(k, {})[(float(r["driving.S"]), float(r["driving.A"]))] = label
    return out


def letter_grid(points: dict[tuple[float, float], str]) -> str:
    """The map as text: one row per A (largest first), one column per S."""
    s_values = sorted({s for s, _ in points})
    a_values = sorted({a for _, a in points}, reverse=True)
    lines = ["A \\ S " + " ".join(f"{s:>2g}" for s in s_values)]
    for a in a_values:
        cells = [LETTERS.get(points.get((s, a), ""), "x") for s in s_values]
        lines.append(f"{a:5g} " + " ".join(f"{c:>2}" for c in cells))
    return "\n".join(lines)


def _neighbours(points, s, a, s_values, a_values) -> list[str]:
    i, j = s_values.index(s), a_values.index(a)
    out = []
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if (di or dj) and 0 <= i + di < len(s_values) and 0 <= j + dj < len(a_values):
                out.append(points.get((s_values[i + di], a_values[j + dj]), ""))
    return out


def check(points_by_k: dict[float, dict[tuple[float, float], str]]) -> dict[str, Any]:
    """The thesis's statements (module docstring, items 1-6) on one catalogue."""
    res: dict[str, Any] = {"per_k": {}}
    for k, points in sorted(points_by_k.items()):
        name = K_NAMES.get(k, f"{k:g}")
        counts = Counter(points.values())
        labelled = [v for v in points.values() if not v.startswith("[") and v != "undetermined"]
        s_values = sorted({s for s, _ in points})
        a_values = sorted({a for _, a in points})
        complex_pts = [(s, a) for (s, a), v in points.items() if v == "complex"]
        at_interface = [
            p for p in complex_pts
            if "planar" in (nb := _neighbours(points, *p, s_values, a_values))
            and ("helical" in nb or "rolling-planar" in nb)
        ]
        res["per_k"][name] = {
            "points": len(points),
            "counts": dict(counts),
            "three_d_fraction": (sum(v in THREE_D for v in labelled) / len(labelled)
                                 if labelled else None),
            "helical_share_of_3d": (counts["helical"] / max(1, sum(counts[t] for t in THREE_D))),
            "complex_at_interface": [len(at_interface), len(complex_pts)],
            "complex_not_at_interface": sorted(set(complex_pts) - set(at_interface)),
        }
    four = next((p for k, p in points_by_k.items() if K_NAMES.get(k) == "4π"), None)
    two = next((p for k, p in points_by_k.items() if K_NAMES.get(k) == "2π"), None)
    if four is not None:
        rows = []
        s_values = sorted({s for s, _ in four})
        for a in sorted({a for _, a in four if a >= 20.0}):
            line = [four.get((s, a)) for s in s_values]
            helical = [s for s, v in zip(s_values, line, strict=True) if v == "helical"]
            entry: dict[str, Any] = {"A": a, "planar_at_S0": {f"{s0:g}": four.get((s0, a))
                                                             for s0 in (2.0, 3.0)}}
            if helical:
                first, last = helical[0], helical[-1]
                again = [s for s, v in zip(s_values, line, strict=True)
                         if s > last and v == "planar"]
                entry.update(helical_from=first, helical_to=last,
                             planar_again_from=again[0] if again else None,
                             helical_over_S0=[first / 3.0, last / 2.0],
                             planar_again_over_S0=([again[0] / 3.0, again[0] / 2.0]
                                                   if again else None))
            # the thesis: planar at S0 = 2-3, helical at about 6 S0, planar again at about
            # 8 S0: some S0 in [2, 3] with a helical point within 6 S0 ± 1 and a planar one
            # from 8 S0 - 1 on, past every helical point
            entry["agrees"] = bool(helical) and any(
                four.get((s0, a)) == "planar"
                and any(abs(s - 6 * s0) <= 1.0 for s in helical)
                and entry.get("planar_again_from") is not None
                and entry["planar_again_from"] <= 8 * s0 + 1.0
                for s0 in (2.0, 3.0))
            rows.append(entry)
        res["sea_urchin"] = rows
    if two is not None:
        box = {f"S={s:g},A={a:g}": two.get((s, a)) for s in (2.0, 3.0)
               for a in (5.0, 7.5, 10.0) if (s, a) in two}
        res["bull_rolling_box"] = box
        beyond = {f"S={s:g},A={a:g}": two.get((s, a)) for (s, a) in sorted(two)
                  if a in (5.0, 7.5, 10.0) and s >= 3.5 * 2.0}
        res["bull_planar_beyond_3.5x"] = {
            "planar": sum(v == "planar" for v in beyond.values()), "points": len(beyond),
            "not_planar": {p: v for p, v in beyond.items() if v != "planar"}}
    return res


def main(argv: list[str] | None = None) -> None:
    """Print the grids and the checks; write them as JSON with ``--json``."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("catalogues", nargs="+", type=Path)
    p.add_argument("--json", type=Path, help="write the checks of every catalogue here")
    args = p.parse_args(argv)
    everything: dict[str, Any] = {}
    for cat in args.catalogues:
        rows, _ = read_table(cat)
        points_by_k = beat_grid(rows)
        print(f"== {cat}")
        for k, points in sorted(points_by_k.items()):
            print(f"k = {K_NAMES.get(k, k)}")
            print(letter_grid(points))
        result = check(points_by_k)
        print(json.dumps(result, indent=1, default=str))
        everything[cat.name] = result
    if args.json:
        args.json.write_text(json.dumps(everything, indent=1, default=str) + "\n",
                             encoding="utf-8")


if __name__ == "__main__":
    main()
