"""Overlays of tracked centrelines on the video frames, for checking by eye.

Valid centrelines are drawn in green with the head centre in yellow; the attempted
curve of flagged frames in red (when there was one). A PNG holds a grid of frames
spread over the video, each titled with its index, time and flags; a video file
(MP4, AVI, GIF or TIFF) holds every frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from skimage.draw import circle_perimeter, line

from flagellum.imaging.errors import ImagingError
from flagellum.imaging.track import TrackResult, describe_flags
from flagellum.imaging.video import Video

__all__ = ["overlay_frames", "write_overlay"]

_GREEN = np.array([60, 230, 60], np.uint8)
_RED = np.array([255, 50, 50], np.uint8)
_YELLOW = np.array([255, 230, 0], np.uint8)


def _display_range(video: Video) -> tuple[float, float]:
    idx = np.unique(np.linspace(0, video.n_frames - 1, min(10, video.n_frames)).astype(int))
    sample = np.asarray(video.frames[idx], dtype=np.float32)
    lo, hi = np.percentile(sample, [1.0, 99.9])
    return float(lo), float(max(hi, lo + 1e-6))


def overlay_frames(
    video: Video, track: TrackResult, frames: np.ndarray | list[int] | None = None
) -> np.ndarray:
    """RGB frames with the centrelines drawn on them.

    Parameters
    ----------
    video : Video
        The tracked video.
    track : TrackResult
        Output of :func:`~flagellum.imaging.track_video` on ``video``.
    frames : sequence of int, optional
        Which frames (default: all).

    Returns
    -------
    ndarray, shape (K, H, W, 3), uint8
    """
    index = np.arange(video.n_frames) if frames is None else np.asarray(frames, dtype=int)
    lo, hi = _display_range(video)
    height, width = video.shape
    out = np.empty((index.size, height, width, 3), np.uint8)
    px = track.pixel_size_um
    for k, i in enumerate(index):
        grey = (np.asarray(video.frames[i], dtype=np.float32) - lo) / (hi - lo)
        out[k] = (np.clip(grey, 0, 1) * 255).astype(np.uint8)[..., None]
        curve = track.position_full[i]
        if not np.all(np.isfinite(curve)):
            continue
        colour = _GREEN if track.valid[i] else _RED
        cols = np.rint(curve[:, 0] / px).astype(int)
        rows = np.rint(curve[:, 1] / px).astype(int)
        for j in range(len(rows) - 1):
            rr, cc = line(rows[j], cols[j], rows[j + 1], cols[j + 1])
            ok = (rr >= 0) & (rr < height) & (cc >= 0) & (cc < width)
            out[k, rr[ok], cc[ok]] = colour
        rr, cc = circle_perimeter(rows[0], cols[0], 3, shape=(height, width))
        out[k, rr, cc] = _YELLOW
    return out


def write_overlay(
    video: Video, track: TrackResult, path: str | Path, *, n_panels: int = 12, fps: float = 20.0
) -> Path:
    """Write an overlay for checking the tracking by eye.

    Parameters
    ----------
    video, track
        The video and its tracking result.
    path : str or Path
        ``.png``: a grid of ``n_panels`` frames spread over the video (titled with index,
        time and flags); ``.mp4`` / ``.avi`` / ``.gif``: every frame as a video played at
        ``fps``; ``.tif``: an RGB stack.
    n_panels : int
        Frames in a PNG grid.
    fps : float
        Playback rate of a video overlay.

    Returns
    -------
    Path
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".png":
        return _write_grid(video, track, path, n_panels)
    rgb = overlay_frames(video, track)
    try:
        if suffix in (".tif", ".tiff"):
            import tifffile

            tifffile.imwrite(path, rgb, photometric="rgb")
        elif suffix in (".mp4", ".avi", ".gif", ".mov", ".mkv"):
            import imageio.v2 as iio

            if suffix == ".gif":
                iio.mimwrite(path, list(rgb), duration=1.0 / fps, loop=0)
            else:
                # Even frame sizes for the common codecs.
                h, w = rgb.shape[1] - rgb.shape[1] % 2, rgb.shape[2] - rgb.shape[2] % 2
                with iio.get_writer(path, format="FFMPEG", fps=fps, macro_block_size=1) as wr:
                    for frame in rgb:
                        wr.append_data(np.ascontiguousarray(frame[:h, :w]))
        else:
            raise ImagingError(
                f"Unknown overlay type '{suffix}': use .png (a grid of frames), .mp4, .avi, "
                f".gif or .tif."
            )
    except ImagingError:
        raise
    except Exception as exc:
        raise ImagingError(f"Could not write the overlay {path}: {exc}.") from None
    return path


def _write_grid(video: Video, track: TrackResult, path: Path, n_panels: int) -> Path:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    index = np.unique(np.linspace(0, video.n_frames - 1, min(n_panels, video.n_frames)).astype(int))
    rgb = overlay_frames(video, track, index)
    n_cols = min(4, index.size)
    n_rows = int(np.ceil(index.size / n_cols))
    aspect = video.shape[0] / video.shape[1]
    fig, axes = plt.subplots(
        n_rows, n_cols, figsize=(3.2 * n_cols, 3.2 * n_rows * aspect + 0.4 * n_rows), squeeze=False
    )
    for ax in axes.ravel():
        ax.axis("off")
    for k, i in enumerate(index):
        ax = axes.ravel()[k]
        ax.imshow(rgb[k], interpolation="nearest")
        flags = ", ".join(describe_flags(track.flag[i])) or "ok"
        ax.set_title(f"frame {i}  t = {track.time[i]:.4g} s\n{flags}", fontsize=8,
                     color="black" if track.valid[i] else "red")  # fmt: skip
    fig.suptitle(
        f"{Path(str(track.source)).name}: {track.n_valid}/{track.valid.size} frames valid",
        fontsize=10,
    )
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=100)
    except Exception as exc:
        raise ImagingError(f"Could not write the overlay {path}: {exc}.") from None
    finally:
        plt.close(fig)
    return path
