"""Optional stops of a run near a wall: the swimmer has settled (steady height).

The 2a wall-contact stop lives in :mod:`flagellum.simulation` (``below_wall_limit``);
this module watches the beat-averaged centroid height for ``[time] settle_beats``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SettleMonitor", "stop_reason"]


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

    def add(self, time: float, positions: np.ndarray) -> None:
        """Record one saved frame.

        Parameters
        ----------
        time : float
            Frame time.
        positions : ndarray, shape (N, 3)
            Segment centres (length).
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


def stop_reason(status: str) -> str | None:
    """Which stop ended a run, from its ``status``.

    Parameters
    ----------
    status : str
        The run file's ``status`` attribute (or :class:`flagellum.simulation.RunResult`'s).

    Returns
    -------
    {"wall", "settled"} or None
        ``"wall"`` for the 2a wall-contact stop, ``"settled"`` for the settle stop, None
        for any other status (completed, failed, interrupted, running).
    """
    if status.startswith("stopped: settled"):
        return "settled"
    if status.startswith("stopped: segment") and "below 2a" in status:
        return "wall"
    return None
