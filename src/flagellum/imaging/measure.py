"""Measurements on tracked videos: roll detection, and the beat analysis of the centrelines.

Imaging-specific quantities live here (head intensity and projected length as
signatures of rolling, thesis fig. 6.2). Curvature, POD, spectra and the beat
frequency come from :mod:`flagellum.analysis`, the same code that analyses
simulations, applied to the tracked centrelines (:func:`analyze_track`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from flagellum.analysis.spectra import modulation
from flagellum.imaging.centreline import curvature_2d
from flagellum.imaging.errors import ImagingError
from flagellum.imaging.track import TrackResult, read_track

__all__ = [
    "RollDetection",
    "TrackAnalysis",
    "analyze_track",
    "curvature_2d",
    "detect_roll",
    "modulation",
]


@dataclass
class RollDetection:
    """Whether the cell rolls, from its head brightness and projected length.

    Attributes
    ----------
    rolling : bool
        The head flashes: its mean intensity varies by more than ``head_threshold``
        of its median (a flat head turning edge-on and face-on, thesis fig. 6.2 top).
    out_of_plane : bool
        The projected (2D) length varies by more than ``length_threshold`` of its
        median: the beat leaves the focal plane (fig. 6.2 middle), by rolling or by a
        non-planar beat.
    head_modulation, length_modulation : float
        The two measured variations (see :func:`modulation`).
    flash_frequency : float or None
        Dominant frequency of the head intensity, Hz. A flat head is brightest twice
        per revolution, so the roll frequency is about half of it.
    roll_frequency : float or None
        ``flash_frequency / 2`` when ``rolling``, else None.
    evidence : str
        ``"head and length"``, ``"head"``, ``"length"`` or ``"none"``.
    """

    rolling: bool
    out_of_plane: bool
    head_modulation: float
    length_modulation: float
    flash_frequency: float | None
    roll_frequency: float | None
    evidence: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary."""
        return {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
                for k, v in self.__dict__.items()}  # fmt: skip


def _even(time: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from flagellum.analysis.spectra import uniform_time

    ok = np.isfinite(values) & np.isfinite(time)
    t, v = uniform_time(time[ok], values[ok])
    return t, np.asarray(v, dtype=float)


def detect_roll(
    time: np.ndarray,
    head_intensity: np.ndarray,
    projected_length: np.ndarray,
    *,
    head_threshold: float = 0.25,
    length_threshold: float = 0.1,
) -> RollDetection:
    """Detect rolling from the head intensity and the projected length.

    Parameters
    ----------
    time : ndarray, shape (T,)
        Seconds.
    head_intensity : ndarray, shape (T,)
        Mean intensity over the head (NaN for frames without one).
    projected_length : ndarray, shape (T,)
        Extracted 2D arclength of each frame (NaN for invalid frames).
    head_threshold, length_threshold : float
        Relative variations above which the head is said to flash and the beat to
        leave the focal plane (defaults of :class:`~flagellum.imaging.settings.RollSettings`).

    Returns
    -------
    RollDetection
    """
    time = np.asarray(time, dtype=float)
    hi = np.asarray(head_intensity, dtype=float)
    ln = np.asarray(projected_length, dtype=float)
    h_mod = modulation(hi)
    l_mod = modulation(ln)
    rolling = bool(np.isfinite(h_mod) and h_mod > head_threshold)
    out_of_plane = bool(np.isfinite(l_mod) and l_mod > length_threshold)
    flash = None
    if np.isfinite(hi).sum() >= 8:
        from flagellum.analysis.spectra import peak_frequency, power_spectrum

        t, v = _even(time, hi)
        dt = float(np.median(np.diff(t)))
        f, p = power_spectrum(v, dt)
        flash = peak_frequency(f, p, fmin=1.0 / (t[-1] - t[0] + dt))
    evidence = {
        (True, True): "head and length",
        (True, False): "head",
        (False, True): "length",
        (False, False): "none",
    }[(rolling, out_of_plane)]
    return RollDetection(
        rolling=rolling,
        out_of_plane=out_of_plane,
        head_modulation=h_mod,
        length_modulation=l_mod,
        flash_frequency=flash,
        roll_frequency=(flash / 2.0) if (rolling and flash) else None,
        evidence=evidence,
    )


@dataclass
class TrackAnalysis:
    """The beat analysis of a tracked video.

    Attributes
    ----------
    analysis : flagellum.analysis.BeatReport
        The analysis module's full result on the valid frames (kymographs, POD,
        spectra, classification, report).
    kymograph : ndarray, shape (T_valid, N)
        Signed 2D curvature (1/µm) of the valid frames, head to tail.
    s : ndarray, shape (N,)
        Arclength of the kymograph's columns, µm.
    time : ndarray, shape (T_valid,)
        Seconds (after the analysis made the sampling even).
    beat_frequency : float or None
        Hz, from the curvature's POD coefficients.
    roll : RollDetection
    """

    analysis: Any
    kymograph: np.ndarray
    s: np.ndarray
    time: np.ndarray
    beat_frequency: float | None
    roll: RollDetection

    @property
    def pod(self):
        """POD of the signed curvature (:class:`flagellum.analysis.POD`)."""
        return self.analysis.modes.pod_signed

    @property
    def spectra(self) -> dict:
        """Normalised spectra (see :attr:`flagellum.analysis.BeatReport.spectra`)."""
        return self.analysis.spectra

    def report(self) -> dict[str, Any]:
        """The analysis report plus the imaging measurements (JSON-able)."""
        out = self.analysis.to_dict()
        out["roll_detection"] = self.roll.to_dict()
        return out


def analyze_track(track, **kwargs: Any) -> TrackAnalysis:
    """Beat analysis of tracked centrelines, through :func:`flagellum.analysis.beat_report`.

    Parameters
    ----------
    track : TrackResult, xarray.Dataset or path
        Output of :func:`~flagellum.imaging.track_video`, or a file written by
        :func:`~flagellum.imaging.write_track`.
    **kwargs
        Passed to :func:`flagellum.analysis.beat_report` (e.g. ``skip_cycles``).

    Returns
    -------
    TrackAnalysis
    """
    from flagellum.analysis import Trajectory, beat_report

    time, position, valid, head, length, settings_roll = _unpack(track)
    if valid.sum() < 8:
        raise ImagingError(
            f"Only {int(valid.sum())} valid frames were tracked; the beat analysis needs at "
            f"least 8 (see the 'flag' variable for why frames were rejected)."
        )
    if valid.mean() < 0.8:
        import warnings

        from flagellum.imaging.errors import ImagingWarning

        warnings.warn(
            f"Only {valid.mean():.0%} of the frames are valid; the analysis interpolates "
            f"across the flagged ones, so frequencies, spectra and POD may be unreliable.",
            ImagingWarning,
            stacklevel=2,
        )
    # the attributes a track file carries (TrackResult.dataset), so that the analysis of a
    # TrackResult and `flagellum analyze TRACK.nc` are the same computation
    attrs = {"length_units": "um", "time_units": "s", "producer": "flagellum track",
             "exact_positions": 0}
    measured = {"time": time, "valid": valid.astype(np.int8), "arclength": length,
                "head_intensity": head}
    traj = Trajectory(time[valid], position[valid], None, attrs, "track", measured)
    result = beat_report(traj, **kwargs)
    roll = detect_roll(time, np.where(valid, head, np.nan), np.where(valid, length, np.nan),
                       **settings_roll)  # fmt: skip
    return TrackAnalysis(
        analysis=result,
        kymograph=result.curvature.values,
        s=result.curvature.s,
        time=result.window.time,
        beat_frequency=result.modes.f_beat,
        roll=roll,
    )


def _unpack(track):
    if isinstance(track, TrackResult):
        rs = track.settings.roll
        return (track.time, track.position, track.valid.astype(bool), track.head_intensity,
                track.arclength, {"head_threshold": rs.head_threshold,
                                  "length_threshold": rs.length_threshold})  # fmt: skip
    ds = track if hasattr(track, "data_vars") else read_track(track)
    missing = [v for v in ("position", "valid", "head_intensity", "arclength") if v not in ds]
    if missing:
        raise ImagingError(
            f"Not a tracker file: variables {', '.join(missing)} are missing "
            f"(use flagellum.analysis for other trajectories)."
        )
    roll = {}
    if "tracker_settings_json" in ds.attrs:
        from flagellum.imaging.settings import TrackSettings

        rs = TrackSettings.model_validate_json(ds.attrs["tracker_settings_json"]).roll
        roll = {"head_threshold": rs.head_threshold, "length_threshold": rs.length_threshold}
    return (np.asarray(ds["time"].values, dtype=float), np.asarray(ds["position"].values),
            np.asarray(ds["valid"].values).astype(bool), np.asarray(ds["head_intensity"].values),
            np.asarray(ds["arclength"].values), roll)  # fmt: skip
