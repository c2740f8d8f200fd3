"""From a raw frame to a mask of the flagellum (thesis §6.2, first steps).

Background subtraction (a low temporal percentile of the video, and a white top-hat that removes
uneven illumination and anything wider than the head), noise removal (median then
Gaussian filter), contrast normalisation (in units of the background noise, so that the
thresholds need no tuning), hysteresis thresholding, and the choice of the flagellum
among the objects found (area, eccentricity, continuity with the previous frame).

All functions work on 2D arrays in (row, column) pixel coordinates and are applied by
the tracker to a region of interest around the previous frame's cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from skimage.filters import apply_hysteresis_threshold
from skimage.measure import regionprops
from skimage.morphology import skeletonize

__all__ = [
    "Candidate",
    "acquisition_candidates",
    "enhance",
    "has_static_structure",
    "noise_level",
    "temporal_background",
    "threshold",
]


def temporal_background(
    frames: np.ndarray, n_samples: int = 25, percentile: float = 10.0
) -> np.ndarray:
    """Per-pixel low percentile of up to ``n_samples`` frames spread over the video.

    A low percentile rather than the median, so that a pixel that a slow cell covers
    in up to 90 % of the frames still gets its true background; the small negative
    bias this leaves (noise) is removed by the top-hat that follows.

    Parameters
    ----------
    frames : ndarray, shape (T, H, W)
    n_samples : int
    percentile : float

    Returns
    -------
    ndarray, shape (H, W), float32
    """
    n = frames.shape[0]
    index = np.unique(np.linspace(0, n - 1, min(n_samples, n)).astype(int))
    stack = np.asarray(frames[index])  # native pixel type: partitions faster
    k = int(round(percentile / 100.0 * (index.size - 1)))
    return np.partition(stack, k, axis=0)[k].astype(np.float32)


def enhance(
    image: np.ndarray,
    background: np.ndarray | None = None,
    *,
    median_size: int = 3,
    gaussian_sigma: float = 1.0,
    tophat_size: int = 0,
) -> np.ndarray:
    """Background-subtracted, denoised image (intensity above the local background).

    Parameters
    ----------
    image : ndarray, shape (h, w)
        Raw pixel values.
    background : ndarray, shape (h, w), optional
        Subtracted first (e.g. the temporal background).
    median_size : int
        Side of the median filter, pixels (1: none).
    gaussian_sigma : float
        σ of the Gaussian filter, pixels (0: none).
    tophat_size : int
        Side of the square white top-hat, pixels (0: none). Removes smooth illumination
        and objects wider than this; must exceed the head's width.

    Returns
    -------
    ndarray, shape (h, w), float32
    """
    out = np.asarray(image, dtype=np.float32)
    if background is not None:
        out = out - background
    if median_size > 1:
        out = ndimage.median_filter(out, size=median_size, mode="nearest")
    if gaussian_sigma > 0:
        out = ndimage.gaussian_filter(out, gaussian_sigma, mode="nearest", truncate=3.0)
    if tophat_size > 1:
        out = out - ndimage.grey_opening(out, size=(tophat_size, tophat_size), mode="nearest")
    return out


def noise_level(enhanced: np.ndarray) -> tuple[float, float]:
    """Robust level and σ of the background of an enhanced image (median, 1.4826 MAD).

    The cell covers a small fraction of a frame, so these are the background's.
    """
    values = enhanced.ravel()
    if values.size > 200_000:
        values = values[:: values.size // 200_000]
    level = float(np.median(values))
    sigma = 1.4826 * float(np.median(np.abs(values - level)))
    return level, sigma


def threshold(snr: np.ndarray, low: float, high: float) -> np.ndarray:
    """Hysteresis threshold: pixels above ``low`` connected to a pixel above ``high``.

    Parameters
    ----------
    snr : ndarray
        Contrast-normalised image, ``(enhanced - level) / σ``.
    low, high : float
        Thresholds in units of σ.
    """
    return apply_hysteresis_threshold(snr, low, high)


def has_static_structure(
    background: np.ndarray,
    samples: list[np.ndarray],
    *,
    gaussian_sigma: float,
    tophat_size: int,
) -> bool:
    """Whether the temporal median holds a bright compact object (a cell that stays put).

    Compares the brightest compact feature of the median image with those of the raw
    frames; subtracting such a median would erase part of the cell (a tethered head).
    Static debris also answers ``True``, which is harmless (the top-hat remains).
    """
    size = max(tophat_size, 15)
    kwargs = dict(median_size=1, gaussian_sigma=max(gaussian_sigma, 1.0), tophat_size=size)
    bg = enhance(background, **kwargs)
    level, sigma = noise_level(bg)
    peaks = []
    for frame in samples:
        e = enhance(frame, **kwargs)
        lv, _ = noise_level(e)
        peaks.append(float(np.percentile(e, 99.95)) - lv)
    frame_peak = float(np.median(peaks))
    bg_peak = float(np.percentile(bg, 99.95)) - level
    return bg_peak > max(0.15 * frame_peak, 5 * sigma)


@dataclass
class Candidate:
    """A thresholded object that may be the flagellum (full-frame pixel coordinates)."""

    label: int
    area: int
    eccentricity: float
    solidity: float
    bbox: tuple[int, int, int, int]
    centroid: tuple[float, float]
    thinness: float

    def elongated(self, min_eccentricity: float, max_solidity: float, min_thinness: float) -> bool:
        """Elongated enough to be a flagellum rather than round debris: eccentric, or
        filling little of its convex hull (curved), or thin (its skeleton long for its
        area, as for a curled, even looped, flagellum)."""
        return (
            self.eccentricity >= min_eccentricity
            or self.solidity <= max_solidity
            or self.thinness >= min_thinness
        )


def acquisition_candidates(labels: np.ndarray, min_area: int) -> list[Candidate]:
    """Objects of at least ``min_area`` pixels with their shape measurements, largest first.

    ``thinness`` is (skeleton length)² / area, the length-to-width ratio of a thin
    object: tens for a flagellum, about 1 or less for a round particle.
    """
    out = []
    for region in regionprops(labels):
        if region.area < min_area:
            continue
        skeleton_length = float(skeletonize(region.image).sum())
        out.append(
            Candidate(
                label=int(region.label),
                area=int(region.area),
                eccentricity=float(region.eccentricity),
                solidity=float(region.solidity),
                bbox=tuple(int(b) for b in region.bbox),
                centroid=tuple(float(c) for c in region.centroid),
                thinness=skeleton_length**2 / region.area,
            )
        )
    out.sort(key=lambda c: -c.area)
    return out
