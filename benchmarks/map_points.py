"""The per-point table of a fig. 4.12 map (labels and costs), and its comparison.

    python benchmarks/map_points.py CATALOGUE [--out benchmarks/fig4.12-swan-brady-points.csv]
        [--against OLD.csv] [--grid docs/sweeps.md]

Reads a ``flagellum sweep`` catalogue of the thesis's two-wavenumber map (k, S, A), writes
one row per point (k/π, S, A, label, confidence, stop, beats simulated, CPU seconds, run
key; no run files) and compares the labels with an earlier table (``--against``, exact)
or, by default, with the letter grid of the correct-couplings map in docs/sweeps.md (the
full map of 2026-12-16), listing every point that differs, inside and outside the
folded-rod corner (k = 2π, S = 2–6, A ≥ 17.5), where two runs of the same couplings
already disagree. Prints the comparison as JSON.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LETTERS = {"P": "planar", "R": "rolling-planar", "H": "helical", "C": "complex",
           "Q": "quasi-planar", "?": "undetermined", "x": "failed"}
#: the heading of the letter grid in docs/sweeps.md this compares with by default
GRID_HEADING = "### fig. 4.12 with the correct couplings: the full map (2026-12-16)"


def in_corner(k_over_pi: float, s: float, a: float) -> bool:
    """The folded-rod corner of the map: k = 2π, S = 2–6, A ≥ 17.5."""
    return round(k_over_pi) == 2 and 2 <= s <= 6 and a >= 17.5


def read_grid(markdown: Path, heading: str = GRID_HEADING) -> dict[tuple[int, float, float], str]:
    """The letter grid under ``heading``: (k/π, S, A) → label."""
    text = markdown.read_text(encoding="utf-8")
    block = text[text.index(heading):]
    block = block[block.index("```") + 3:]
    block = block[:block.index("```")]
    lines = [ln for ln in block.splitlines() if ln.strip()]
    header = next(ln for ln in lines if ln.lstrip().startswith("A \\ S"))
    s_values = [float(v) for v in header.split("\\ S")[1].split()]
    half = len(s_values) // 2
    grid = {}
    for ln in lines:
        if not re.match(r"^\s*[0-9.]+\s", ln):
            continue
        fields = ln.split()
        a, letters = float(fields[0]), fields[1:]
        for i, (s, letter) in enumerate(zip(s_values, letters, strict=True)):
            grid[(2 if i < half else 4, s, a)] = LETTERS[letter]
    return grid


def read_catalogue(catalogue: Path) -> list[dict]:
    """One row per record of the catalogue."""
    import tomllib

    import h5py

    rows = []
    for path in sorted((catalogue / "runs").glob("*.json")):
        rec = json.loads(path.read_text())
        toml = None
        run = catalogue / rec["run_file"] if rec.get("run_file") else None
        if run is not None and run.is_file():
            with h5py.File(run, "r") as f:
                toml = f.attrs["config_toml"]
                kept = f.attrs.get("kept_frames")  # the whole run's frames, if reduced
                count = int(np.ravel(kept)[0]) if kept is not None else f["time"].shape[0]
        if toml is None:
            continue
        cfg = tomllib.loads(toml if isinstance(toml, str) else toml.decode())
        per_beat = cfg.get("output", {}).get("per_beat", 20)
        rows.append({
            "k_over_pi": round(cfg["driving"]["k"][2] / math.pi, 6),
            "S": float(cfg["driving"]["S"][2]), "A": float(cfg["driving"]["A"][2]),
            "label": rec["summary"].get("beat_type") if rec["status"] == "done" else "failed",
            "confidence": rec["summary"].get("beat_type_confidence"),
            "stop": rec.get("stop") or "", "beats": None if count is None
            else round((count - 1) / per_beat, 3),
            "cpu_seconds": rec.get("cpu_seconds"), "key": rec["key"]})
    rows.sort(key=lambda r: (r["k_over_pi"], r["S"], r["A"]))
    return rows


def compare(rows: list[dict], reference: dict[tuple[int, float, float], str]) -> dict:
    """Every point whose label differs from ``reference``, split by the corner."""
    moved = {"outside_corner": [], "corner": []}
    for r in rows:
        key = (round(r["k_over_pi"]), r["S"], r["A"])
        old = reference.get(key)
        if old is None or old == r["label"]:
            continue
        entry = {"k_over_pi": key[0], "S": r["S"], "A": r["A"], "before": old,
                 "now": r["label"], "stop": r["stop"]}
        moved["corner" if in_corner(*key) else "outside_corner"].append(entry)
    return {"points": len(rows), "compared": sum((round(r["k_over_pi"]), r["S"], r["A"])
                                                 in reference for r in rows),
            "moved_outside_corner": len(moved["outside_corner"]),
            "moved_in_corner": len(moved["corner"]), **moved}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("catalogue", type=Path)
    ap.add_argument("--out", type=Path, default=None, help="write the per-point table (CSV)")
    ap.add_argument("--against", type=Path, default=None,
                    help="an earlier per-point table to compare with (instead of the grid)")
    ap.add_argument("--grid", type=Path, default=ROOT / "docs" / "sweeps.md")
    args = ap.parse_args()
    rows = read_catalogue(args.catalogue)
    if args.out is not None:
        with open(args.out, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.against is not None:
        with open(args.against, newline="") as fh:
            reference = {(round(float(r["k_over_pi"])), float(r["S"]), float(r["A"])): r["label"]
                         for r in csv.DictReader(fh)}
    else:
        reference = read_grid(args.grid)
    out = compare(rows, reference)
    cpu = [r["cpu_seconds"] for r in rows if r["cpu_seconds"] is not None]
    out["cpu_seconds"] = {"total": round(sum(cpu), 1), "mean": round(sum(cpu) / len(cpu), 3)}
    stops = [r for r in rows if r["stop"] == "periodic"]
    out["periodic_stops"] = len(stops)
    out["beats_simulated"] = round(sum(r["beats"] or 0 for r in rows), 1)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
