"""Are the beat-type labels of the thesis's phase map (fig. 4.12) converged in N and dt?

    python -m studies.map_convergence write          # the sweep files, studies/map_convergence/
    python -m studies.map_convergence table          # the catalogues → the comparison table
    python -m studies.map_convergence points         # the chosen points

Issue 31, "the map, converged". Every map so far is at N = 50 segments; this study runs
the points of the map that lie on its transition lines (a point whose letter differs from
that of a grid neighbour, left, right, above or below, in the N = 50 letter grid of
either couplings) at finer resolution and a smaller step, with everything else the map's
(``examples/sweeps/base-map.toml``: 150 beats from the straight rod with seeded tilts,
20 frames a beat, the first 50 beats discarded by the analysis):

* **N = 50** (the map's filament: a = 0.01, ΔL = 0.02, touching spheres), recomputed with
  the current code for both couplings (commit 921bbc3 for the committed results), beside
  the letter grids of docs/sweeps.md (made with an earlier solver);
* **N = 100 at a/L = 1/100** (a = 0.01, ΔL = 0.01: overlapping spheres), with the correct
  couplings (``swan-brady``). The thesis lists the radius a/L as one of the dimensionless
  parameters of the problem (ch. 3: S, A, k, a/L, K_T/K_B, GL²/K_B; ch. 4 sets
  a/L = 1/100 from mammalian sperm), and S = L (μω/K_B)^(1/4) does not contain a, so a
  refinement of the *same* problem keeps a = 0.01 and only halves ΔL;
* **N = 100 with the published couplings** (``authors``) at **a = ΔL/2 = 0.005**: the
  published tensors are the far-field RPY ones at every distance, which are not positive
  for overlapping spheres (the mobility of a straight rod of 100 spheres with a = ΔL = 0.01
  has eigenvalues down to −3.2e4 against +0.52 with the overlap-corrected tensors), so the
  published model can only be refined as the bead chain it is (ΔL = 2a), i.e. at
  a/L = 1/200. Its change from N = 50 mixes the resolution and the thickness; the
  ``swan-brady`` runs at the same geometry (``n100t``) separate the two;
* **N = 200** (ΔL = 0.005) at a sample: ``[filament] radius`` must not exceed the spacing
  (config check), so a/L = 1/100 cannot be kept; the sample runs at a = ΔL = 0.005 and is
  compared with N = 100 at the same a = 0.005 (``n100t``): a second halving of ΔL at fixed
  a/L = 1/200, the same step as N = 50 → 100 at a/L = 1/100;
* **dt / 2** at a sample, N = 50: ``[time] steps_per_beat = 80`` against the default 40
  (the BDF3).

The points are chosen here from the letter grids (copied below from docs/sweeps.md), so
the sweep files are reproducible; the catalogues (big) go to ``out/conv/`` (gitignored).
``table`` reads each catalogue's run records through the sweep files (the same run keys)
and writes ``docs/reports/map-convergence.json`` and prints the tables of
``docs/reports/map-convergence.md``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from collections import Counter
from pathlib import Path
from typing import Any

from studies._common import REPORTS, ROOT

#: Where the generated base and sweep files live (committed).
SWEEPS = ROOT / "studies" / "map_convergence"

#: Where the catalogues go, relative to the sweep files (``out/conv/``, gitignored).
CATALOGUES = "../../out/conv"

#: The machine-readable result.
RESULT = REPORTS / "map-convergence.json"

K2PI, K4PI = 2 * math.pi, 4 * math.pi
S_VALUES = list(range(2, 21))
A_VALUES = [5.0 + 2.5 * i for i in range(11)]

#: The N = 50 letter grids of docs/sweeps.md (commit 921bbc3): rows A = 30 … 5, columns
#: S = 2 … 20 at k = 2π, then S = 2 … 20 at k = 4π. P planar, R rolling-planar,
#: H helical, C complex, Q quasi-planar, ? undetermined, x failed.
GRIDS = {
    "swan-brady": """
30    P P R P C R R R R R R R R R H C C ? P   C C C R R R C P R R H H H H H H H C P
27.5  Q R R Q C R R R R R R H H H C C H P P   C C P R R P P P R H H H H H H H H P P
25    P P Q Q R R R R R R H H H C C ? P P P   P P P P P P P P H H H H H H H H ? P P
22.5  P R R R C R R R R H H H H C ? P P P P   P P P P P P P P H H H H H H ? ? P P P
20    R P Q R C R R R H H H H C P P P P P P   P P P P P P P P C H H H H C ? P P P P
17.5  P P P R R R R H H H H C P P P P P P P   P P P P P P P P H H H H C P P P P P P
15    P P P R R R H H H H C P P P P P P P P   P P P P P P P P H H H H P P P P P P P
12.5  P P P P H H H H H ? P P P P P P P P P   P P P P P P P P H H P P P P P P P P P
10    P P P P H H H P P P P P P P P P P P P   P P P P P P P P P P P P P P P P P P P
7.5   P P P P H H H P P P P P P P P P P P P   P P P P P P P P P P P P P P P P P P P
5     P P P P P P P P P P P P P P P P P P P   P P P P P P P P P P P P P P P P P P P
""",
    "authors": """
30    Q R R P C x R R R R R R x x x C C ? P   C C C R R R C P x R H H H H H H H C P
27.5  Q Q R P x x R R R R R R R R C C ? P P   C C P R R P P P R H H H H H H C C P P
25    Q R R Q C R R R R R R R R C C ? P P P   P P P P P P P P H H H H H H H H P P P
22.5  Q P R R R R R R R R R H C C P P P P P   P P P P P P P P H H H H H H H P P P P
20    Q R R R R R R R H H H H C P P P P P P   P P P P P P P P H H H H H C P P P P P
17.5  Q P P R R R R H H H H C P P P P P P P   P P P P P P P P H H H H C P P P P P P
15    P P P R R R H H H H C P P P P P P P P   P P P P P P P P H H H H P P P P P P P
12.5  P P P P H H H H H ? P P P P P P P P P   P P P P P P P P H H P P P P P P P P P
10    P P P P H H H P P P P P P P P P P P P   P P P P P P P P P P P P P P P P P P P
7.5   P P P P H H H P P P P P P P P P P P P   P P P P P P P P P P P P P P P P P P P
5     P P P P P P P P P P P P P P P P P P P   P P P P P P P P P P P P P P P P P P P
""",
}

LETTERS = {"planar": "P", "rolling-planar": "R", "helical": "H", "complex": "C",
           "quasi-planar": "Q", "undetermined": "?"}
NAMES = {v: k for k, v in LETTERS.items()} | {"x": "failed"}
THREE_D = ("rolling-planar", "helical", "complex", "quasi-planar")

#: The points the issue names (labels that moved against the grid with the solver of
#: 2026-12-25), added to the study whatever the selection rule says: (k/π, S, A).
ISSUE_POINTS = [(2, 6, 12.5), (2, 13, 27.5), (4, 10, 20.0), (4, 16, 22.5)]

#: The dt/2 sample (k/π, S, A): ten of the points, on different lines, both wavenumbers,
#: among them those whose label moved from N = 50 to 100 in a first look.
DT_SAMPLE = [(2, 5, 10.0), (2, 6, 12.5), (2, 9, 20.0), (2, 13, 20.0), (2, 15, 25.0),
             (4, 4, 27.5), (4, 10, 20.0), (4, 13, 15.0), (4, 18, 27.5), (4, 19, 30.0)]

#: The N = 200 sample (k/π, S, A), correct couplings, in the order they run (first the
#: points that moved from N = 50 to 100, then unmoved ones).
N200_SAMPLE = [(2, 9, 20.0), (4, 10, 20.0), (2, 13, 20.0), (4, 13, 15.0), (2, 5, 10.0),
               (4, 18, 27.5)]

#: The filaments: (segments, radius, spacing) and what they are.
FILAMENTS = {
    "n50": (50, 0.01, 0.02, "the map's filament, a/L = 1/100, touching spheres (ΔL = 2a)"),
    "n100": (100, 0.01, 0.01, "a/L = 1/100 kept, ΔL = a (overlapping spheres)"),
    "n100t": (100, 0.005, 0.01, "a/L = 1/200, touching spheres (ΔL = 2a)"),
    "n200t": (200, 0.005, 0.005, "a/L = 1/200, ΔL = a (overlapping spheres)"),
}

#: The sweeps: name → (filament, steps per beat (None: the default 40), couplings, points).
SWEEP_SETS = {
    "n100-swan-brady": ("n100", None, "swan-brady", "all"),
    "n50-swan-brady": ("n50", None, "swan-brady", "all"),
    "n50-authors": ("n50", None, "authors", "all"),
    "n100t-authors": ("n100t", None, "authors", "all"),
    "n50dt2-swan-brady": ("n50", 80, "swan-brady", "dt"),
    "n50dt2-authors": ("n50", 80, "authors", "dt"),
    "n100t-swan-brady-sample": ("n100t", None, "swan-brady", "n200"),
    "n200t-swan-brady": ("n200t", None, "swan-brady", "n200"),
    "n100t-swan-brady": ("n100t", None, "swan-brady", "all"),
}

Point = tuple[int, int, float]  # (k/π, S, A)

#: The numbers of each run's analysis kept beside its label (``flagellum analyze``).
QUANTITIES = ("beat_type_reason", "swimming_speed", "roll_rate", "out_of_plane_extent",
              "beat_frequency", "growth_per_beat")


def parse_grid(text: str) -> dict[Point, str]:
    """The letters of one N = 50 grid.

    Parameters
    ----------
    text : str
        Rows ``A  letters(k = 2π) letters(k = 4π)``, as :data:`GRIDS`.

    Returns
    -------
    dict
        ``(k/π, S, A) → letter``.
    """
    out: dict[Point, str] = {}
    for line in text.strip().splitlines():
        a, *cells = line.split()
        for i, s in enumerate(S_VALUES):
            out[(2, s, float(a))] = cells[i]
            out[(4, s, float(a))] = cells[len(S_VALUES) + i]
    return out


def in_corner(p: Point) -> bool:
    """True in the folded-rod corner (k = 2π, S = 2–6, A ≥ 17.5): labels depend on the path.

    Parameters
    ----------
    p : (int, int, float)
        ``(k/π, S, A)``.

    Returns
    -------
    bool
    """
    return p[0] == 2 and 2 <= p[1] <= 6 and p[2] >= 17.5


def neighbours(p: Point) -> list[Point]:
    """The grid neighbours of a point: left, right, below, above (those on the grid).

    Parameters
    ----------
    p : (int, int, float)
        ``(k/π, S, A)``.

    Returns
    -------
    list of (int, int, float)
    """
    k, s, a = p
    j = A_VALUES.index(a)
    out = [(k, s + d, a) for d in (-1, 1) if s + d in S_VALUES]
    return out + [(k, s, A_VALUES[j + d]) for d in (-1, 1) if 0 <= j + d < len(A_VALUES)]


def transition_points(grid: dict[Point, str]) -> set[Point]:
    """Points with a decided label and a neighbour of another label (failed ones ignored).

    Parameters
    ----------
    grid : dict
        ``(k/π, S, A) → letter`` (:func:`parse_grid`).

    Returns
    -------
    set of (int, int, float)
    """
    return {p for p, v in grid.items() if v not in "?x"
            and any(grid[q] not in (v, "x") for q in neighbours(p))}


def chosen_points() -> list[Point]:
    """The points of the study, sorted by (k, S, A).

    The transition points of either grid, outside the folded-rod corner and decided
    (neither undetermined nor failed) in both grids, thinned to every other point on a
    checkerboard (``S + A/2.5`` odd: the lines are sampled at every second point, spread
    over the whole map), plus :data:`ISSUE_POINTS`.

    Returns
    -------
    list of (int, int, float)
        ``(k/π, S, A)``.
    """
    sb, au = parse_grid(GRIDS["swan-brady"]), parse_grid(GRIDS["authors"])
    cand = {p for p in transition_points(sb) | transition_points(au)
            if not in_corner(p) and sb[p] not in "?x" and au[p] not in "?x"}
    picked = {p for p in cand if (p[1] + round(p[2] / 2.5)) % 2 == 1}
    return sorted(picked | set(ISSUE_POINTS))


def _base_text(name: str, steps_per_beat: int | None) -> str:
    segments, radius, spacing, what = FILAMENTS[name]
    time = f"beat_cycles = 150\nsteps_per_beat = {steps_per_beat}\n" if steps_per_beat \
        else "beat_cycles = 150\n"
    return f"""# Written by `python -m studies.map_convergence write` (issue 31): the base of the
# thesis's maps (examples/sweeps/base-map.toml: mu = K_B = K_T = 1, driven along d3, from
# the straight rod with seeded tilts of 1e-4 rad, 150 beats, 20 frames a beat) with
# N = {segments}, a = {radius}, spacing = {spacing} (L = 1): {what}.
[filament]
segments = {segments}
radius = {radius}
spacing = {spacing}

[fluid]
model = "rpy"
tensors = "swan-brady"

[driving]
S = [0.0, 0.0, 9.0]
A = [0.0, 0.0, 15.0]
k = [0.0, 0.0, 12.566370614359172]

[time]
{time}
[initial]
perturbation = 1e-4
seed = 0

[solver]
max_retries = 8

[output]
per_beat = 20
"""


def _points_of(which: str) -> list[Point]:
    return {"all": chosen_points(), "dt": DT_SAMPLE, "n200": N200_SAMPLE}[which]


def write_sweeps(folder: Path = SWEEPS) -> list[Path]:
    """Write the base files and one sweep file per entry of :data:`SWEEP_SETS`.

    Parameters
    ----------
    folder : Path
        Where to write them (the catalogues are ``../../out/conv/NAME`` from there).

    Returns
    -------
    list of Path
        The files written.
    """
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    bases = {(f, n) for f, n, _, _ in SWEEP_SETS.values()}
    for fil, spb in sorted(bases, key=str):
        path = folder / _base_name(fil, spb)
        path.write_text(_base_text(fil, spb), encoding="utf-8")
        written.append(path)
    for name, (fil, spb, tensors, which) in SWEEP_SETS.items():
        lines = ["# Written by `python -m studies.map_convergence write` (issue 31).",
                 f'description = "map convergence: {name}"',
                 f'base = "{_base_name(fil, spb)}"',
                 f'catalogue = "{CATALOGUES}/{name}"',
                 "skip_cycles = 50", "", "[axes]", f'"fluid.tensors" = ["{tensors}"]', ""]
        for k, s, a in _points_of(which):
            lines += ["[[points]]", f'"driving.k" = {k * math.pi!r}',
                      f'"driving.S" = {float(s)!r}', f'"driving.A" = {a!r}', ""]
        path = folder / f"{name}.toml"
        path.write_text("\n".join(lines), encoding="utf-8")
        written.append(path)
    return written


def _base_name(filament: str, steps_per_beat: int | None) -> str:
    return f"base-{filament}{f'-spb{steps_per_beat}' if steps_per_beat else ''}.toml"


def read_sweep(name: str, folder: Path = SWEEPS) -> dict[Point, dict[str, Any]]:
    """The results of one sweep, from its catalogue's run records.

    Parameters
    ----------
    name : str
        A key of :data:`SWEEP_SETS`.
    folder : Path
        Where its sweep file is.

    Returns
    -------
    dict
        ``(k/π, S, A) → {status, label, confidence, cpu_seconds, reason}`` and the
        :data:`QUANTITIES`; empty when the catalogue does not exist yet.
    """
    from flagellum.sweep import load_sweep
    from flagellum.sweep.catalogue import build_table

    sweep = load_sweep(folder / f"{name}.toml")
    if not sweep.catalogue.is_dir():
        return {}
    out = {}
    for row in build_table(sweep, sweep.points()):
        p = (round(row["driving.k"] / math.pi), round(row["driving.S"]), row["driving.A"])
        out[p] = {"status": row["status"], "label": row.get("beat_type"),
                  "confidence": row.get("beat_type_confidence"),
                  "cpu_seconds": row.get("cpu_seconds"), "reason": row.get("reason"),
                  **{q: row.get(q) for q in QUANTITIES}}
    return out


def _letter(entry: dict[str, Any] | None) -> str:
    """One letter for a result (``.`` not run, ``x`` failed, ``-`` pending)."""
    if entry is None:
        return "."
    if entry["status"] == "failed":
        return "x"
    if entry["status"] != "done":
        return "-"
    return LETTERS.get(entry["label"] or "", "?")


def _decided(letter: str) -> bool:
    """True for the letter of a decided beat type (not undetermined, failed or missing)."""
    return letter in "PRHCQ"


def _line(p: Point, grid: dict[Point, str]) -> str:
    """The transition line(s) a point sits on: its letter against its neighbours', e.g. ``H–P``."""
    v = grid[p]
    others = sorted({grid[q] for q in neighbours(p)} - {v, "x"})
    return ", ".join("–".join(sorted((v, o))) for o in others)


def table() -> dict[str, Any]:
    """The comparison: one row per point, the counts of moved labels and the summaries.

    Returns
    -------
    dict
        ``points`` (per point: k, S, A, corner, and per couplings the grid letter, its
        transition line and the results of each level that ran it: ``n50``, ``n100``,
        ``n100t``, ``n200t``, ``n50_dt2``, each :func:`read_sweep`'s entry), ``counts``
        (per comparison of :func:`_pairs`: compared, moved, the moves), ``couplings``
        (:func:`couplings_differences`), ``quantities`` (:func:`quantity_changes`),
        ``costs`` (:func:`costs`) and ``statements`` (:func:`statements`).
    """
    res = {name: read_sweep(name) for name in SWEEP_SETS}
    grids = {t: parse_grid(g) for t, g in GRIDS.items()}
    rows = []
    for p in chosen_points():
        k, s, a = p
        row: dict[str, Any] = {"k": k * math.pi, "k_over_pi": k, "S": s, "A": a,
                               "corner": in_corner(p)}
        for t in ("swan-brady", "authors"):
            g = grids[t]
            cols: dict[str, Any] = {"grid_n50": NAMES[g[p]], "line": _line(p, g)}
            for tag, name in (("n50", f"n50-{t}"), ("n100", f"n100-{t}"),
                              ("n100t", f"n100t-{t}"), ("n200t", f"n200t-{t}"),
                              ("n50_dt2", f"n50dt2-{t}")):
                # n100t: the full sweep or the N = 200 sample's own (the same runs)
                found = [e for e in (res.get(name, {}).get(p),
                                     res.get(f"{name}-sample", {}).get(p)) if e is not None]
                e = next((e for e in found if e["status"] == "done"), found[0] if found else None)
                if e is not None:
                    cols[tag] = e
            row[t] = cols
        rows.append(row)
    return {"points": rows, "counts": _counts(rows), "couplings": couplings_differences(rows),
            "quantities": quantity_changes(rows), "costs": costs(rows),
            "statements": statements(rows)}


def couplings_differences(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Where the two couplings give different labels, at each resolution run with both.

    Parameters
    ----------
    rows : list of dict
        The per-point rows of :func:`table`.

    Returns
    -------
    list of dict
        Per level (``grid_n50``, ``n50``, ``n100t``, ``n50_dt2``): the points with a
        decided label in both, and those that differ (swan-brady → authors).
    """
    out = []
    for tag in ("grid_n50", "n50", "n100t", "n50_dt2"):
        both = [(r, _get(r["swan-brady"], tag), _get(r["authors"], tag)) for r in rows]
        both = [(r, x, y) for r, x, y in both if _decided(x) and _decided(y)]
        if both:
            out.append({"level": tag, "compared": len(both),
                        "differ": [f"k={r['k_over_pi']}π S={r['S']} A={r['A']:g}: {x}→{y}"
                                   for r, x, y in both if x != y]})
    return out


def quantity_changes(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """How much the analysed numbers change where the label does not, per comparison.

    Parameters
    ----------
    rows : list of dict
        The per-point rows of :func:`table`.

    Returns
    -------
    list of dict
        Per comparison of :func:`_pairs` (the grid aside) and quantity: the points
        compared and the median, 90th percentile and largest change (relative for the
        swimming speed and the beat frequency, absolute for the out-of-plane extent σ3/L
        and the roll rate in turns per beat; of the magnitudes, the sense of a roll being
        chosen by the start; the 90th percentile is the nearest rank), and for the speed
        the median over planar beats alone (their speed is not small).
    """
    out = []
    for t, a, b, what in _pairs():
        if a == "grid_n50":
            continue
        same = [(r[t][a], r[t][b], r) for r in rows
                if _decided(_get(r[t], a)) and _get(r[t], a) == _get(r[t], b)]
        if not same:
            continue
        for q, relative in (("swimming_speed", True), ("beat_frequency", True),
                            ("out_of_plane_extent", False), ("roll_rate", False)):
            # magnitudes: the roll's sense (and a helix's hand) is chosen by the start
            d = [(abs(abs(y[q]) - abs(x[q])) / abs(x[q]) if relative
                  else abs(abs(y[q]) - abs(x[q])), x["label"])
                 for x, y, _ in same
                 if x.get(q) is not None and y.get(q) is not None and (x[q] or not relative)]
            if not d:
                continue
            v = sorted(c for c, _ in d)
            entry = {"couplings": t, "from": a, "to": b, "what": what, "quantity": q,
                     "relative": relative, "points": len(v), "median": statistics.median(v),
                     "p90": v[max(0, math.ceil(0.9 * len(v)) - 1)], "max": v[-1]}
            planar = [c for c, lab in d if lab == "planar"]
            if q == "swimming_speed" and planar:
                entry["median_planar"] = statistics.median(planar)
                entry["planar_points"] = len(planar)
            out.append(entry)
    return out


def costs(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """CPU seconds of the runs (simulation and analysis), per couplings and level.

    Parameters
    ----------
    rows : list of dict
        The per-point rows of :func:`table`.

    Returns
    -------
    dict
        ``{"couplings level": {runs, mean, median, max, total}}``.
    """
    out: dict[str, Any] = {}
    for t in ("swan-brady", "authors"):
        for tag in ("n50", "n100", "n100t", "n200t", "n50_dt2"):
            c = sorted(r[t][tag]["cpu_seconds"] for r in rows
                       if tag in r[t] and r[t][tag].get("cpu_seconds") is not None)
            if c:
                out[f"{t} {tag}"] = {"runs": len(c), "mean": sum(c) / len(c),
                                     "median": statistics.median(c), "max": c[-1],
                                     "total": sum(c)}
    return out


def statements(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The thesis's statements about the map (``studies.thesis_maps.check``) on the grids.

    For each couplings: on the N = 50 letter grid as it is, and on the same grid with the
    study's points replaced by their recomputed N = 50 labels and by their N = 100
    labels (``n100`` and ``n100t`` for swan-brady, ``n100t`` for authors); the other
    points of the map keep their grid labels.

    Parameters
    ----------
    rows : list of dict
        The per-point rows of :func:`table`.

    Returns
    -------
    dict
        ``{couplings: {version: check}}``.
    """
    from studies.thesis_maps import check

    out: dict[str, Any] = {}
    for t, fine in (("swan-brady", ("n100", "n100t")), ("authors", ("n100t",))):
        grid = parse_grid(GRIDS[t])
        versions: dict[str, Any] = {}
        for version, tag in (("grid_n50", None), ("n50", "n50"), *((f, f) for f in fine)):
            labels = {p: NAMES[v] if v != "x" else "[failed]" for p, v in grid.items()}
            replaced = 0
            for r in rows:
                if tag is None:
                    continue
                x = _get(r[t], tag)
                if x not in ".-":
                    p = (r["k_over_pi"], r["S"], r["A"])
                    labels[p] = NAMES[x] if x != "x" else "[failed]"
                    replaced += 1
            by_k: dict[float, dict[tuple[float, float], str]] = {}
            for (k, s, a), v in labels.items():
                by_k.setdefault(round(k * math.pi, 6), {})[(float(s), a)] = v
            versions[version] = {"replaced": replaced, **check(by_k)}
        out[t] = versions
    return out


def _pairs() -> list[tuple[str, str, str, str]]:
    """The comparisons: (couplings, from, to, what)."""
    return [("swan-brady", "grid_n50", "n50", "N = 50: the grid (earlier solver) → recomputed"),
            ("authors", "grid_n50", "n50", "N = 50: the grid (earlier solver) → recomputed"),
            ("swan-brady", "n50", "n100", "N = 50 → 100 at a/L = 1/100"),
            ("authors", "n50", "n100t", "N = 50 (a/L = 1/100) → 100 (a/L = 1/200, ΔL = 2a)"),
            ("swan-brady", "n50", "n100t", "N = 50 (a/L = 1/100) → 100 (a/L = 1/200, ΔL = 2a)"),
            ("swan-brady", "n100", "n100t", "N = 100: a/L = 1/100 → 1/200"),
            ("swan-brady", "n100t", "n200t", "N = 100 → 200 at a/L = 1/200"),
            ("swan-brady", "n50", "n50_dt2", "N = 50: 40 → 80 steps a beat"),
            ("authors", "n50", "n50_dt2", "N = 50: 40 → 80 steps a beat")]


def _get(cols: dict[str, Any], tag: str) -> str:
    if tag == "grid_n50":
        return LETTERS.get(cols["grid_n50"], "x")
    return _letter(cols.get(tag))


def _counts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for t, a, b, what in _pairs():
        both = [(r, _get(r[t], a), _get(r[t], b)) for r in rows]
        both = [(r, x, y) for r, x, y in both if _decided(x) and _decided(y)]
        if not both:
            continue
        moved = [(r, x, y) for r, x, y in both if x != y]
        out.append({
            "couplings": t, "from": a, "to": b, "what": what, "compared": len(both),
            "moved": len(moved),
            "planar_vs_3d_moved": sum((x == "P") != (y == "P") for _, x, y in moved),
            "moves": dict(Counter(f"{x}→{y}" for _, x, y in moved)),
            "points": [f"k={r['k_over_pi']}π S={r['S']} A={r['A']:g}: {x}→{y} "
                       f"({r[t]['line'] or 'no line in this grid'})"
                       for r, x, y in moved],
        })
    return out


def markdown(result: dict[str, Any]) -> str:
    """The per-point table and the counts, as markdown.

    Parameters
    ----------
    result : dict
        The output of :func:`table`.

    Returns
    -------
    str
        Two markdown tables (bold: a label that differs from the recomputed N = 50 one of
        the same couplings; for N = 50 from the grid, for N = 200 from ``n100t``).
    """
    head = ("| k | S | A | line (sb) | grid sb | N50 sb | N100 sb | N100t sb | N200t sb | "
            "dt/2 sb | grid au | N50 au | N100t au | dt/2 au |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in result["points"]:
        sb, au = r["swan-brady"], r["authors"]

        def cell(cols: dict[str, Any], tag: str, base: str = "n50") -> str:
            x = _get(cols, tag)
            if tag == "grid_n50" or x == ".":
                return x if x != "." else ""
            ref = _get(cols, base)
            conf = cols[tag].get("confidence")
            txt = x + (f" {conf:.2f}" if isinstance(conf, float) else "")
            return f"**{txt}**" if _decided(ref) and _decided(x) and x != ref else txt

        lines.append(
            f"| {r['k_over_pi']}π | {r['S']} | {r['A']:g} | {sb['line']} | "
            f"{cell(sb, 'grid_n50')} | {cell(sb, 'n50', 'grid_n50')} | {cell(sb, 'n100')} | "
            f"{cell(sb, 'n100t')} | {cell(sb, 'n200t', 'n100t')} | {cell(sb, 'n50_dt2')} | "
            f"{cell(au, 'grid_n50')} | {cell(au, 'n50', 'grid_n50')} | {cell(au, 'n100t')} | "
            f"{cell(au, 'n50_dt2')} |")
    lines += ["", "| couplings | comparison | compared | moved | planar ↔ 3D | moves |",
              "|---|---|---|---|---|---|"]
    for c in result["counts"]:
        moves = ", ".join(f"{m} ×{n}" for m, n in sorted(c["moves"].items()))
        lines.append(f"| {c['couplings']} | {c['what']} | {c['compared']} | {c['moved']} | "
                     f"{c['planar_vs_3d_moved']} | {moves} |")
    return "\n".join(lines)


def statements_markdown(result: dict[str, Any]) -> str:
    """The thesis's statements on each version of the map (:func:`statements`), as markdown.

    Parameters
    ----------
    result : dict
        The output of :func:`table`.

    Returns
    -------
    str
        One markdown table, a row per couplings and version of the map.
    """
    lines = ["| couplings | map | replaced | R at 4π | 3D share 2π / 4π | helical of 3D at 4π | "
             "complex at interfaces 2π, 4π | sea urchin agrees at A | bull box | "
             "bull planar beyond 3.5× |", "|---|---|---|---|---|---|---|---|---|---|"]
    for t, versions in result["statements"].items():
        for version, c in versions.items():
            two, four = c["per_k"]["2π"], c["per_k"]["4π"]
            n3d = sum(four["counts"].get(b, 0) for b in THREE_D)
            urchin = ", ".join(f"{r['A']:g}" for r in c["sea_urchin"] if r["agrees"]) or "none"
            box = Counter(c["bull_rolling_box"].values())
            beyond = c["bull_planar_beyond_3.5x"]
            lines.append(
                f"| {t} | {version} | {c['replaced']} | "
                f"{four['counts'].get('rolling-planar', 0)} | "
                f"{two['three_d_fraction']:.3f} / {four['three_d_fraction']:.3f} | "
                f"{four['counts'].get('helical', 0)} of {n3d} | "
                f"{two['complex_at_interface'][0]} of {two['complex_at_interface'][1]}, "
                f"{four['complex_at_interface'][0]} of {four['complex_at_interface'][1]} | "
                f"{urchin} | {', '.join(f'{n} {b}' for b, n in box.items())} | "
                f"{beyond['planar']} of {beyond['points']} |")
    return "\n".join(lines)


def numbers_markdown(result: dict[str, Any]) -> str:
    """The changes of the analysed numbers and the costs, as the rows of two markdown tables.

    Parameters
    ----------
    result : dict
        The output of :func:`table` (its ``quantities`` and ``costs``).

    Returns
    -------
    str
        The rows (no header) of the two tables, a blank line between them.
    """
    lines = []
    by: dict[tuple[str, str, str], dict[str, Any]] = {}
    for q in result["quantities"]:
        by.setdefault((q["couplings"], q["from"], q["to"]), {"what": q["what"]})[q["quantity"]] = q
    def spread(q: dict[str, Any] | None, pct: bool) -> str:
        if q is None:
            return "–"
        values = (q["median"], q["p90"], q["max"])
        return " / ".join(f"{100 * x:.1f} %" if pct else f"{x:.1e}" for x in values)

    for (t, _, _), qs in by.items():
        speed = qs.get("swimming_speed", {})
        planar = (f"{100 * speed['median_planar']:.1f} % ({speed['planar_points']})"
                  if "median_planar" in speed else "–")
        lines.append(f"| {t}: {qs['what']} | {speed.get('points', '–')} | "
                     f"{spread(qs.get('swimming_speed'), True)} | {planar} | "
                     f"{spread(qs.get('out_of_plane_extent'), False)} | "
                     f"{spread(qs.get('roll_rate'), False)} |")
    lines.append("")
    for name, c in result["costs"].items():
        lines.append(f"| {name} | {c['runs']} | {c['mean']:.1f} | {c['median']:.1f} | "
                     f"{c['max']:.1f} | {c['total']:.0f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """``write`` the sweep files or read the catalogues into the ``table``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("write", "table", "points"))
    parser.add_argument("--json", type=Path, default=RESULT, help="where `table` writes")
    args = parser.parse_args(argv)
    if args.what == "write":
        for path in write_sweeps():
            print(path.relative_to(ROOT))
    elif args.what == "points":
        pts = chosen_points()
        print(f"{len(pts)} points ({sum(p[0] == 2 for p in pts)} at 2π)")
        for p in pts:
            print(p)
    else:
        result = table()
        args.json.write_text(json.dumps(result, indent=1, ensure_ascii=False) + "\n",
                             encoding="utf-8")
        print(markdown(result))
        print()
        print(statements_markdown(result))
        print()
        print(numbers_markdown(result))
        print()
        for c in result["couplings"]:
            print(f"swan-brady → authors at {c['level']}: {len(c['differ'])} of "
                  f"{c['compared']} differ: {'; '.join(c['differ'])}")


if __name__ == "__main__":
    main()
