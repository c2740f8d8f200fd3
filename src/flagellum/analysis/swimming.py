"""Swimming kinematics: velocity, roll of the beat plane, head oscillations, wall height.

Conventions
-----------
* The head is the first centreline point (s = 0), as in the thesis.
* Mean velocities are least-squares slopes of the centroid of the centreline over
  the whole analysed record (the centroid does not carry the head's within-beat
  oscillation); speeds per beat divide by ``L * f_ref`` with ``f_ref`` the driving
  frequency (the thesis's beat period) when known, else the measured beat frequency.
* The forward axis is the swimming direction when the swimmer moves by more than
  1 % of its length per beat, otherwise the long axis pointing to the head. Roll
  angles are right-handed about the forward axis.
* The beat-plane roll is measured incrementally, frame to frame, about the
  (one-beat moving-averaged) long axis of the filament, so that a slowly turning
  swimmer (circling near a wall) is handled; the roll angle is then averaged over
  one beat period, which removes the within-beat wobble of the plane and noise.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "accumulation_height",
    "cycle_samples",
    "forward_axis",
    "moving_average",
    "roll_angle",
    "roll_statistics",
    "swimming_velocity",
    "transverse",
    "wall_angle",
]


def moving_average(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average along axis 0 with edge-shrinking windows.

    Parameters
    ----------
    x : ndarray, shape (T, ...)
    width : int
        Window length in samples (>= 1).

    Returns
    -------
    ndarray, shape (T, ...)
    """
    x = np.asarray(x, dtype=float)
    width = max(int(width), 1)
    if width == 1 or x.shape[0] < 2:
        return x.copy()
    c = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)], axis=0)
    n = x.shape[0]
    i = np.arange(n)
    lo = np.clip(i - width // 2, 0, n)
    hi = np.clip(i - width // 2 + width, 0, n)
    shape = (n,) + (1,) * (x.ndim - 1)
    return (c[hi] - c[lo]) / (hi - lo).reshape(shape)


def swimming_velocity(time: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Mean velocity of the centroid (least-squares slope), shape (D,).

    Parameters
    ----------
    time : ndarray, shape (T,)
    points : ndarray, shape (T, N, D)
        Centrelines (evenly spaced in arclength, so the centroid is the
        arclength-weighted mean position).

    Returns
    -------
    ndarray, shape (D,)
        Length per time unit.
    """
    centroid = np.asarray(points).mean(axis=1)
    t = np.asarray(time) - np.mean(time)
    return (t @ (centroid - centroid.mean(axis=0))) / max(float(t @ t), 1e-300)


def cycle_samples(time: np.ndarray, x: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """One-period moving average of ``x`` sampled at every half period.

    Parameters
    ----------
    time : ndarray, shape (T,)
        Evenly spaced.
    x : ndarray, shape (T, ...)
    period : float

    Returns
    -------
    t_k : ndarray, shape (K,)
    x_k : ndarray, shape (K, ...)
        Averages over ``[t_k - period/2, t_k + period/2]``, only windows that fit
        in the record.
    """
    dt = float(np.median(np.diff(time)))
    w = max(int(round(period / dt)), 1)
    sm = moving_average(x, w)
    half = w // 2
    if time.size <= w:
        return time[[time.size // 2]], sm[[time.size // 2]]
    step = max(w // 2, 1)
    idx = np.arange(half, time.size - (w - half) + 1, step)
    if idx.size == 0:
        idx = np.array([time.size // 2])
    return time[idx], sm[idx]


def forward_axis(
    e1: np.ndarray, velocity: np.ndarray, length: float, beat_period: float | None
) -> np.ndarray:
    """Unit forward (swimming) direction, shape (3,).

    Parameters
    ----------
    e1 : ndarray, shape (T, 3)
        Long axis of each frame, head to tail.
    velocity : ndarray, shape (3,)
        Mean swimming velocity.
    length : float
        Filament length.
    beat_period : float or None
        Used to decide whether the swimmer moves (>= 1 % of L per beat).
    """
    head_dir = -np.mean(e1, axis=0)
    nh = np.linalg.norm(head_dir)
    head_dir = head_dir / nh if nh > 0 else np.array([1.0, 0.0, 0.0])
    speed = float(np.linalg.norm(velocity))
    if beat_period is not None and speed * beat_period >= 0.01 * length:
        return velocity / speed
    return head_dir


def transverse(vectors: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Components of vectors perpendicular to ``axis``, in a fixed basis, shape (T, 2)."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    a = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = a - np.dot(a, axis) * axis
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(axis, b1)
    v = np.asarray(vectors, dtype=float)
    return np.stack([v @ b1, v @ b2], axis=-1)


def roll_angle(
    normal: np.ndarray, e1: np.ndarray, forward: np.ndarray, smooth: int = 1
) -> np.ndarray:
    """Cumulative roll angle of a direction field about the long axis.

    Parameters
    ----------
    normal : ndarray, shape (T, 3)
        Vector whose roll is measured (beat-plane normal, or d3 at the head).
    e1 : ndarray, shape (T, 3)
        Long axis, head to tail, per frame.
    forward : ndarray, shape (3,)
        Forward direction; angles are right-handed about it.
    smooth : int
        Moving-average width (frames) applied to ``e1`` before use.

    Returns
    -------
    ndarray, shape (T,)
        Unwrapped roll angle in radians, 0 at the first frame.
    """
    axis = moving_average(np.asarray(e1, dtype=float), smooth)
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    if np.dot(axis.mean(axis=0), forward) < 0:
        axis = -axis
    mid = axis[1:] + axis[:-1]
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    n0, n1 = normal[:-1], normal[1:]
    p0 = n0 - np.sum(n0 * mid, axis=1, keepdims=True) * mid
    p1 = n1 - np.sum(n1 * mid, axis=1, keepdims=True) * mid
    dphi = np.arctan2(np.sum(np.cross(p0, p1) * mid, axis=1), np.sum(p0 * p1, axis=1))
    return np.concatenate([[0.0], np.cumsum(dphi)])


def roll_statistics(time: np.ndarray, phi: np.ndarray, period: float) -> dict:
    """Net roll, reversals and rocking of a roll angle.

    Parameters
    ----------
    time : ndarray, shape (T,)
    phi : ndarray, shape (T,)
        Roll angle (radians), e.g. from :func:`roll_angle`.
    period : float
        Beat period.

    Returns
    -------
    dict
        ``rate`` (turns per beat, signed: least-squares slope of the one-beat
        averaged angle), ``rate_per_time`` (rad per time unit), ``activity``
        (total variation of the averaged angle, turns per beat),
        ``reversal`` (0 when the angle only ever turns one way, 0.5 when it goes
        back and forth as much: ``min(P+, P-) / (P+ + P-)`` of its increments),
        ``rocking_deg`` (half the peak-to-peak range of the averaged angle after
        removing the steady roll, degrees).
    """
    tk, pk = cycle_samples(time, phi, period)
    if tk.size < 3:
        return {
            "rate": None,
            "rate_per_time": None,
            "activity": None,
            "reversal": None,
            "rocking_deg": None,
        }
    tc = tk - tk.mean()
    slope = float(tc @ (pk - pk.mean()) / (tc @ tc))
    inc = np.diff(pk)
    pos, neg = float(inc[inc > 0].sum()), float(-inc[inc < 0].sum())
    duration = (tk[-1] - tk[0]) / period
    activity = (pos + neg) / (2 * np.pi * duration) if duration > 0 else 0.0
    resid = pk - (pk.mean() + slope * tc)
    return {
        "rate": slope * period / (2 * np.pi),
        "rate_per_time": slope,
        "activity": activity,
        "reversal": min(pos, neg) / (pos + neg) if pos + neg > 0 else 0.0,
        "rocking_deg": float(np.degrees(0.5 * (resid.max() - resid.min()))),
    }


def wall_angle(normal: np.ndarray) -> np.ndarray:
    """Angle between the beat plane and a wall at z = 0, degrees, shape (T,).

    0 when the beat plane is parallel to the wall, 90 when perpendicular.
    """
    n = np.asarray(normal, dtype=float)
    return np.degrees(np.arccos(np.clip(np.abs(n[:, 2]) / np.linalg.norm(n, axis=1), 0, 1)))


def _slope(t: np.ndarray, h: np.ndarray) -> float:
    """Least-squares slope of ``h(t)``."""
    tc = t - t.mean()
    return float(tc @ (h - h.mean()) / (tc @ tc))


def accumulation_height(
    time: np.ndarray,
    height: np.ndarray,
    period: float,
    length: float,
    window_cycles: float = 5.0,
    tolerance: float = 0.01,
    contact: float = 0.02,
    rate_tolerance: float = 2e-5,
) -> tuple[float | None, str]:
    """Height at which a swimmer settles above a wall, if it has settled.

    The head height is averaged over each beat (one-period moving average,
    sampled every half period). The swimmer has settled when, over the last
    ``window_cycles`` beats (or the last third of the record, if longer), the
    averaged height neither drifts (least-squares change over the window) by
    more than ``tolerance * L`` (L/100, the filament radius a of the thesis) nor,
    unless the drift is dying out (the later half of the window drifting at most
    half as fast as the earlier), at a rate above ``rate_tolerance * L`` per beat (a
    swimmer still descending steadily by 4e-5 L per beat has not settled, however
    short the window), nor scatters
    (peak-to-peak) by more than twice ``tolerance * L``, and stays above
    ``contact * L`` (2a, where the thesis's hydrodynamics stop being valid: a
    swimmer that low is in contact, not accumulated).

    Parameters
    ----------
    time : ndarray, shape (T,)
    height : ndarray, shape (T,)
        Head height above the wall.
    period : float
        Beat period.
    length : float
        Filament length L.
    window_cycles, tolerance, contact, rate_tolerance : float
        See above.

    Returns
    -------
    height : float or None
        Mean averaged height over the window, in units of L; None if not settled.
    reason : str
        Why (or why not).
    """
    tk, hk = cycle_samples(time, height, period)
    if (time[-1] - time[0]) < (window_cycles + 1) * period:
        return None, f"record shorter than {window_cycles + 1:g} beats: cannot tell if settled"
    window_cycles = max(window_cycles, (time[-1] - time[0]) / period / 3.0)
    use = tk >= tk[-1] - window_cycles * period
    if use.sum() < 4:
        return None, "too few beats to tell if settled"
    t, h = tk[use], hk[use]
    tc = t - t.mean()
    drift = abs(float(tc @ (h - h.mean()) / (tc @ tc))) * (t[-1] - t[0])
    spread = float(h.max() - h.min())
    if h.min() < contact * length:
        return None, f"head within {contact:g} L of the wall: in contact, not accumulated"
    if drift > tolerance * length:
        return None, (
            f"height still drifting by {drift / length:.3f} L over the last "
            f"{window_cycles:.3g} beats"
        )
    beats = (t[-1] - t[0]) / period
    rate = drift / beats
    if rate > rate_tolerance * length:
        # a drift faster than rate_tolerance is allowed only while it dies out (an
        # approach to a settling height): the later half must drift at most half as fast
        half = len(t) // 2
        early, late = _slope(t[:half], h[:half]), _slope(t[half:], h[half:])
        if not abs(late) <= 0.5 * abs(early):
            return None, (
                f"height still drifting at {rate / length:.2e} L per beat over the last "
                f"{window_cycles:.3g} beats, not slowing down (settled means below "
                f"{rate_tolerance:g} L per beat, or a drift that dies out)"
            )
    if spread > 2 * tolerance * length:
        return None, f"height fluctuating by {spread / length:.3f} L over the last beats"
    return float(h.mean() / length), (
        f"settled: drift {drift / length:.4f} L and spread "
        f"{spread / length:.4f} L over the last "
        f"{window_cycles:.3g} beats"
    )
