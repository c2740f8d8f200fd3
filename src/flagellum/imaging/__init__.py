"""Microscope videos of sperm: read, track the flagellum, measure, and simulate a microscope.

The pipeline of thesis ch. 6 in Python: background subtraction, contrast normalisation,
median and Gaussian filters, hysteresis threshold, the flagellum picked among debris,
skeleton, spur removal, sub-pixel smoothing, head located, QC flags; then head
intensity, projected length and roll detection, and the analysis module's curvature,
POD and spectra on the tracked centrelines.
"""

from flagellum.imaging.errors import ImagingError, ImagingWarning, NoCellError, VideoReadError
from flagellum.imaging.render import (
    Debris,
    Microscope,
    RenderedVideo,
    illumination,
    render_video,
)
from flagellum.imaging.settings import TrackSettings, load_settings
from flagellum.imaging.synthetic import synthetic_video
from flagellum.imaging.track import (
    FLAGS,
    TrackResult,
    describe_flags,
    read_track,
    track_video,
    write_track,
)
from flagellum.imaging.video import Video, as_video, read_video

__all__ = [
    "FLAGS",
    "Debris",
    "ImagingError",
    "ImagingWarning",
    "Microscope",
    "NoCellError",
    "RenderedVideo",
    "TrackResult",
    "TrackSettings",
    "Video",
    "VideoReadError",
    "as_video",
    "describe_flags",
    "illumination",
    "load_settings",
    "read_track",
    "read_video",
    "render_video",
    "synthetic_video",
    "track_video",
    "write_track",
]
