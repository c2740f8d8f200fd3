"""The beat report is unchanged: record it once, compare it key for key after a change.

``record DIR`` writes, with the code that is installed now:

* ``DIR/cli/<name>.json``: the JSON of ``flagellum analyze FILE --json`` for every
  ``*.nc`` file in the run folders given (``--runs``), plus ``--skip-cycles 5`` on
  the first two of them (``<name>__skip5.json``);
* ``DIR/api/<case>.json`` and ``DIR/api/<case>.npz``: the report dictionary and the
  per-frame arrays of the Python API on synthetic trajectories (a 3D planar wave
  with orientations, a 3D helix, a noisy 2D projection without orientations).

``compare DIR`` recomputes the same things and compares them key for key (same keys
in the same order, strings and None equal, numbers to ``--rtol`` relative, 1e-12 by
default); it prints one line per difference and exits 1 when there is any.

Run as ``python benchmarks/report_regression.py record BASELINE_DIR --runs RUNS_DIR
--runs TRACKS_DIR`` (then ``compare`` with the same arguments), with folders of run files
and of tracks of your own.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

SKIP_CYCLES = 5


def _api_cases() -> dict[str, Any]:
    from flagellum.analysis import synthetic as syn

    return {
        "planar3d": syn.planar_wave(n_cycles=10, frames_per_beat=24),
        "helical3d": syn.helical_wave(n_cycles=10, frames_per_beat=24),
        "noisy2d": syn.project_2d(syn.planar_wave(n_cycles=10, frames_per_beat=24,
                                                  noise=2e-3, seed=3)),
    }


def _api_outputs(traj: Any) -> tuple[dict, dict[str, np.ndarray]]:
    """The report dictionary and the per-frame arrays of the public Python API."""
    from flagellum import analysis

    if hasattr(analysis, "beat_report"):
        rep = analysis.beat_report(traj, skip_cycles=1.0)
        report = rep.to_dict()
        arrays = {"time": rep.window.time, "kappa": rep.geometry.kappa,
                  "signed_curvature": rep.curvature.values, "angle": rep.geometry.angle,
                  "head": rep.swimming.head, "pod_signed_modes": rep.modes.pod_signed.modes,
                  "pod_signed_coefficients": rep.modes.pod_signed.coefficients,
                  "tau": rep.geometry.tau, "roll": rep.roll.angle}
    else:  # the code before the report had a shape (how the baseline was recorded)
        rep = analysis.beat_report(traj, skip_cycles=1.0)
        report = rep.report
        arrays = {"time": rep.time, "kappa": rep.kappa, "signed_curvature": rep.signed_curvature,
                  "angle": rep.angle, "head": rep.head,
                  "pod_signed_modes": rep.pod_signed.modes,
                  "pod_signed_coefficients": rep.pod_signed.coefficients,
                  "tau": rep.tau, "roll": rep.roll}
    arrays = {k: v for k, v in arrays.items() if v is not None}
    for name, (f, p) in rep.spectra.items():
        arrays[f"spectrum_{name}_f"] = f
        arrays[f"spectrum_{name}_p"] = p
    return report, arrays


def _cli_json(path: Path, skip: float | None) -> dict:
    cmd = [sys.executable, "-m", "flagellum.cli", "analyze", str(path), "--json"]
    if skip:
        cmd += ["--skip-cycles", str(skip)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        return {"__exit__": out.returncode, "__stderr__": out.stderr.strip()[-400:]}
    return json.loads(out.stdout)


def _cli_cases(runs: list[Path]) -> list[tuple[str, Path, float | None]]:
    files = sorted(p for d in runs for p in sorted(Path(d).glob("*.nc")))
    cases = [(p.stem, p, None) for p in files]
    cases += [(f"{p.stem}__skip{SKIP_CYCLES}", p, SKIP_CYCLES) for p in files[:2]]
    return cases


def record(out: Path, runs: list[Path]) -> None:
    (out / "cli").mkdir(parents=True, exist_ok=True)
    (out / "api").mkdir(parents=True, exist_ok=True)
    for name, path, skip in _cli_cases(runs):
        (out / "cli" / f"{name}.json").write_text(json.dumps(_cli_json(path, skip)))
        print("recorded", name, flush=True)
    for name, traj in _api_cases().items():
        report, arrays = _api_outputs(traj)
        (out / "api" / f"{name}.json").write_text(json.dumps(report))
        np.savez(out / "api" / f"{name}.npz", **arrays)
        print("recorded api", name, flush=True)


def diff(a: Any, b: Any, rtol: float, where: str = "") -> list[str]:
    """Differences between two JSON-like values (dict key order included)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            return [f"{where}: keys differ: only before {sorted(set(a) - set(b))}, only "
                    f"after {sorted(set(b) - set(a))}, or order changed"]
        return [d for k in a for d in diff(a[k], b[k], rtol, f"{where}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} -> {len(b)}"]
        pairs = enumerate(zip(a, b, strict=True))
        return [d for i, (x, y) in pairs for d in diff(x, y, rtol, f"{where}[{i}]")]
    num = (int, float)
    if isinstance(a, num) and isinstance(b, num) and not isinstance(a, bool) \
            and not isinstance(b, bool):
        if a == b or math.isclose(a, b, rel_tol=rtol, abs_tol=0.0):
            return []
        return [f"{where}: {a!r} -> {b!r}"]
    return [] if (a == b and type(a) is type(b)) else [f"{where}: {a!r} -> {b!r}"]


def compare(out: Path, runs: list[Path], rtol: float) -> int:
    problems: list[str] = []
    n = 0
    for name, path, skip in _cli_cases(runs):
        before = json.loads((out / "cli" / f"{name}.json").read_text())
        problems += diff(before, _cli_json(path, skip), rtol, f"cli/{name}")
        n += 1
    for name, traj in _api_cases().items():
        report, arrays = _api_outputs(traj)
        before = json.loads((out / "api" / f"{name}.json").read_text())
        problems += diff(before, json.loads(json.dumps(report)), rtol, f"api/{name}")
        saved = np.load(out / "api" / f"{name}.npz")
        if sorted(saved.files) != sorted(arrays):
            problems.append(f"api/{name}: arrays {sorted(saved.files)} -> {sorted(arrays)}")
        for k in saved.files:
            if k in arrays and not (saved[k].shape == np.shape(arrays[k]) and np.allclose(
                    saved[k], arrays[k], rtol=rtol, atol=0.0, equal_nan=True)):
                problems.append(f"api/{name}: array {k} differs")
        n += 1
    for p in problems:
        print(p)
    print(f"{n} cases compared, {len(problems)} differences (rtol {rtol:g})")
    return 1 if problems else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mode", choices=("record", "compare"))
    ap.add_argument("out", type=Path)
    ap.add_argument("--runs", type=Path, action="append", default=[])
    ap.add_argument("--rtol", type=float, default=1e-12)
    args = ap.parse_args()
    if args.mode == "record":
        record(args.out, args.runs)
        return 0
    return compare(args.out, args.runs, args.rtol)


if __name__ == "__main__":
    sys.exit(main())
