"""Tracking speed on a synthetic 512×512 dark-field video, on one core.

    python benchmarks/imaging_speed.py [--frames 300] [--repeat 3]

Renders a 512×512 video (0.5 µm pixels, a 50 µm flagellum beating at 18 Hz and
swimming, shot and read noise, uneven illumination, two particles of debris) with the
synthetic microscope, then times :func:`flagellum.imaging.track_video` on it (the whole
call: background estimation, noise level, every frame), pinned to one CPU with one
thread for BLAS / OpenMP / numba. Prints frames per second from the wall clock and
from the process CPU time (the latter is the robust number on a shared machine), and
the same for the per-frame 2D curvature and writing the trajectory file.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import platform  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from flagellum.imaging import synthetic_video, track_video, write_track

    rendered, _ = synthetic_video("planar", shape=(512, 512), n_frames=args.frames)
    video = rendered.video
    track_video(video)  # warm up (imports, caches)
    walls, cpus = [], []
    for _ in range(args.repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        result = track_video(video)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    n = video.n_frames
    w0, c0 = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        write_track(result, Path(tmp) / "track.nc")  # includes the per-frame curvature
    w_post, c_post = time.perf_counter() - w0, time.process_time() - c0
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if "model name" in line)
    except (OSError, StopIteration):
        pass
    print(f"machine: {cpu}; python {platform.python_version()}; one core, one thread")
    print(f"video: {n} frames of 512x512 px (uint16), {result.n_valid} tracked valid")
    print(
        f"track_video: {n / min(walls):.0f} frames/s wall (best of {args.repeat}), "
        f"{n / min(cpus):.0f} frames/s CPU; median wall {n / np.median(walls):.0f} frames/s"
    )
    print(
        f"track_video + curvature + write_track: {n / (min(walls) + w_post):.0f} frames/s wall, "
        f"{n / (min(cpus) + c_post):.0f} frames/s CPU"
    )


if __name__ == "__main__":
    main()
