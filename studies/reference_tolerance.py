"""How much motion does the reference solver's acceptance test leave unresolved?

    python -m studies.reference_tolerance   # -> docs/reports/thesis_labels/reference_tolerance.json
    python -m studies.reference_tolerance --dynamics   # + runs at the reference dt (~10 min)

The authors' solver steps with dt = μΔL⁴/K_B (1.6e-7 for the thesis's filament) and
accepts a step when every position and Lie-algebra residual component is below 1e-6
in absolute value (shared/reference/NOTES.md). In the BDF2 residual
``u − u_old/3 − (2dt/3) dexp⁻¹(ω)`` an error of 1e-6 in u is an angular velocity of
1e-6 / (2dt/3) ≈ 9.4 rad per unit time that the test cannot see (and the same in
units of L per unit time for the positions). Whether that matters depends on how fast
the filament really moves, which scales as S⁴: this measures the rms angular velocity
of the segments (and the rms segment speed) over the last 5 of 10 beats of a converged
run (default step) at k = 2π, A = 5 for several S, and reports the ratio, with the
number of reference steps per beat. It also reports, from the oracle files, how fast
the reference's own error (its 1e-6 run minus its 1e-10 re-solve) grows per step.

With ``--dynamics`` it also runs our solver the reference's way, at dt = μΔL⁴/K_B with
tolerance 1e-6 (and, for comparison, 1e-10), with the authors' couplings, at S = 5
(12 beats) and S = 3 (5 beats), A = 5, k = 2π, from the straight rod with 1e-4 rad
seeded tilts. It records the out-of-plane extent per beat, the roll rate and the label
of the beats after the first two: does a loose tolerance at the tiny step keep the
out-of-plane perturbation alive, or make the beat roll? ``--dynamics-S 5`` runs one S
only (the others are kept from the JSON).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from studies._common import ROOT, THESIS_LABELS, d3_driving, extent_per_beat, load_results, read_run

OUT = THESIS_LABELS / "reference_tolerance.json"
REFERENCE = ROOT.parent / "shared" / "reference"
TOLERANCE = 1e-6


def rates(s: float, a: float, k: float) -> dict:
    """rms segment angular velocity (rad/time) and speed (L/time) of a converged beat."""
    from flagellum import SimulationConfig, simulate

    cfg = SimulationConfig(
        driving=d3_driving(s, a, k),
        time={"beat_cycles": 10},
        output={"per_beat": 60},
    )
    ds = simulate(cfg)
    q = ds.quaternion.values[-301:]
    r = ds.position.values[-301:]
    t = ds.time.values[-301:]
    dot = np.abs(np.einsum("tni,tni->tn", q[1:], q[:-1]))
    angle = 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))
    dt = np.diff(t)[:, None]
    omega = angle / dt
    speed = np.linalg.norm(np.diff(r, axis=0), axis=2) / dt
    return {
        "rms_angular_velocity": float(np.sqrt((omega**2).mean())),
        "rms_speed": float(np.sqrt((speed**2).mean())),
        "reference_dt": cfg.reference_dt,
        "steps_per_beat_at_reference_dt": 2 * math.pi / (s**4) / cfg.reference_dt,
    }


def reference_error_growth() -> dict:
    """Per-step growth of the reference's own error (1e-6 run minus 1e-10 re-solve)."""
    out = {}
    for name in ("free_rpy_S9_A15_k4pi", "wall_rpy_S9_A12_k4pi_h03", "free_rft_S9_A15_k4pi"):
        loose = np.load(REFERENCE / f"{name}.npz")
        tight = np.load(REFERENCE / f"{name}_tight.npz")
        dp = np.abs(loose["position"] - tight["position"]).max(axis=(1, 2))
        dq = np.abs(loose["quaternion"] - tight["quaternion"]).max(axis=(1, 2))
        dz = np.abs(loose["position"][..., 2] - tight["position"][..., 2]).max(axis=1)
        steps = np.arange(1, len(dp) + 1)
        out[name] = {
            "steps": int(len(dp)),
            "position_error_per_step": float(np.polyfit(steps, dp, 1)[0]),
            "quaternion_error_per_step": float(np.polyfit(steps, dq, 1)[0]),
            "height_or_out_of_plane_error_per_step": float(np.polyfit(steps, dz, 1)[0]),
            "position_error_after": float(dp[-1]),
            "quaternion_error_after": float(dq[-1]),
        }
    return out


#: S -> beats of the runs at the reference dt (a reference step costs about 0.2 ms here)
DYNAMICS = {5.0: 12.0, 3.0: 5.0}


def dynamics(s: float, tolerance: float, beats: float) -> dict:
    """Our solver at the reference's dt and the given tolerance (authors' couplings)."""
    import tempfile

    from flagellum import SimulationConfig
    from flagellum.analysis import beat_report
    from flagellum.simulation import run

    cfg = SimulationConfig(
        fluid={"tensors": "authors"},
        driving=d3_driving(s, 5.0, 2 * math.pi),
        time={"dt": "reference", "beat_cycles": beats},
        initial={"perturbation": 1e-4},
        solver={"tolerance": tolerance},
        output={"per_beat": 20},
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.nc"
        status = run(cfg, path).status
        pos, _ = read_run(path)
        rep = beat_report(str(path), skip_cycles=2).to_dict()
    per_beat = [float(f"{v:.3g}") for v in extent_per_beat(pos, cfg.length)]
    return {"S": s, "tolerance": tolerance, "beats": beats, "status": status,
            "extent_per_beat": per_beat, "label": rep["beat_type"],
            "roll_rate": rep["roll_rate"], "roll_activity": rep["roll_activity"]}


def main() -> None:
    import argparse

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dynamics", action="store_true",
                   help="also run S = 3, 5 at the reference dt with tolerance 1e-6 and 1e-10")
    p.add_argument("--dynamics-S", type=float, nargs="+", default=list(DYNAMICS),
                   choices=list(DYNAMICS), help="which S to run with --dynamics")
    args = p.parse_args()
    rows = {}
    for s in (2, 3, 5, 7, 9):
        row = rates(float(s), 5.0, 2 * math.pi)
        bdf2 = 2.0 * row["reference_dt"] / 3.0
        row["unresolved_angular_velocity"] = TOLERANCE / bdf2
        row["unresolved_speed"] = TOLERANCE / bdf2
        row["unresolved_over_rms_angular_velocity"] = (
            row["unresolved_angular_velocity"] / row["rms_angular_velocity"])
        row["unresolved_over_rms_speed"] = row["unresolved_speed"] / row["rms_speed"]
        rows[f"S{s}_A5_k2pi"] = row
        print(f"S = {s}: rms |ω| {row['rms_angular_velocity']:.3g} rad/time, unresolved "
              f"{row['unresolved_angular_velocity']:.3g} "
              f"({row['unresolved_over_rms_angular_velocity']:.1%}); rms speed "
              f"{row['rms_speed']:.3g} L/time ({row['unresolved_over_rms_speed']:.1%}); "
              f"{row['steps_per_beat_at_reference_dt']:.3g} reference steps per beat")
    result = {"tolerance": TOLERANCE, "beats": rows}
    if REFERENCE.exists():
        result["reference_error_growth"] = reference_error_growth()
        for name, g in result["reference_error_growth"].items():
            print(f"{name}: error grows {g['position_error_per_step']:.2g} (position), "
                  f"{g['quaternion_error_per_step']:.2g} (quaternion) per step")
    earlier = load_results(OUT).get("dynamics", {})
    result["dynamics"] = earlier
    if args.dynamics:
        for s in args.dynamics_S:
            for tol in (1e-6, 1e-10):
                d = dynamics(s, tol, DYNAMICS[s])
                result["dynamics"][f"S{s:g}_tol{tol:g}"] = d
                print(f"reference dt, S = {s:g}, tolerance {tol:g}: {d['label']}, σ3/L per "
                      f"beat {d['extent_per_beat']}, roll activity {d['roll_activity']:.2g}",
                      flush=True)
                OUT.write_text(json.dumps(result, indent=1))
    OUT.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
