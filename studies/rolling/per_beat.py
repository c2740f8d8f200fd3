"""Per-beat out-of-plane extent, roll of the beat plane and label of run files.

Usage (from the repository root, with ``PYTHONPATH=src``)::

    python studies/rolling/per_beat.py RUN.nc [RUN.nc ...] --json OUT.json

For every complete beat (period ``2π / drive_frequency`` of the file) of each run:

* ``extent``: median over the beat's frames of ``σ3 / L``, the RMS distance of the
  centreline from its best-fit plane (:func:`flagellum.analysis.geometry.principal_extents`);
* ``flatness``: median ``σ3 / σ2``;
* ``z_range``: largest ``(max z − min z) / L`` of a frame of the beat (the start is in
  the plane ``z = 0``, so this is the lab-frame out-of-plane motion);
* ``tilt_deg``: median angle between the best-fit plane's normal and ``e_z``;
* ``roll_deg``: roll angle of the beat plane about the swimming axis at the end of the
  beat, from ``e_z`` (unwrapped; the plane followed continuously by
  :func:`flagellum.analysis.geometry.beat_plane`);
* ``label``: the classifier's label (:func:`flagellum.analysis.beat_report`) of the last four
  beats up to this one (from beat 4 on).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from flagellum import SIMULATION_TITLE
from flagellum.analysis import beat_report
from flagellum.analysis.geometry import beat_plane, principal_extents
from flagellum.analysis.trajectory import from_array
from flagellum.store import read_run

WINDOW_BEATS = 4


def roll_about_swimming_axis(pos: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Signed angle (rad, unwrapped, shape (T,)) of the beat-plane normal about the
    swimming axis, measured from ``e_z`` (the normal of the starting plane).

    The swimming axis is the displacement of the centroid over the run (the chord of the
    first bent frame when the run is too short to have moved).
    """
    axis = pos[-1].mean(axis=0) - pos[1].mean(axis=0)
    if np.linalg.norm(axis) < 1e-3 * np.linalg.norm(pos[1, -1] - pos[1, 0]):
        axis = pos[1, 0] - pos[1, -1]
    axis = axis / np.linalg.norm(axis)
    ez = np.array([0.0, 0.0, 1.0])
    b = ez - (ez @ axis) * axis
    b /= np.linalg.norm(b)
    c = np.cross(axis, b)
    n = normal if normal[0] @ b >= 0 else -normal  # the followed normal, started near +e_z
    return np.unwrap(np.arctan2(n @ c, n @ b))


def per_beat(path: Path, labels: bool = True) -> dict:
    """Per-beat numbers of one run file (see the module docstring)."""
    arrays, attrs = read_run(path)
    pos = np.asarray(arrays["position"], dtype=float)
    quat = np.asarray(arrays["quaternion"], dtype=float)
    time = np.asarray(arrays["time"], dtype=float)
    unconverged = np.asarray(arrays["unconverged"])
    iterations = np.asarray(arrays["iterations"])
    length = float(np.ravel(attrs["length"])[0])
    omega = float(np.ravel(attrs["drive_frequency"])[0])
    status = str(attrs["status"])
    steps = int(np.asarray(arrays["step"][-1]))
    period = 2.0 * math.pi / omega
    sigma = principal_extents(pos)
    # the straight first frame has no plane: follow the plane from frame 1 on
    plane = beat_plane(pos[1:])
    normal = np.vstack([plane.normal[:1], plane.normal])
    tilt = np.degrees(np.arccos(np.clip(np.abs(normal[:, 2]), 0.0, 1.0)))
    phi = roll_about_swimming_axis(pos, normal)
    z_range = (pos[:, :, 2].max(axis=1) - pos[:, :, 2].min(axis=1)) / length
    beat_of = np.floor(time / period * (1 + 1e-12)).astype(int)
    beats = []
    for b in range(int(beat_of[-1])):
        sel = (beat_of == b) & (np.arange(len(time)) > 0)
        end = int(np.nonzero(beat_of <= b)[0][-1])
        row = {
            "beat": b + 1,
            "extent": float(np.median(sigma[sel, 2] / length)),
            "flatness": float(np.median(sigma[sel, 2] / np.maximum(sigma[sel, 1], 1e-300))),
            "z_range": float(z_range[sel].max()),
            "tilt_deg": float(np.median(tilt[sel])),
            "roll_deg": float(np.degrees(phi[end])),
            "mean_iterations": float(iterations[sel].mean()),
            "label": None,
        }
        if labels and b + 1 >= WINDOW_BEATS:
            w = (beat_of >= b + 1 - WINDOW_BEATS) & (beat_of <= b)
            w[max(int(np.argmax(w)) - 1, 0)] = True  # the frame that starts the window
            traj = from_array(pos[w], time=time[w] - time[w][0], quaternion=quat[w],
                              drive_frequency=omega, title=SIMULATION_TITLE, length=length)
            rep = beat_report(traj).to_dict()
            row["label"] = rep["beat_type"]
            row["label_reason"] = rep["beat_type_reason"]
        beats.append(row)
    return {"file": Path(path).name, "status": status, "steps": steps, "period": period,
            "unconverged_steps": int(unconverged.sum()), "beats": beats}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--json", type=Path, help="write the numbers here")
    ap.add_argument("--no-labels", action="store_true", help="skip the classifier")
    args = ap.parse_args()
    out = [per_beat(p, labels=not args.no_labels) for p in args.runs]
    for run in out:
        print(f"{run['file']}: {run['steps']} steps, {run['status']}, "
              f"{run['unconverged_steps']} unconverged")
        print("  beat  extent/L   sigma3/sigma2  z-range/L  tilt(deg)  roll(deg)  its  label")
        for r in run["beats"]:
            print(f"  {r['beat']:4d}  {r['extent']:.3e}  {r['flatness']:.3e}     "
                  f"{r['z_range']:.3e}  {r['tilt_deg']:.2e}   {r['roll_deg']:+.3e}  "
                  f"{r['mean_iterations']:.2f}  {r['label']}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
