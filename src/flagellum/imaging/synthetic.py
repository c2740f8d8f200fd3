"""Test videos with known answers: an analytic beat of :mod:`flagellum.analysis.synthetic`
(its centrelines, head and frequencies known exactly) rendered by the synthetic
microscope of :mod:`flagellum.imaging.render`, for the tracker's tests, its accuracy
study and the documentation's examples."""

from __future__ import annotations

import numpy as np

from flagellum.analysis.synthetic import travelling_wave
from flagellum.imaging.render import Debris, Microscope, illumination, render_video

__all__ = ["synthetic_video"]


def synthetic_video(
    kind: str = "planar",
    *,
    shape: tuple[int, int] = (256, 256),
    n_frames: int = 100,
    frame_rate: float = 200.0,
    pixel_size_um: float = 0.5,
    noise: bool = True,
    uneven: bool = True,
    debris: bool = True,
    seed: int = 0,
    **wave,
):
    """A ready-made synthetic dark-field video of a beating sperm, with its ground truth.

    Parameters
    ----------
    kind : {"planar", "rolling", "tethered"}
        A swimming planar beat, the same beat rolling at 3 revolutions per second
        (beat plane turning out of focus, head flashing), or a planar beat whose head
        stays in place.
    shape, n_frames, frame_rate, pixel_size_um
        Frame size (pixels), length, frame rate (Hz) and pixel size (µm).
    noise : bool
        Shot noise (1 photon per intensity unit) and read noise; else noise-free.
    uneven : bool
        A ramp and a central glow in the background.
    debris : bool
        A large round static particle and a small one drifting across the field.
    seed : int
        Noise seed.
    **wave
        Passed to :func:`flagellum.analysis.synthetic.travelling_wave` (defaults: 50 µm
        flagellum, κ₀ = 0.1/µm, 18 Hz).

    Returns
    -------
    rendered : flagellum.imaging.render.RenderedVideo
    beat : flagellum.analysis.synthetic.SyntheticBeat
    """
    if kind not in ("planar", "rolling", "tethered"):
        raise ValueError(f"kind must be 'planar', 'rolling' or 'tethered', not {kind!r}")
    params = {"beat_frequency": 18.0, "velocity_um_s": (-30.0, 5.0)}
    if kind == "rolling":
        params["roll_frequency"] = 3.0
    if kind == "tethered":
        params["velocity_um_s"] = (0.0, 0.0)
    params.update(wave)
    time = np.arange(n_frames) / frame_rate
    beat = travelling_wave(time, **params)
    background = illumination(shape, 20.0, 30.0, 20.0) if uneven else 20.0
    particles = []
    if debris:
        particles = [
            Debris(20.0, 22.0, radius_um=3.5, brightness=150.0),
            Debris(70.0, -18.0, radius_um=1.5, brightness=100.0, velocity_um_s=(-60.0, 0.0)),
        ]
    mic = Microscope(
        shape=shape,
        pixel_size_um=pixel_size_um,
        background=background,
        debris=particles,
        photons_per_unit=1.0 if noise else None,
        read_noise=3.0 if noise else 0.0,
        seed=seed,
    )
    return render_video(beat.position, beat.time, mic, head_frame=beat.head_frame), beat
