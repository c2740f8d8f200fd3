"""Thesis fig. 7.7: the accumulation height above a wall against the driving amplitude.

Reads a filled catalogue of ``examples/sweeps/fig7.7-accumulation.toml`` (S = 7 and 8,
k = 4π, A = 10…20, both couplings, each run from 0.3 L to its settle stop) and, for each
run, its heights over its last beats from the wall report (``flagellum wall-report``):
head and centroid height, pitch, the beat labels of its windows, and how it ended. Writes
the table as JSON and the figure (head height against A, S = 7 triangles and S = 8
circles as in the thesis, one colour per coupling).

    python -m studies.accumulation CATALOGUE [--json OUT.json] [--figure OUT.png]
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from studies._common import catalogue_arguments

#: beats at the end of a run over which its final heights are averaged
LAST_BEATS = 50


def run_row(catalogue: Path, row: dict[str, str]) -> dict[str, Any] | None:
    """One run's final heights, labels and stop, or None when it has no run file.

    Parameters
    ----------
    catalogue : Path
        The sweep's catalogue folder.
    row : dict
        Its row of ``runs.csv`` (values parsed, :func:`flagellum.sweep.read_table`).

    Returns
    -------
    dict or None
        ``tensors``, ``S``, ``A``, ``status``, ``stop``, ``beats`` (complete beats run),
        ``head_height``, ``centroid_height`` (L, mean over the last :data:`LAST_BEATS`
        beats), ``head_height_drift`` (L per 100 beats over them), ``pitch_deg``,
        ``labels`` (the distinct beat labels of its 20-beat windows, in order),
        ``accumulation_height`` (the analysis's verdict, L, None when it judged the
        height not settled) and ``accumulation_reason``.
    """
    from flagellum.analysis.wall import wall_report

    if not row.get("run_file"):
        return None
    report = wall_report(catalogue / row["run_file"], window_beats=20.0)
    beats = report["beats"]
    head = np.asarray(beats["head_height"], dtype=float)
    last = slice(max(0, head.size - LAST_BEATS), head.size)
    b = np.asarray(beats["beat"], dtype=float)[last]
    drift = float(np.polyfit(b, head[last], 1)[0] * 100.0) if b.size > 2 else None
    labels: list[str] = []
    for w in report["windows"]:
        if not labels or labels[-1] != w["beat_type"]:
            labels.append(w["beat_type"])
    acc = row.get("accumulation_height")
    return {
        "tensors": row["fluid.tensors"], "S": float(row["driving.S"]),
        "A": float(row["driving.A"]), "status": row["status"], "stop": report["stop"],
        "beats": int(head.size),
        "head_height": float(head[last].mean()) if head.size else None,
        "centroid_height": float(np.mean(np.asarray(beats["centroid_height"])[last]))
        if head.size else None,
        "head_height_drift": drift,
        "pitch_deg": float(np.mean(np.asarray(beats["pitch_deg"])[last])) if head.size else None,
        "labels": labels,
        "accumulation_height": float(acc) if acc is not None else None,
        "accumulation_reason": row.get("accumulation_reason") or row.get("reason"),
    }


def table(catalogue: Path) -> list[dict[str, Any]]:
    """:func:`run_row` for every run of the catalogue that has a run file."""
    from flagellum.sweep import read_table

    rows, _ = read_table(catalogue)
    return [r for r in (run_row(catalogue, row) for row in rows) if r is not None]


def figure(rows: list[dict[str, Any]], path: Path) -> None:
    """Head height against A (thesis fig. 7.7): S = 7 triangles, S = 8 circles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    colours = {"swan-brady": "C0", "authors": "C3"}
    for tensors, colour in colours.items():
        for S, marker in ((7.0, "^"), (8.0, "o")):
            pts = sorted((r["A"], r["head_height"], r["stop"]) for r in rows
                         if r["tensors"] == tensors and r["S"] == S and r["head_height"]
                         and r["status"] == "done")
            failed = [r["A"] for r in rows if r["tensors"] == tensors and r["S"] == S
                      and r["status"] != "done"]
            if not pts:
                continue
            a, h, stop = zip(*pts, strict=True)
            ax.plot(a, h, color=colour, lw=0.8)
            for ai, hi, si in pts:
                ax.plot(ai, hi, marker, color=colour,
                        mfc=colour if si == "settled" else "white")
            for ai in failed:  # no height: the run failed (the reason is in the table)
                ax.plot(ai, ax.get_ylim()[0], "x", color=colour, ms=8, clip_on=False)
            ax.plot([], [], marker, color=colour, label=f"S = {S:g}, {tensors}")
    ax.set_xlabel("driving amplitude A")
    ax.set_ylabel("head height above the wall (L), last 50 beats")
    ax.set_title("fig. 7.7: filled settled, open not, x failed", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    args = catalogue_arguments(__doc__, "fig. 7.7", argv)
    rows = table(args.catalogue)
    for r in rows:
        drift = "" if r["head_height_drift"] is None else f"{r['head_height_drift']:+.4f}"
        print(f"{r['tensors']:10s} S={r['S']:g} A={r['A']:4g} {r['status']:6s} "
              f"{r['stop'] or '-':7s} beats={r['beats']:5d} head={r['head_height']:.4f} "
              f"drift/100={drift} {'/'.join(r['labels'])}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    if args.figure is not None:
        figure(rows, args.figure)


if __name__ == "__main__":
    main()
