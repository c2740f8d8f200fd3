"""The stops of a run before its end: near a wall, a segment below the limit of the wall
hydrodynamics (:func:`below_wall_limit`, always on) and the swimmer settled at a steady
height (:class:`SettleMonitor`, which watches the beat-averaged centroid height for
``[time] settle_beats``); anywhere, the beat become periodic (:class:`PeriodicMonitor`,
``[time] periodic_beats``). :func:`stop_reason` reads which one ended a run from its
status.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["PERIODIC_DECAY", "PERIODIC_FLOOR", "PERIODIC_PLANAR_MAX", "PERIODIC_QUIET_GROWTH",
           "PERIODIC_THREE_D_MIN", "PeriodicMonitor",
           "SettleMonitor", "below_wall_limit", "head_below_wall_limit", "stop_reason"]


def below_wall_limit(positions: np.ndarray, radius: float) -> tuple[int, float] | None:
    """The lowest segment and its height when it is below ``2a`` from the wall at ``z = 0``.

    Parameters
    ----------
    positions : ndarray, shape (N, 3)
        Segment centres (length).
    radius : float
        Segment radius a (length).

    Returns
    -------
    (int, float) or None
        ``(segment, height)`` of the lowest segment if its height is below ``2a``, the
        limit of validity of the wall hydrodynamics; else None.
    """
    low = int(np.argmin(positions[:, 2]))
    z = float(positions[low, 2])
    return (low, z) if z < 2.0 * radius else None


def head_below_wall_limit(positions: np.ndarray, quaternions: np.ndarray, spacing: float,
                          head, radius: float) -> float | None:
    """The gap between a head and the wall when it is below one segment radius.

    Parameters
    ----------
    positions : ndarray, shape (N, 3)
        Segment centres (length).
    quaternions : ndarray, shape (N, 4)
        Segment orientations (scalar first); the head's axes are the first segment's.
    spacing : float
        Segment length ΔL.
    head : flagellum.head.HeadGeometry
        The head.
    radius : float
        Segment radius a: the head stops the run when its surface comes within ``a`` of
        the wall, as a segment does when its centre comes within ``2a`` (its surface
        within ``a``).

    Returns
    -------
    float or None
        The gap between the head's lowest point and the wall (length) when below ``a``;
        else None.
    """
    from flagellum.head import head_pose
    from flagellum.rotations import quaternion_to_matrix

    frames = quaternion_to_matrix(np.ascontiguousarray(quaternions[:1], dtype=float))
    centre, axes = head_pose(positions[None], frames[None], spacing, head)
    extent = math.sqrt(sum((a * float(axes[0, 2, i])) ** 2
                           for i, a in enumerate(head.semi_axes)))
    gap = float(centre[0, 2]) - extent
    return gap if gap < radius else None


class SettleMonitor:
    """Beat averages of the centroid height, and whether they have become steady.

    Parameters
    ----------
    beats : int
        Complete beats over which the averages must agree, >= 2.
    tolerance : float
        Allowed ``max − min`` of those averages (length).
    period : float
        Beat period (time).
    length : float
        Filament length L (for the message).
    """

    def __init__(self, beats: int, tolerance: float, period: float, length: float) -> None:
        self.beats = int(beats)
        self.tolerance = float(tolerance)
        self.period = float(period)
        self.length = float(length)
        self._beat = -1
        self._sum = 0.0
        self._count = 0
        self._means: list[float] = []

    def add(self, time: float, positions: np.ndarray,
            quaternions: np.ndarray | None = None) -> None:  # noqa: ARG002
        """Record one saved frame.

        Parameters
        ----------
        time : float
            Frame time.
        positions : ndarray, shape (N, 3)
            Segment centres (length).
        quaternions : ndarray, shape (N, 4), optional
            Segment orientations (not used: the height is the centres'; taken so that
            every stop is fed alike).
        """
        beat = int(math.floor(time / self.period + 1e-9))
        if beat != self._beat:
            if self._count:
                self._means.append(self._sum / self._count)
            self._beat, self._sum, self._count = beat, 0.0, 0
        self._sum += float(np.mean(positions[:, 2]))
        self._count += 1

    def settled(self, time: float) -> str | None:
        """The stop message when the last ``beats`` complete beat averages are steady.

        Parameters
        ----------
        time : float
            Current time (for the message).

        Returns
        -------
        str or None
            ``"stopped: settled ..."`` or None.
        """
        if len(self._means) < self.beats:
            return None
        last = self._means[-self.beats:]
        spread = max(last) - min(last)
        if spread > self.tolerance:
            return None
        return (f"stopped: settled: the beat-averaged centroid height stayed within "
                f"{spread / self.length:.3g} L (tolerance {self.tolerance / self.length:.3g} L) "
                f"over the last {self.beats} beats, at {last[-1] / self.length:.4g} L, "
                f"t = {time:.6g}")


#: Least decay rate of the out-of-plane extent (per beat, of ``ln σ3``) for a planar beat
#: to count as stable, the extent falling at every one of the beats: the rates of the
#: thesis's map are −0.002 to −0.5 where planar beats are stable (slowest at large S), and
#: a fall of 5 % over 10 beats, at every beat, is far above the solver's noise there
PERIODIC_DECAY = 0.005
#: Largest out-of-plane extent σ3/L of a planar beat the planar stop accepts (inside the
#: linear window of :mod:`flagellum.analysis.growth`, 1e-3)
PERIODIC_PLANAR_MAX = 1e-4
#: The solver's noise in σ3/L (the lower end of the linear window of
#: :mod:`flagellum.analysis.growth`): a planar beat whose extent stayed below it over the
#: last beats without growing (:data:`PERIODIC_QUIET_GROWTH`) is stable
PERIODIC_FLOOR = 2e-8
#: Largest growth rate (per beat, of ``ln σ3``, fitted over the last beats) of an extent
#: in the noise for the planar beat to count as stable: a mode growing at 0.1 a beat from
#: the noise would be non-planar within the thesis's 150 beats, and a fit over 10 beats of
#: the noise (about ±50 % a beat) scatters by about 0.03
PERIODIC_QUIET_GROWTH = 0.02
#: Least out-of-plane extent σ3/L of a three-dimensional beat the periodic stop accepts:
#: above the linear window (1e-3), so that a small perturbation growing slowly on a planar
#: beat (which repeats itself to its growth per beat) is never taken for a settled beat
PERIODIC_THREE_D_MIN = 1e-3


class PeriodicMonitor:
    """Whether the beat has become periodic, so that the rest of the run would repeat it.

    Fed every saved frame (``per_beat`` frames a beat, at the beat's phases), it compares
    the shape of the rod in its first segment's frame (``R₁ᵀ (x − x₁)``, which a rigid
    motion of the whole rod, swimming or rolling, does not change) with the shape at the
    same phase one beat earlier. At the end of each beat ``j`` it has ``D_j``, the largest
    difference over the beat's frames and segments (length), and ``E_j``, the median
    out-of-plane extent ``σ3 / L`` over the beat (as
    :func:`flagellum.analysis.growth.extent_per_beat`). The run is periodic when, over the
    last two beats ``D_j ≤ tolerance`` and, over the last ``beats`` beats, either

    * **planar**: ``E_j`` fell at every beat, by at least :data:`PERIODIC_DECAY` a beat on
      average, and is below :data:`PERIODIC_PLANAR_MAX` but still above the solver's noise
      (:data:`PERIODIC_FLOOR`: the fall is measured, not noise); or it stayed below that
      noise without growing faster than :data:`PERIODIC_QUIET_GROWTH` (the seeded tilt is
      gone within the first beat at low S): a planar beat whose out-of-plane perturbation
      decays (a stable planar beat, linearly: it cannot grow back), or
    * **three-dimensional**: ``E_j ≥`` :data:`PERIODIC_THREE_D_MIN` and ``D_j ≤ tolerance``
      at every one of them: a settled non-planar beat (helical; rolling where the rod rolls
      as a whole).

    A planar beat whose perturbation grows (above the noise or within it), a beat that
    repeats every two or more beats, and any beat still changing by more than the
    tolerance from one beat to the next, run to the end. Measured on the thesis's map
    (N = 50, 40 steps and 20 frames a beat, tolerance 1e-5 L, ``beats = 10``): the stable
    planar beat S = 9, A = 15, k = 4π stops after 20 beats (its extent falls at 0.2 a beat;
    the in-plane shape converges by a factor 0.73 a beat), the rolling beat S = 5, A = 18,
    k = 2π after 19, the helical beat S = 12, A = 15, k = 4π (whose shape converges by only
    0.95 a beat) after 125.

    Parameters
    ----------
    beats : int
        Complete beats over which the conditions must hold, >= 2.
    tolerance : float
        Allowed shape difference from one beat to the next (length).
    period : float
        Beat period (time).
    per_beat : int
        Saved frames a beat (``[output] per_beat``).
    length : float
        Filament length L.
    """

    def __init__(self, beats: int, tolerance: float, period: float, per_beat: int,
                 length: float) -> None:
        self.beats = int(beats)
        self.tolerance = float(tolerance)
        self.period = float(period)
        self.per_beat = int(per_beat)
        self.length = float(length)
        self._previous: np.ndarray | None = None  # shapes of the last complete beat
        self._current: np.ndarray | None = None
        self._filled: np.ndarray | None = None
        self._beat: int | None = None
        self._ended = -1  # the last beat whose end was seen
        self._difference = 0.0
        self._extents: list[float] = []
        self.differences: list[float] = []  # D_j, length
        self.extents: list[float] = []  # E_j, dimensionless
        self.kind: str | None = None  # "planar" or "three-dimensional" once periodic

    def add(self, time: float, positions: np.ndarray, quaternions: np.ndarray) -> None:
        """Record one saved frame.

        Parameters
        ----------
        time : float
            Frame time.
        positions : ndarray, shape (N, 3)
            Segment centres (length).
        quaternions : ndarray, shape (N, 4)
            Segment orientations (scalar first).
        """
        from flagellum.rotations import quaternion_to_matrix

        phase = time / self.period
        beat = int(math.floor(phase + 1e-9))
        slot = int(round((phase - beat) * self.per_beat))
        if slot == 0:  # the frame that ends beat ``beat - 1`` (its phase 1 is the next's 0)
            beat, slot = beat - 1, self.per_beat
        if beat < 0:  # the initial frame: no beat yet
            return
        frame = quaternion_to_matrix(np.ascontiguousarray(quaternions[:1], dtype=float))[0]
        shape = (np.asarray(positions, dtype=float) - positions[0]) @ frame
        if beat != self._beat:
            self._start_beat(beat, shape.shape)
        index = min(max(slot, 1), self.per_beat) - 1
        self._current[index] = shape
        self._filled[index] = True
        if self._previous is not None:
            self._difference = max(self._difference,
                                   float(np.max(np.abs(shape - self._previous[index]))))
        self._extents.append(_out_of_plane_extent(positions) / self.length)
        if slot == self.per_beat:
            self._end_beat()

    def _start_beat(self, beat: int, shape: tuple[int, ...]) -> None:
        if beat != self._ended + 1:  # a beat left incomplete: compare afresh from here
            self._previous = None
            self.differences.clear()
            self.extents.clear()
        self._beat, self._difference, self._extents = beat, 0.0, []
        self._current = np.empty((self.per_beat, *shape))
        self._filled = np.zeros(self.per_beat, dtype=bool)

    def _end_beat(self) -> None:
        if not self._filled.all():  # frames missing (not at the beat's phases)
            self._previous = None
            self.differences.clear()
            self.extents.clear()
        else:
            if self._previous is not None:
                self.differences.append(self._difference)
                self.extents.append(float(np.median(self._extents)))
            self._previous = self._current
        self._ended, self._beat = self._beat, None

    def periodic(self, time: float) -> str | None:
        """The stop message when the beat has become periodic (see the class).

        Parameters
        ----------
        time : float
            Current time (for the message).

        Returns
        -------
        str or None
            ``"stopped: periodic ..."`` or None.
        """
        m = self.beats
        if len(self.differences) < m + 1:
            return None
        d, e = self.differences[-m:], self.extents[-(m + 1):]
        if max(d[-2:]) > self.tolerance:
            return None
        if all(b < a for a, b in zip(e[:-1], e[1:], strict=True)) and \
                PERIODIC_FLOOR <= e[-1] < PERIODIC_PLANAR_MAX and \
                (math.log(e[0]) - math.log(e[-1])) / m >= PERIODIC_DECAY:
            self.kind = "planar"
            detail = (f"planar: the out-of-plane extent fell at every one of the last {m} "
                      f"beats, at {(math.log(e[0]) - math.log(e[-1])) / m:.3g} a beat, to "
                      f"{e[-1]:.3g} L")
        elif max(e) < PERIODIC_FLOOR and _log_slope(e) <= PERIODIC_QUIET_GROWTH:
            self.kind = "planar"
            detail = (f"planar: the out-of-plane extent stayed in the solver's noise (below "
                      f"{PERIODIC_FLOOR:.3g} L over the last {m} beats, growing at "
                      f"{_log_slope(e):.3g} a beat)")
        elif min(e[1:]) >= PERIODIC_THREE_D_MIN and max(d) <= self.tolerance:
            self.kind = "three-dimensional"
            detail = (f"three-dimensional: out-of-plane extent {e[-1]:.3g} L, within the "
                      f"tolerance over the last {m} beats")
        else:
            return None
        within = max(d[-2:]) / self.length
        return (f"stopped: periodic: the shape repeated itself within {within:.3g}"
                f" L (tolerance {self.tolerance / self.length:.3g} L) over the last two beats, "
                f"{detail}, t = {time:.6g}")


def _out_of_plane_extent(positions: np.ndarray) -> float:
    """σ3: the smallest RMS extent of the centred points about their best-fit plane (the
    number :func:`flagellum.analysis.geometry.principal_extents` gives, which the simulator
    does not import)."""
    x = np.asarray(positions, dtype=float)
    return float(np.linalg.svd(x - x.mean(axis=0), compute_uv=False)[-1] / math.sqrt(len(x)))


def _log_slope(extents: list[float]) -> float:
    """Least-squares slope of ``ln E`` against the beat number (per beat)."""
    y = np.log(np.maximum(np.asarray(extents, dtype=float), 1e-300))
    x = np.arange(y.size, dtype=float)
    return float(np.polyfit(x, y, 1)[0])


def stop_reason(status: str) -> str | None:
    """Which stop ended a run, from its ``status``.

    Parameters
    ----------
    status : str
        The run file's ``status`` attribute (or :class:`flagellum.simulation.RunResult`'s).

    Returns
    -------
    {"wall", "settled", "periodic"} or None
        ``"wall"`` for the 2a wall-contact stop (or the head's contact), ``"settled"`` for
        the settle stop, ``"periodic"`` for the periodic stop, None for any other status
        (completed, failed, interrupted, running).
    """
    if status.startswith("stopped: settled"):
        return "settled"
    if status.startswith("stopped: periodic"):
        return "periodic"
    if status.startswith("stopped: segment") and "below 2a" in status:
        return "wall"
    if status.startswith("stopped: the head came within") and "(contact)" in status:
        return "wall"
    return None
