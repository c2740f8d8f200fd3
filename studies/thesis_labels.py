"""Run the thesis's representative beats and compare our labels with the thesis's.

    python -m studies.thesis_labels                       # every case, 150 beats
    python -m studies.thesis_labels --cases rolling_S5_A5_k2pi --beats 400 --skip 300
    python -m studies.thesis_labels --reuse               # re-analyse existing runs
    python -m studies.thesis_labels --cases rolling_S5_A5_k2pi --perturbation 0.01
    python -m studies.thesis_labels --table               # markdown table of the summary
    python -m studies.thesis_labels --figures-only        # redraw the overview figure

For each case of the thesis (ch. 4 figs. 4.7, 4.10, 4.11; ch. 7 figs. 7.1-7.3) and for
each coupling (``tensors = "authors"``, what the thesis used, and the correct default
``"swan-brady"``) this reads the case's shipped example configuration (the one home of the
thesis configurations: ``examples/thesis_ch4/<case>.toml``; the wall cases from
``examples/wall/planar_S9_A12.toml`` at the default BDF3 and the case's start height),
overrides in code what the run varies (tensors, beat cycles, the diagnostic perturbation
and steps per beat), writes the resulting TOML beside the run in ``out/thesis_labels/``,
runs ``flagellum simulate`` (default filament N = 50, a = 0.01, ΔL = 0.02, default
time step, perturbation 1e-6 seed 0, RPY hydrodynamics, ``[output] per_beat = 20``),
analyses it with ``flagellum analyze --json --skip-cycles SKIP`` and
``flagellum plot``, and records the label, its confidence, the deciding numbers, the
wall time and the growth of the out-of-plane extent over time in
``docs/reports/thesis_labels/summary.json`` (merged with what is already there, keyed by
``case/tensors/beats``). Runs go two at a time, each on one thread. Trajectories
(.nc) go to ``out/thesis_labels/`` (gitignored); small PNGs to ``docs/reports/thesis_labels/``.
The run is the issue's acceptance check; docs/reports/thesis-labels.md discusses the results.
``--dry-run`` prints the configurations it would run and exits.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from importlib.resources import files
from pathlib import Path

import numpy as np
import tomli_w

from flagellum.store import remove_run
from studies._common import ROOT, THESIS_LABELS, load_results, read_run, runs_dir

DOCS = THESIS_LABELS
SUMMARY = DOCS / "summary.json"
BIN = Path(sys.executable).parent
TWO_PI = 2.0 * math.pi

# name: (thesis label, S, A, k, wall height in L or None, where in the thesis)
CASES: dict[str, tuple[str, float, float, float, float | None, str]] = {
    "planar_S7_A5_k2pi": ("planar", 7, 5, TWO_PI, None, "fig. 4.7(a)"),
    "planar_S9_A10_k4pi": ("planar", 9, 10, 2 * TWO_PI, None, "figs. 4.10, 4.11"),
    "rolling_S5_A5_k2pi": ("rolling-planar", 5, 5, TWO_PI, None, "figs. 4.7(b), 4.10, 4.11"),
    "helical_S12_A20_k4pi": ("helical", 12, 20, 2 * TWO_PI, None, "fig. 4.7(c)"),
    "helical_S12_A15_k4pi": ("helical", 12, 15, 2 * TWO_PI, None, "figs. 4.10, 4.11"),
    "complex_S15_A20_k4pi": ("complex", 15, 20, 2 * TWO_PI, None, "figs. 4.7(d), 4.10, 4.11"),
    # ch. 7.2: planar in free space; started 1.5 L above the wall, beat plane parallel
    # to it, swims to the wall and turns quasi-planar at about 0.2 L (figs. 7.1-7.3).
    "wall_S9_A12_k4pi_h1.5": (
        "quasi-planar (below 0.2 L)",
        9,
        12,
        2 * TWO_PI,
        1.5,
        "figs. 7.1-7.3, start 1.5 L",
    ),
    # the same swimmer started where the thesis sees the quasi-planar beat
    "wall_S9_A12_k4pi_h0.2": (
        "quasi-planar",
        9,
        12,
        2 * TWO_PI,
        0.2,
        "figs. 7.1-7.3, start at the 0.2 L accumulation height",
    ),
}
TENSORS = ("authors", "swan-brady")

#: The shipped examples, the one home of the thesis configurations (``examples/`` of a
#: source checkout links to them).
EXAMPLES = files("flagellum") / "examples"


def example_for(case: str) -> tuple[str, dict]:
    """The shipped example a case starts from (``examples/``-relative) and what the case
    sets on top of it beyond the run's own settings: the free-space cases are
    ``thesis_ch4/<case>.toml`` as shipped; the wall cases are the wall recipe of figs.
    7.1-7.3 at the default scheme (its ``order = 2`` left out) and the case's start height."""
    if CASES[case][4] is None:
        return f"thesis_ch4/{case}.toml", {}
    return "wall/planar_S9_A12.toml", {"time.order": None, "fluid.wall_height": CASES[case][4],
                                       "initial.seed": 0}


def variant_name(perturbation: float = 1e-6, steps_per_beat: int | None = None) -> str:
    """'' for the issue's settings, else e.g. 'p0.01' or 'spb400' (diagnostic runs)."""
    parts = [] if perturbation == 1e-6 else [f"p{perturbation:g}"]
    parts += [] if steps_per_beat is None else [f"spb{steps_per_beat}"]
    return "_".join(parts)


def run_name(case: str, tensors: str, beats: int, variant: str = "") -> str:
    return (
        f"{case}_{tensors}"
        + ("" if beats == 150 else f"_{beats}b")
        + (f"_{variant}" if variant else "")
    )


def overrides(
    case: str,
    tensors: str,
    beats: int,
    perturbation: float = 1e-6,
    steps_per_beat: int | None = None,
) -> dict:
    """``section.key -> value`` set on the case's example (None: the key left out)."""
    out = dict(example_for(case)[1])
    out["fluid.tensors"] = tensors
    out["time.beat_cycles"] = beats
    if perturbation != 1e-6:
        out["initial.perturbation"] = perturbation
    if steps_per_beat is not None:
        out["time.steps_per_beat"] = steps_per_beat
    return out


def config_source(case: str, tensors: str, beats: int, perturbation: float = 1e-6,
                  steps_per_beat: int | None = None) -> str:
    """Where a run's configuration comes from, as the summary records it."""
    changes = ", ".join(f"{key} = {'(left out)' if value is None else json.dumps(value)}"
                        for key, value in overrides(case, tensors, beats, perturbation,
                                                    steps_per_beat).items())
    return f"examples/{example_for(case)[0]} with {changes}"


def config_toml(
    case: str,
    tensors: str,
    beats: int,
    perturbation: float = 1e-6,
    steps_per_beat: int | None = None,
) -> str:
    """The TOML of one run: the shipped example with the run's overrides."""
    _, s, a, k, wall, where = CASES[case]
    cfg = tomllib.loads((EXAMPLES / example_for(case)[0]).read_text())
    for key, value in overrides(case, tensors, beats, perturbation, steps_per_beat).items():
        section, _, name = key.partition(".")
        if value is None:
            cfg.get(section, {}).pop(name, None)
        else:
            cfg.setdefault(section, {})[name] = value
    driving = cfg["driving"]
    if (driving["S"][2], driving["A"][2], driving["k"][2]) != (s, a, k):
        raise ValueError(f"{example_for(case)[0]} does not drive the case {case}")
    return (f"# thesis {where}: S = {s}, A = {a}, k = {k / math.pi:g}π, driven along d3;\n"
            f"# written by studies/thesis_labels.py from "
            f"{config_source(case, tensors, beats, perturbation, steps_per_beat)}\n"
            + tomli_w.dumps(cfg))


def out_of_plane_history(path: Path, per_beat: int = 20) -> dict:
    """Beat-averaged σ3/σ2 and σ3/L of the centred centreline (best-fit plane), per beat."""
    pos, attrs = read_run(path)
    length = float(np.ravel(attrs["length"])[0])
    from flagellum.analysis.geometry import principal_extents
    from flagellum.analysis.growth import per_beat_median

    ok = np.isfinite(pos).all(axis=(1, 2))
    sv = principal_extents(pos[ok])  # (T, 3)
    ratio = sv[:, 2] / np.maximum(sv[:, 1], 1e-300)
    rb = [float(v) for v in per_beat_median(ratio, per_beat)]
    eb = [float(v) for v in per_beat_median(sv[:, 2] / length, per_beat)]
    return {"flatness_per_beat": rb, "extent_per_beat": eb}


def analyse(nc: Path, skip: float) -> dict:
    out = subprocess.run(
        [str(BIN / "flagellum"), "analyze", str(nc), "--json", "--skip-cycles", str(skip)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)


def plot(nc: Path, skip: float, beats_done: int, wall: bool, dest: Path) -> list[str]:
    """Small PNGs from ``flagellum plot``: the spectra (and limit cycle) of the analysed
    record; the beat cycle and kymographs of its last 6 beat cycles (as thesis figs.
    4.10, 7.3 show 6 cycles; a longer kymograph aliases); near a wall, the head
    trajectory from the start."""
    from PIL import Image

    picks = [
        (skip, ("spectra.png", "limit_cycle.png")),
        (max(skip, beats_done - 6), ("beat_cycle.png", "kymographs.png")),
    ]
    if wall:
        picks.append((0.0, ("head_trajectory.png",)))
    dest.mkdir(parents=True, exist_ok=True)
    kept = []
    for skip_cycles, names in picks:
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(
                [
                    str(BIN / "flagellum"),
                    "plot",
                    str(nc),
                    "-o",
                    tmp,
                    "--skip-cycles",
                    str(skip_cycles),
                    "--dpi",
                    "50",
                ],
                capture_output=True,
                text=True,
                check=True,
            )
            for name in names:
                if (Path(tmp) / name).exists():
                    with Image.open(Path(tmp) / name) as im:  # palette PNG: a third the size
                        im.convert("RGB").quantize(colors=128).save(dest / name, optimize=True)
                    kept.append(str((dest / name).relative_to(ROOT)))
    return kept


def one_run(
    case: str,
    tensors: str,
    beats: int,
    skip: float,
    reuse: bool,
    perturbation: float = 1e-6,
    steps_per_beat: int | None = None,
) -> dict:
    variant = variant_name(perturbation, steps_per_beat)
    name = run_name(case, tensors, beats, variant)
    cfg_path = runs_dir("thesis_labels") / f"{name}.toml"
    cfg_path.write_text(config_toml(case, tensors, beats, perturbation, steps_per_beat))
    nc = runs_dir("thesis_labels") / f"{name}.nc"
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        env[var] = "1"
    wall_time = None
    sim_error = None
    if not (reuse and nc.exists()):
        remove_run(nc)
        t0 = time.perf_counter()
        proc = subprocess.run(
            [str(BIN / "flagellum"), "simulate", str(cfg_path), "-o", str(nc), "-q"],
            capture_output=True,
            text=True,
            env=env,
        )
        wall_time = time.perf_counter() - t0
        if proc.returncode != 0:
            sim_error = (proc.stderr or proc.stdout).strip()[-2000:]
    thesis, s, a, k, wall, where = CASES[case]
    rec: dict = {
        "case": case,
        "tensors": tensors,
        "beats": beats,
        "skip_cycles": skip,
        "variant": variant,
        "perturbation": perturbation,
        "steps_per_beat": steps_per_beat,
        "thesis_label": thesis,
        "thesis_ref": where,
        "S": s,
        "A": a,
        "k_over_pi": k / math.pi,
        "wall_height_start": wall,
        "config": config_source(case, tensors, beats, perturbation, steps_per_beat),
        "simulation_wall_time_s": wall_time,
        "simulation_error": sim_error,
        # beats per viscoelastic time μL⁴/K_B: ω T_ve = S⁴, i.e. S⁴/2π cycles
        "beats_per_viscoelastic_time": s**4 / TWO_PI,
        "viscoelastic_times_simulated": beats * TWO_PI / s**4,
    }
    if not nc.exists():
        return rec
    try:
        rep = analyse(nc, skip)
    except subprocess.CalledProcessError as exc:
        rec["analysis_error"] = (exc.stderr or "").strip()[-2000:]
        return rec
    cls = rep["classification"]
    rec.update(
        {
            "label": rep["beat_type"],
            "confidence": rep["beat_type_confidence"],
            "reason": rep["beat_type_reason"],
            "criteria": cls["criteria"],
            "beat_frequency": rep["beat_frequency"],
            "pod_variance": rep["pod_variance"][:3] if rep["pod_variance"] else None,
            "swimming_speed": rep["swimming_speed"],
            "roll_rate": rep["roll_rate"],
            "mean_curvature": rep["mean_curvature"],
            "mean_abs_torsion": rep["mean_abs_torsion"],
            "out_of_plane": rep["out_of_plane"],
            "out_of_plane_extent": rep["out_of_plane_extent"],
            "roll_activity": rep["roll_activity"],
            "roll_reversal": rep["roll_reversal"],
            "roll_direction": rep["roll_direction"],
            "rocking_amplitude_deg": rep["rocking_amplitude_deg"],
            "repeatability": rep["repeatability"],
            "repeat_period_cycles": rep["repeat_period_cycles"],
            "amplitude_change": rep["amplitude_change"],
            "subharmonic_fraction": rep["subharmonic_fraction"],
            "subharmonic_peaks": rep["subharmonic_peaks"],
            "head_oscillations_per_beat": rep["head_oscillations_per_beat"],
            "head_d3_frequency": rep["head_d3_frequency"],
            "head_roll_rate": rep["head_roll_rate"],
            "torsion_sign_balance": rep["torsion_sign_balance"],
            "cycles_analysed": rep["cycles_analysed"],
            "notes": rep["notes"],
        }
    )
    if wall is not None:
        rec.update(
            {
                key: rep[key]
                for key in (
                    "height_start",
                    "height_end",
                    "min_height",
                    "accumulation_height",
                    "accumulation_reason",
                    "beat_plane_wall_angle_deg",
                )
            }
        )
    used = str(read_run(nc)[1]["config_toml"])  # the resolved settings the run used
    for line in used.splitlines():
        key, _, value = line.partition("=")
        if key.strip() in ("steps_per_beat", "dt", "driving_time"):
            rec[f"used_{key.strip()}"] = value.strip().strip('"')
    hist = out_of_plane_history(nc)
    rec["beats_completed"] = len(hist["flatness_per_beat"])
    rec["flatness_per_beat"] = [float(f"{v:.4g}") for v in hist["flatness_per_beat"]]
    try:
        rec["figures"] = plot(nc, skip, rec["beats_completed"], wall is not None, DOCS / name)
    except subprocess.CalledProcessError as exc:
        rec["plot_error"] = (exc.stderr or "").strip()[-2000:]
    return rec


def overview_figure(summary: dict) -> None:
    """σ3/σ2 per beat for every 150-beat run (log scale): the growth of the 3D beat."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    cases = list(CASES)
    fig = Figure(figsize=(11, 6.2), dpi=70, layout="constrained")
    axes = fig.subplots(2, 4, sharex=False, sharey=True).ravel()
    for ax, case in zip(axes, cases, strict=False):
        for tensors, colour in zip(TENSORS, ("C3", "C0"), strict=True):
            for rec in summary.values():
                if rec.get("case") != case or rec.get("tensors") != tensors or rec.get("variant"):
                    continue
                y = np.asarray(rec.get("flatness_per_beat", []), dtype=float)
                if not len(y):
                    continue
                style = "-" if rec["beats"] == 150 else ":"
                ax.semilogy(
                    np.arange(1, len(y) + 1),
                    np.maximum(y, 1e-12),
                    style,
                    color=colour,
                    lw=1.2,
                    label=f"{tensors} ({rec['beats']} b): {rec.get('label')}",
                )
        ax.axhline(0.25, color="k", lw=0.6, ls="--")
        ax.axvline(50, color="0.6", lw=0.6)
        ax.set_title(f"{case}\nthesis: {CASES[case][0]}", fontsize=8)
        ax.tick_params(labelsize=7)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="lower right")
    for ax in axes[len(cases) :]:
        ax.set_visible(False)
    for ax in axes[4:]:
        ax.set_xlabel("beat", fontsize=8)
    axes[0].set_ylabel("out-of-plane σ3/σ2 (median per beat)", fontsize=8)
    axes[4].set_ylabel("out-of-plane σ3/σ2 (median per beat)", fontsize=8)
    fig.savefig(DOCS / "out_of_plane_growth.png")


def markdown_table(summary: dict) -> str:
    """The case × tensors table of docs/reports/thesis-labels.md, from the summary."""

    def num(x, fmt=".3g"):
        return "–" if x is None else format(x, fmt)

    rows = [
        "| case (thesis fig.) | tensors | beats (skip) | thesis | ours (conf.) | "
        "σ3/σ2 | roll act. (turns/beat) | pod2 | R1 / best R_m | non-harm. | "
        "f/f_drive | v (L/beat) | ⟨κ⟩ | ⟨abs τ⟩ | sim. wall time |",
        "|" + "---|" * 15,
    ]
    order = {c: i for i, c in enumerate(CASES)}
    recs = sorted(
        summary.values(),
        key=lambda r: (order[r["case"]], r["beats"], r.get("variant", ""), r["tensors"]),
    )
    for r in recs:
        c = r.get("criteria", {})
        val = {
            k: (c[k]["value"] if k in c else None)
            for k in ("pod2", "repeatability", "best_repeatability", "subharmonic_fraction")
        }
        label = f"**{r['label']}** ({r['confidence']:.2f})" if "label" in r else "(failed)"
        variant = f", {r['variant']}" if r.get("variant") else ""
        rows.append(
            f"| {r['case']} ({r['thesis_ref']}) | {r['tensors']} | "
            f"{r.get('beats_completed', r['beats'])} ({r['skip_cycles']:g}){variant} | "
            f"{r['thesis_label']} | {label} | {num(r.get('out_of_plane'))} | "
            f"{num(r.get('roll_activity'))} | {num(val['pod2'])} | "
            f"{num(val['repeatability'])} / {num(val['best_repeatability'])} | "
            f"{num(val['subharmonic_fraction'])} | {num(r.get('beat_frequency'), '.4f')} | "
            f"{num(r.get('swimming_speed'))} | {num(r.get('mean_curvature'))} | "
            f"{num(r.get('mean_abs_torsion'))} | {num(r.get('simulation_wall_time_s'), '.0f')} s |"
        )
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="*", default=list(CASES), choices=list(CASES))
    parser.add_argument("--tensors", nargs="*", default=list(TENSORS), choices=TENSORS)
    parser.add_argument("--beats", type=int, default=150)
    parser.add_argument(
        "--skip", type=float, default=50.0, help="cycles discarded before analysing (issue: 50)"
    )
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument(
        "--perturbation",
        type=float,
        default=1e-6,
        help="diagnostic: [initial] perturbation (issue: 1e-6)",
    )
    parser.add_argument(
        "--steps-per-beat",
        type=int,
        default=None,
        help="diagnostic: [time] steps_per_beat (issue: the default)",
    )
    parser.add_argument(
        "--reuse", action="store_true", help="analyse existing .nc files instead of re-simulating"
    )
    parser.add_argument("--figures-only", action="store_true")
    parser.add_argument(
        "--table", action="store_true", help="print the markdown table of the summary and exit"
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="print the configurations to be run and exit"
    )
    args = parser.parse_args()

    if args.dry_run:
        for c in args.cases:
            for t in args.tensors:
                print(config_toml(c, t, args.beats, args.perturbation, args.steps_per_beat))
        return
    summary = load_results(SUMMARY)
    if args.table:
        print(markdown_table(summary))
        return
    if not args.figures_only:
        jobs = [(c, t) for c in args.cases for t in args.tensors]
        t0 = time.perf_counter()
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = {
                pool.submit(
                    one_run,
                    c,
                    t,
                    args.beats,
                    args.skip,
                    args.reuse,
                    args.perturbation,
                    args.steps_per_beat,
                ): (c, t)
                for c, t in jobs
            }
            for fut in futures:
                rec = fut.result()
                key = f"{rec['case']}/{rec['tensors']}/{rec['beats']}"
                if rec["variant"]:
                    key += f"/{rec['variant']}"
                prev = summary.get(key, {})
                if rec["simulation_wall_time_s"] is None:  # reused: keep the timing
                    rec["simulation_wall_time_s"] = prev.get("simulation_wall_time_s")
                summary[key] = rec
                wt = rec["simulation_wall_time_s"]
                print(
                    f"{key:45s} thesis {rec['thesis_label']:28s} ours "
                    f"{rec.get('label')!s:15s} conf {rec.get('confidence', float('nan')):.2f}"
                    f"  f {rec.get('beat_frequency') or float('nan'):.3f}  "
                    f"sim {wt if wt is not None else float('nan'):.0f} s",
                    flush=True,
                )
                SUMMARY.write_text(json.dumps(dict(sorted(summary.items())), indent=1) + "\n")
        print(f"total wall time {time.perf_counter() - t0:.0f} s")
    overview_figure(summary)


if __name__ == "__main__":
    main()
