"""Synthetic dark-field microscope: what a camera would see of a 3D beating centreline.

The centreline is projected on the focal plane (x, y; z is the optical axis), drawn as
a bright line whose light per unit of (3D) length is uniform and dims out of focus, the
head is drawn as a flattened ellipsoid whose brightness depends on its orientation
(a flat head seen edge-on scatters more, which makes a rolling head flash, thesis
fig. 6.2), everything is blurred by a Gaussian point-spread function, and a background
(possibly uneven), debris, shot noise and read noise are added.

Coordinates follow the tracker's convention: the centre of pixel (row, column) is at
``x = column × pixel_size``, ``y = row × pixel_size`` µm, so that a rendered video's
:attr:`RenderedVideo.truth` can be compared directly with
:func:`flagellum.imaging.track_video`'s output.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from flagellum.imaging.errors import ImagingError
from flagellum.imaging.video import Video

__all__ = [
    "Debris",
    "Microscope",
    "RenderedVideo",
    "head_frames_from_quaternions",
    "illumination",
    "render_video",
    "resample_in_time",
]


@dataclass
class Debris:
    """A round particle: centre ``(x, y)`` in µm at t = 0, radius in µm, peak brightness
    (intensity units above background) and velocity in µm/s."""

    x_um: float
    y_um: float
    radius_um: float = 2.0
    brightness: float = 150.0
    velocity_um_s: tuple[float, float] = (0.0, 0.0)


@dataclass
class Microscope:
    """Optics and camera of the synthetic microscope.

    Attributes
    ----------
    shape : (int, int)
        Frame size (rows, columns) in pixels.
    pixel_size_um : float
        Pixel edge in µm (in the sample).
    psf_sigma_um : float
        σ of the Gaussian point-spread function, µm.
    flagellum_width_um : float
        Diameter of the flagellum, µm (adds to the blur).
    flagellum_brightness : float
        Peak intensity of an in-focus flagellum above the background.
    head_semi_axes_um : (float, float, float) or None
        Semi-axes of the head ellipsoid along d3 (length), the in-face width and d1
        (thickness, the flat-face normal), µm; ``None``: no head.
    head_brightness : float
        Peak intensity of a face-on, in-focus head above the background.
    head_flash : float
        Extra brightness of an edge-on head: the head's light is multiplied by
        ``1 + head_flash × (1 − |n_z|)`` where n is the flat-face normal.
    depth_of_field_um : float or None
        Light dims as ``exp(−Δz² / (2 dof²))`` at a distance Δz from the focal plane;
        ``None``: no dimming.
    focal_plane_um : float or None
        z of the focal plane (default: the mean z of the whole trajectory).
    background : float or ndarray (H, W)
        Background level (an array for uneven illumination, see :func:`illumination`).
    read_noise : float
        σ of the Gaussian camera noise, intensity units.
    photons_per_unit : float or None
        Photons per intensity unit for Poisson shot noise; ``None``: no shot noise.
    dtype : str
        ``"uint8"``, ``"uint16"`` or ``"float32"``; integers are rounded and clipped.
    debris : sequence of Debris
    seed : int or None
        Seed of the noise generator.
    """

    shape: tuple[int, int] = (256, 256)
    pixel_size_um: float = 0.5
    psf_sigma_um: float = 0.35
    flagellum_width_um: float = 0.5
    flagellum_brightness: float = 80.0
    head_semi_axes_um: tuple[float, float, float] | None = (4.0, 2.2, 0.7)
    head_brightness: float = 120.0
    head_flash: float = 1.0
    depth_of_field_um: float | None = 6.0
    focal_plane_um: float | None = None
    background: float | np.ndarray = 20.0
    read_noise: float = 3.0
    photons_per_unit: float | None = None
    dtype: str = "uint16"
    debris: Sequence[Debris] = field(default_factory=tuple)
    seed: int | None = 0


@dataclass
class RenderedVideo:
    """A synthetic video and the ground truth it was drawn from.

    Attributes
    ----------
    video : Video
    truth : ndarray, shape (T, N + 1, 2)
        The expected tracker output in µm (tracker coordinates): the projected head
        centre, then the projected centreline points (or just the centreline, (T, N, 2),
        without a head).
    head_factor : ndarray, shape (T,)
        Orientation factor of the head's brightness (1 face-on).
    offset_um : ndarray, shape (2,)
        Subtracted from the input (x, y) to obtain tracker coordinates.
    """

    video: Video
    truth: np.ndarray
    head_factor: np.ndarray
    offset_um: np.ndarray


def illumination(
    shape: tuple[int, int],
    level: float = 20.0,
    gradient: float = 0.0,
    vignette: float = 0.0,
    angle: float = 0.3,
) -> np.ndarray:
    """An uneven background: ``level`` plus a linear ramp and a central glow.

    Parameters
    ----------
    shape : (int, int)
        Frame shape.
    level : float
        Mean level.
    gradient : float
        Total rise of the ramp across the frame, along ``angle`` (radians).
    vignette : float
        Extra brightness at the centre, falling off as a Gaussian of half the frame size.

    Returns
    -------
    ndarray, shape (H, W), float
    """
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]].astype(float)
    u = (cols / max(shape[1] - 1, 1) - 0.5) * np.cos(angle) + (
        rows / max(shape[0] - 1, 1) - 0.5
    ) * np.sin(angle)
    r2 = ((rows - shape[0] / 2) / (shape[0] / 2)) ** 2 + (
        (cols - shape[1] / 2) / (shape[1] / 2)
    ) ** 2
    return level + gradient * u + vignette * np.exp(-r2)


def head_frames_from_quaternions(quaternion: np.ndarray) -> np.ndarray:
    """Material frames (T, 3, 3) (columns d1, d2, d3) of scalar-first quaternions (T, 4)."""
    from flagellum.rotations import frames

    q = np.ascontiguousarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return frames(q)


def _head_frames(position, head_frame, quaternion, d3) -> np.ndarray:
    n_frames = position.shape[0]
    if head_frame is not None:
        frames = np.asarray(head_frame, dtype=float)
    elif quaternion is not None:
        q = np.asarray(quaternion, dtype=float)
        if q.ndim == 3:
            q = q[:, 0]
        frames = head_frames_from_quaternions(q)
    else:
        if d3 is None:
            tangent = position[:, 1] - position[:, 0]
        else:
            tangent = np.asarray(d3, dtype=float)
        tangent = tangent / np.linalg.norm(tangent, axis=-1, keepdims=True)
        # Flat face normal: perpendicular to d3, as close to the optical axis as possible.
        z = np.array([0.0, 0.0, 1.0])
        normal = z - tangent * (tangent @ z)[:, None]
        bad = np.linalg.norm(normal, axis=-1) < 1e-6
        normal[bad] = np.array([1.0, 0.0, 0.0]) - tangent[bad] * tangent[bad, :1]
        normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
        frames = np.stack([normal, np.cross(tangent, normal), tangent], axis=-1)
    if frames.shape != (n_frames, 3, 3):
        raise ImagingError(
            f"Head orientations of shape {frames.shape} do not match {n_frames} frames."
        )
    return frames


def render_video(
    position: np.ndarray,
    time: np.ndarray,
    microscope: Microscope | None = None,
    *,
    head_frame: np.ndarray | None = None,
    quaternion: np.ndarray | None = None,
    d3: np.ndarray | None = None,
    offset_um: Sequence[float] | None = None,
    view: np.ndarray | None = None,
) -> RenderedVideo:
    """Render a beating centreline as a dark-field-like video.

    Parameters
    ----------
    position : ndarray, shape (T, N, 3) or (T, N, 2)
        Centreline in µm, point 0 at the head (where the flagellum meets the head).
    time : ndarray, shape (T,)
        Frame times in seconds (one frame per row of ``position``; resample first for
        another frame rate).
    microscope : Microscope, optional
        Optics and camera (defaults: :class:`Microscope`).
    head_frame : ndarray, shape (T, 3, 3), optional
        Head orientation, columns d1 (flat-face normal), d2, d3 (along the flagellum).
    quaternion : ndarray, shape (T, N, 4) or (T, 4), optional
        Scalar-first orientations as in simulation files; the first segment's is used.
    d3 : ndarray, shape (T, 3), optional
        Head axis only; the flat face is then taken as facing the objective as much as
        possible. Without any of the three, d3 is the direction of the first segment.
    offset_um : (float, float), optional
        Subtracted from (x, y) to place the cell; default centres the whole
        trajectory's bounding box in the frame.
    view : ndarray, shape (3, 3), optional
        Rotation applied to positions and orientations first (the rows are the
        camera's x, y and optical axes in the input frame).

    Returns
    -------
    RenderedVideo
    """
    mic = microscope or Microscope()
    pos = np.asarray(position, dtype=float)
    t = np.asarray(time, dtype=float)
    if pos.ndim != 3 or pos.shape[-1] not in (2, 3) or pos.shape[1] < 2:
        raise ImagingError(f"position must have shape (T, N, 3) or (T, N, 2), not {pos.shape}.")
    if t.shape != (pos.shape[0],):
        raise ImagingError(f"{t.size} times given for {pos.shape[0]} frames.")
    if pos.shape[-1] == 2:
        pos = np.concatenate([pos, np.zeros(pos.shape[:2] + (1,))], axis=-1)
    frames = None
    if mic.head_semi_axes_um is not None:
        frames = _head_frames(pos, head_frame, quaternion, d3)
    if view is not None:
        view = np.asarray(view, dtype=float)
        pos = pos @ view.T
        if frames is not None:
            frames = view[None] @ frames
    px = float(mic.pixel_size_um)
    height, width = mic.shape

    # Head centre: a semi-axis behind the junction, along -d3.
    if frames is not None:
        a_len = mic.head_semi_axes_um[0]
        head_centre = pos[:, 0] - a_len * frames[:, :, 2]
        everything = np.concatenate([head_centre[:, None], pos], axis=1)
    else:
        head_centre = None
        everything = pos
    if offset_um is None:
        lo = everything[..., :2].reshape(-1, 2).min(axis=0)
        hi = everything[..., :2].reshape(-1, 2).max(axis=0)
        frame_centre = np.array([(width - 1) / 2, (height - 1) / 2]) * px
        offset = (lo + hi) / 2 - frame_centre
    else:
        offset = np.asarray(offset_um, dtype=float)
    z_focus = mic.focal_plane_um if mic.focal_plane_um is not None else float(pos[..., 2].mean())

    rng = np.random.default_rng(mic.seed)
    background = np.broadcast_to(np.asarray(mic.background, dtype=float), (height, width))
    sigma_px = np.hypot(mic.psf_sigma_um, mic.flagellum_width_um / np.sqrt(12)) / px
    line_density = mic.flagellum_brightness * np.sqrt(2 * np.pi) * sigma_px  # per px length
    out_dtype = np.dtype(mic.dtype)
    if out_dtype not in (np.uint8, np.uint16, np.float32):
        raise ImagingError(f"Microscope.dtype must be uint8, uint16 or float32, not {mic.dtype}.")
    video = np.empty((t.size, height, width), dtype=out_dtype)
    head_factor = np.ones(t.size)
    for i in range(t.size):
        acc = np.zeros(height * width)
        _splat_line(acc, pos[i], offset, px, z_focus, mic, line_density, (height, width))
        if frames is not None:
            head_factor[i] = _add_head(
                acc, head_centre[i], frames[i], offset, px, z_focus, mic, (height, width)
            )
        for particle in mic.debris:
            _add_disc(acc, particle, t[i], offset, px, mic, (height, width))
        image = ndimage.gaussian_filter(acc.reshape(height, width), sigma_px, mode="constant")
        image += background
        if mic.photons_per_unit:
            image = (
                rng.poisson(np.clip(image, 0, None) * mic.photons_per_unit) / mic.photons_per_unit
            )
        if mic.read_noise:
            image = image + rng.normal(0.0, mic.read_noise, image.shape)
        if out_dtype.kind == "u":
            image = np.clip(np.rint(image), 0, np.iinfo(out_dtype).max)
        video[i] = image.astype(out_dtype)
    truth = (everything[..., :2] - offset).copy()
    vid = Video(video, t - t[0] if t.size else t, px, "synthetic microscope", "render")
    vid.metadata.update({"offset_um": offset.tolist(), "renderer": "flagellum.imaging.render"})
    return RenderedVideo(vid, truth, head_factor, offset)


def _focus(z: np.ndarray, z_focus: float, mic: Microscope) -> np.ndarray:
    if mic.depth_of_field_um is None:
        return np.ones_like(z)
    return np.exp(-0.5 * ((z - z_focus) / mic.depth_of_field_um) ** 2)


def _splat(acc: np.ndarray, cols: np.ndarray, rows: np.ndarray, w: np.ndarray, shape) -> None:
    """Add weights at sub-pixel (row, col) positions bilinearly (pixel centres at integers)."""
    height, width = shape
    c0 = np.floor(cols).astype(np.int64)
    r0 = np.floor(rows).astype(np.int64)
    fc = cols - c0
    fr = rows - r0
    for dr, dc, ww in (
        (0, 0, (1 - fr) * (1 - fc)),
        (0, 1, (1 - fr) * fc),
        (1, 0, fr * (1 - fc)),
        (1, 1, fr * fc),
    ):
        rr, cc = r0 + dr, c0 + dc
        ok = (rr >= 0) & (rr < height) & (cc >= 0) & (cc < width)
        acc += np.bincount(rr[ok] * width + cc[ok], weights=(w * ww)[ok], minlength=acc.size)


def _splat_line(acc, points, offset, px, z_focus, mic, line_density, shape) -> None:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    step = 0.2 * px
    n = max(int(np.ceil(s[-1] / step)), 2)
    si = (np.arange(n) + 0.5) * (s[-1] / n)
    x = np.interp(si, s, points[:, 0])
    y = np.interp(si, s, points[:, 1])
    z = np.interp(si, s, points[:, 2])
    weight = line_density * (s[-1] / n) / px * _focus(z, z_focus, mic)
    _splat(acc, (x - offset[0]) / px, (y - offset[1]) / px, weight, shape)


def _add_head(acc, centre, frame, offset, px, z_focus, mic, shape) -> float:
    """Draw the projected ellipsoid's column density; return its brightness factor."""
    a_len, a_wid, a_thk = mic.head_semi_axes_um
    d1, d2, d3 = frame[:, 0], frame[:, 1], frame[:, 2]
    # Σ = R diag(a²) Rᵀ; the shadow of the ellipsoid is pᵀ (Σ_xy)⁻¹ p ≤ 1.
    cov = (
        (a_thk**2) * np.outer(d1, d1)
        + (a_wid**2) * np.outer(d2, d2)
        + (a_len**2) * np.outer(d3, d3)
    )
    cov_xy = cov[:2, :2] / px**2
    inv = np.linalg.inv(cov_xy)
    n_z = abs(d1[2])
    factor = 1.0 + mic.head_flash * (1.0 - n_z)
    cx, cy = (centre[0] - offset[0]) / px, (centre[1] - offset[1]) / px
    half = int(np.ceil(a_len / px)) + 2
    c_lo, c_hi = max(int(cx) - half, 0), min(int(cx) + half + 2, shape[1])
    r_lo, r_hi = max(int(cy) - half, 0), min(int(cy) + half + 2, shape[0])
    if c_lo >= c_hi or r_lo >= r_hi:
        return factor
    # Supersample 3×3 per pixel for a smooth outline.
    sub = (np.arange(3) - 1) / 3.0
    rows, cols = np.mgrid[r_lo:r_hi, c_lo:c_hi].astype(float)
    patch = np.zeros(rows.shape)
    for dr in sub:
        for dc in sub:
            u = cols + dc - cx
            v = rows + dr - cy
            q = inv[0, 0] * u * u + 2 * inv[0, 1] * u * v + inv[1, 1] * v * v
            patch += np.sqrt(np.clip(1.0 - q, 0.0, None))
    patch /= 9.0
    # Column density relative to face-on (thickness 2 a_thk at the centre).
    face_on_area = a_len * a_wid
    projected_area = np.pi * np.sqrt(np.linalg.det(cov_xy)) * px**2 / np.pi
    thickness_gain = face_on_area / max(projected_area, 1e-12)
    brightness = (
        mic.head_brightness
        * factor
        * thickness_gain
        * _focus(np.array([centre[2]]), z_focus, mic)[0]
    )
    acc.reshape(shape)[r_lo:r_hi, c_lo:c_hi] += brightness * patch
    return factor


def _add_disc(acc, particle: Debris, t, offset, px, mic, shape) -> None:
    x = particle.x_um + particle.velocity_um_s[0] * t
    y = particle.y_um + particle.velocity_um_s[1] * t
    cx, cy = (x - offset[0]) / px, (y - offset[1]) / px
    r = particle.radius_um / px
    half = int(np.ceil(r)) + 2
    c_lo, c_hi = max(int(cx) - half, 0), min(int(cx) + half + 2, shape[1])
    r_lo, r_hi = max(int(cy) - half, 0), min(int(cy) + half + 2, shape[0])
    if c_lo >= c_hi or r_lo >= r_hi:
        return
    rows, cols = np.mgrid[r_lo:r_hi, c_lo:c_hi].astype(float)
    q = ((cols - cx) ** 2 + (rows - cy) ** 2) / r**2
    acc.reshape(shape)[r_lo:r_hi, c_lo:c_hi] += particle.brightness * np.sqrt(
        np.clip(1 - q, 0, None)
    )


def resample_in_time(
    new_time: np.ndarray,
    time: np.ndarray,
    position: np.ndarray,
    quaternion: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Positions (and orientations) at other times, for another camera frame rate.

    Linear interpolation of the positions; normalised linear interpolation of the
    quaternions (sign-aligned between neighbouring frames). Times outside
    ``[time[0], time[-1]]`` are clipped to the ends.

    Parameters
    ----------
    new_time : ndarray, shape (T',)
    time : ndarray, shape (T,)
        Increasing.
    position : ndarray, shape (T, N, D)
    quaternion : ndarray, shape (T, N, 4) or (T, 4), optional

    Returns
    -------
    position : ndarray, shape (T', N, D)
    quaternion : ndarray or None
    """
    time = np.asarray(time, dtype=float)
    new_time = np.clip(np.asarray(new_time, dtype=float), time[0], time[-1])
    j = np.clip(np.searchsorted(time, new_time, side="right") - 1, 0, max(time.size - 2, 0))
    if time.size == 1:
        return np.repeat(position[:1], new_time.size, axis=0), (
            None if quaternion is None else np.repeat(quaternion[:1], new_time.size, axis=0)
        )
    w = ((new_time - time[j]) / (time[j + 1] - time[j]))[:, None, None]
    pos = np.asarray(position, dtype=float)
    out = (1 - w) * pos[j] + w * pos[j + 1]
    q_out = None
    if quaternion is not None:
        q = np.asarray(quaternion, dtype=float)
        q0, q1 = q[j], q[j + 1].copy()
        flip = np.sum(q0 * q1, axis=-1) < 0
        q1[flip] *= -1
        ww = w if q.ndim == 3 else w[:, :, 0]
        q_out = (1 - ww) * q0 + ww * q1
        q_out /= np.linalg.norm(q_out, axis=-1, keepdims=True)
    return out, q_out
