"""Parameters of the video pipeline, with defaults that need no tuning on typical videos.

All parameters live in one validated :class:`TrackSettings` object, split in small
sections. Override any of them from a TOML file (or a dict) that names only what
changes; unknown keys and wrong types are refused with a message naming the key::

    [threshold]
    low = 2.5        # hysteresis thresholds, in units of the background noise

    [select]
    max_jump_um = 25

Lengths are in µm where they describe the cell (converted with the video's pixel size)
and in pixels where they describe the image processing.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from flagellum.imaging.errors import ImagingError

__all__ = ["TrackSettings", "load_settings"]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


class BackgroundSettings(_Section):
    """Background subtraction (the first step of the thesis' pipeline)."""

    temporal: Literal["auto", "on", "off"] = Field(
        "auto",
        description="Subtract the per-pixel temporal background (10th percentile of "
        "sampled frames). 'auto' does so unless part of the cell stays put (a tethered "
        "head would vanish) or static debris is present.",
    )
    temporal_frames: int = Field(
        25, ge=3, description="Frames sampled for the temporal background."
    )
    spatial_size_um: float = Field(
        12.0,
        ge=0,
        description="Side of the square white top-hat that removes uneven illumination and "
        "anything wider than the head; 0 disables it.",
    )


class FilterSettings(_Section):
    """Noise removal: a median filter then a Gaussian filter (in pixels)."""

    median_size: int = Field(3, ge=1, description="Median filter size in pixels (1: none).")
    gaussian_sigma_px: float = Field(1.0, ge=0, description="Gaussian filter σ in pixels.")


class ThresholdSettings(_Section):
    """Hysteresis thresholds in units of the background noise σ (contrast-normalised)."""

    low: float = Field(3.0, gt=0, description="Pixels above this join an object.")
    high: float = Field(7.0, gt=0, description="An object needs at least one pixel above this.")

    @model_validator(mode="after")
    def _ordered(self) -> ThresholdSettings:
        if self.high < self.low:
            raise ValueError(f"high ({self.high}) must be at least low ({self.low})")
        return self


class SelectSettings(_Section):
    """Which object is the flagellum, and how far it may move between frames."""

    min_area_px: int = Field(20, ge=1, description="Smallest object considered, in pixels.")
    min_eccentricity: float = Field(
        0.85, ge=0, le=1, description="Objects rounder than this are debris (unless thin)."
    )
    max_solidity: float = Field(
        0.5,
        ge=0,
        le=1,
        description="A curled flagellum with low eccentricity is still accepted when its "
        "area fills at most this fraction of its convex hull.",
    )
    min_thinness: float = Field(
        4.0,
        gt=0,
        description="A curled or looped flagellum is also accepted when its (skeleton "
        "length)² / area, its length-to-width ratio, is at least this.",
    )
    max_jump_um: float = Field(
        15.0, gt=0, description="Largest head displacement between frames before 'lost'."
    )
    roi_margin_um: float = Field(
        10.0,
        gt=0,
        description="Margin around the previous cell searched in the next frame (then four "
        "times as far, then the whole frame, if the cell reaches the border of the region).",
    )


class CentrelineSettings(_Section):
    """Skeleton to centreline: spur removal, sub-pixel refinement, low-pass, resampling."""

    n_points: int = Field(100, ge=5, description="Points per centreline, uniform in arclength.")
    knot_spacing_um: float = Field(
        6.0,
        gt=0,
        description="Knot spacing of the least-squares cubic spline, the low-pass filter "
        "of the centreline (at least 5 pixels are used). Shorter keeps finer bends and more "
        "noise; keep it below about an eighth of the beat's wavelength.",
    )
    subpixel: bool = Field(True, description="Refine each point on the intensity ridge.")
    profile_halfwidth_px: float = Field(
        3.0, gt=0, description="Half-length of the normal intensity profiles."
    )
    max_spur_um: float = Field(
        5.0,
        gt=0,
        description="Side branches of the skeleton longer than this mean a crossing or an "
        "attached object: the frame is flagged 'branched'.",
    )
    max_gap_um: float = Field(
        6.0,
        ge=0,
        description="Pieces of the flagellum beyond the tail end, across a gap up to this "
        "long (a dim, out-of-focus stretch), are joined on; 0 disables.",
    )
    truncate: Literal["min", "none"] = Field(
        "min",
        description="'min': position holds every valid frame truncated at the shortest "
        "extracted arclength (thesis ch. 6); 'none': each frame's whole length.",
    )


class HeadSettings(_Section):
    """Locating the head and measuring its brightness."""

    radius_um: float = Field(
        2.5,
        gt=0,
        description="Radius of the disc over which the head intensity is averaged; the head "
        "centre is looked for within 3 radii of the thick end of the skeleton.",
    )
    min_width_ratio: float = Field(
        1.25,
        ge=1,
        description="The head end must be at least this much wider than the flagellum; "
        "otherwise the frame is flagged 'no_head' (first frame) or continuity decides.",
    )


class QCSettings(_Section):
    """Quality flags: frames failing these checks are marked instead of returned wrong."""

    edge_margin_px: int = Field(
        1, ge=0, description="A cell within this many pixels of the border is 'at_edge'."
    )
    min_hole_area_px: int = Field(
        3,
        ge=1,
        description="A hole this large in the cell, ringed by the bright flagellum, means it "
        "crosses itself.",
    )
    min_length_fraction: float = Field(
        0.6, ge=0, le=1, description="Frames shorter than this fraction of the median: 'short'."
    )


class RollSettings(_Section):
    """Roll detection from the head intensity and the projected length (thesis fig. 6.2)."""

    head_threshold: float = Field(
        0.25,
        gt=0,
        description="Rolling when the head intensity varies by more than this fraction of "
        "its median (5th to 95th percentile).",
    )
    length_threshold: float = Field(
        0.1,
        gt=0,
        description="Out-of-plane motion when the projected length varies by more than "
        "this fraction of its median (5th to 95th percentile).",
    )


class TrackSettings(_Section):
    """All parameters of :func:`flagellum.imaging.track_video`."""

    background: BackgroundSettings = Field(default_factory=BackgroundSettings)
    filter: FilterSettings = Field(default_factory=FilterSettings)
    threshold: ThresholdSettings = Field(default_factory=ThresholdSettings)
    select: SelectSettings = Field(default_factory=SelectSettings)
    centreline: CentrelineSettings = Field(default_factory=CentrelineSettings)
    head: HeadSettings = Field(default_factory=HeadSettings)
    qc: QCSettings = Field(default_factory=QCSettings)
    roll: RollSettings = Field(default_factory=RollSettings)


def load_settings(
    source: str | Path | dict[str, Any] | TrackSettings | None = None,
) -> TrackSettings:
    """Validated tracking settings from a TOML file, a dict, or the defaults.

    Parameters
    ----------
    source : path, dict, TrackSettings or None
        A TOML file (only the keys that differ from the defaults), a nested dict of the
        same shape, an existing settings object (returned as is) or ``None`` (defaults).
        A TOML file may put everything under an ``[imaging]`` table, so that the same
        file can hold other sections of a project's configuration.

    Raises
    ------
    ImagingError
        Unreadable TOML, unknown keys, wrong types or out-of-range values, with every
        problem listed by its dotted key.
    """
    if source is None:
        return TrackSettings()
    if isinstance(source, TrackSettings):
        return source
    where = "settings"
    if isinstance(source, (str, Path)):
        where = str(source)
        try:
            with open(source, "rb") as fh:
                data = tomllib.load(fh)
        except FileNotFoundError:
            raise ImagingError(f"Settings file {source} does not exist.") from None
        except tomllib.TOMLDecodeError as exc:
            raise ImagingError(f"Settings file {source} is not valid TOML: {exc}.") from None
        if set(data) == {"imaging"}:
            data = data["imaging"]
    else:
        data = dict(source)
    try:
        return TrackSettings.model_validate(data)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            key = ".".join(str(p) for p in err["loc"]) or "(top level)"
            if err["type"] == "extra_forbidden":
                problems.append(f"unknown key '{key}'")
            else:
                problems.append(f"'{key}': {err['msg']} (got {err.get('input')!r})")
        sections = ", ".join(TrackSettings.model_fields)
        raise ImagingError(
            f"Invalid tracking settings in {where}: " + "; ".join(problems) + f". Valid "
            f"sections are {sections}; see docs/imaging.md for every key and its default."
        ) from None
