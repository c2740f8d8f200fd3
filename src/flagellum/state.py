"""The state of a rod between steps: what the next implicit step depends on.

A neutral module: the solver advances a :class:`RodState`, the trajectory store
saves and restores it, and the stability analysis starts from one, so none of
them has to import another to share it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RodState:
    """Everything the next step depends on.

    Attributes
    ----------
    time : float
        Current time.
    step : int
        Number of (full, scheduled) steps taken so far.
    positions : ndarray, shape (N, 3)
        Segment centres now.
    quaternions : ndarray, shape (N, 4)
        Orientations now (scalar first).
    previous_positions : ndarray, shape (N, 3)
        Centres one (sub-)step earlier (equal to ``positions`` before the first step).
    earlier_positions : ndarray, shape (N, 3)
        Centres two (sub-)steps earlier (for the adaptive controller's predictor).
    increments : ndarray, shape (N, 3)
        Lie-algebra increments ``u`` of the last (sub-)step (zero before the first).
    previous_increments : ndarray, shape (N, 3)
        Increments of the (sub-)step before that.
    constraint_forces : ndarray, shape (N - 1, 3)
        Joint forces ``λ`` of the last (sub-)step.
    previous_constraint_forces : ndarray, shape (N - 1, 3)
        Joint forces of the (sub-)step before that.
    last_dt : float
        Size of the last (sub-)step; 0 before the first (the next is then backward Euler).
    previous_dt : float
        Size of the (sub-)step before that; 0 if none.
    earlier_increments : ndarray, shape (N, 3), optional
        Increments of the (sub-)step before the previous one (None: not known; the next
        step's predictor is then linear).
    earlier_constraint_forces : ndarray, shape (N - 1, 3), optional
        Joint forces of the (sub-)step before the previous one (None: not known).
    earlier_dt : float
        Size of the (sub-)step before the previous one; 0 if none.
    """

    time: float
    step: int
    positions: np.ndarray
    quaternions: np.ndarray
    previous_positions: np.ndarray
    earlier_positions: np.ndarray
    increments: np.ndarray
    previous_increments: np.ndarray
    constraint_forces: np.ndarray
    previous_constraint_forces: np.ndarray
    last_dt: float = 0.0
    previous_dt: float = 0.0
    earlier_increments: np.ndarray | None = None
    earlier_constraint_forces: np.ndarray | None = None
    earlier_dt: float = 0.0

    ARRAYS = (
        "positions",
        "quaternions",
        "previous_positions",
        "earlier_positions",
        "increments",
        "previous_increments",
        "constraint_forces",
        "previous_constraint_forces",
    )
    #: arrays that may be None (a state from before they existed, or with too short a past)
    OPTIONAL_ARRAYS = ("earlier_increments", "earlier_constraint_forces")

    @classmethod
    def at_rest(cls, positions: np.ndarray, quaternions: np.ndarray) -> RodState:
        """Initial state with no history, at ``t = 0``."""
        n = positions.shape[0]
        return cls(
            time=0.0,
            step=0,
            positions=np.array(positions, dtype=float),
            quaternions=np.array(quaternions, dtype=float),
            previous_positions=np.array(positions, dtype=float),
            earlier_positions=np.array(positions, dtype=float),
            increments=np.zeros((n, 3)),
            previous_increments=np.zeros((n, 3)),
            constraint_forces=np.zeros((n - 1, 3)),
            previous_constraint_forces=np.zeros((n - 1, 3)),
        )
