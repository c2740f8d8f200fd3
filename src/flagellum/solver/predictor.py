"""The guess of a step from the same phase one beat earlier: the periodic predictor.

A driven flagellum settles onto a beat that repeats with the driving's period ``T``
(planar beats exactly; near a wall, or while a slow instability grows, nearly), and at
the default fixed step a beat is a whole number ``P = T/h`` of steps. One beat earlier the
unknowns ``X = (r₁, u, λ)`` of the step were what they are now, up to the slow change of
a beat, ``d_m = X_m − X_{m−P}``. So

    X_{n+1} ≈ X_{n+1−P} + 3 d_n − 3 d_{n−1} + d_{n−2}

(the quadratic extrapolation of that change) is exact on a periodic solution, on one that
drifts at a steady speed (``r₁`` of a swimmer) and on one whose change over a beat is
quadratic in time. On the settled planar beats at 40 steps a beat it is 10³–10⁵ times
closer to the converged step than the quadratic extrapolation of the last three steps
(``Stepper._guess``), whose error is set by the beat's harmonics at the tip
(``benchmarks/README.md``, ninth session). Where the beat does not repeat (its transient,
a rolling or a complex beat) it can be worse.

So :class:`PeriodicPredictor` keeps the last ``P + 3`` solutions of a run of equal steps,
and both guesses are made at every step: the run's own solution then tells, block by
block (``r₁``, ``u``, ``λ``), which of the two was closer on the last step, and that one
is the block's next guess. A guess only starts Broyden's iteration: where a step stops is
set by the residual and the tolerance alone, as with any guess.

The history is valid only while the states handed to the stepper continue it: a state
whose unknowns are not, bit for bit, the newest entry (another run, a perturbed copy, a
resumed run without the history) or a step of another length (a halving, the BDF3's
first parts) starts it again.
"""

from __future__ import annotations

import numpy as np

#: Relative tolerance within which two steps count as equal, and ``T/h`` as a whole number.
EQUAL_STEP_TOLERANCE = 1e-9

#: Fewest steps a beat for which the periodic guess is tried.
MIN_STEPS_PER_PERIOD = 4

#: How many times closer than the polynomial guess the periodic one must have been, in
#: every block, for :attr:`PeriodicPredictor.periodic` (settled planar beats: 10³-10⁵;
#: the helical and rolling beats of the convergence study: 0.7-2.3).
MUCH_CLOSER = 10.0

#: How many times closer the periodic guess of a block must have been on the last step to
#: be that block's next guess.
CLOSER = 2.0


def steps_per_period(period: float | None, step: float) -> int | None:
    """``P = T/h`` when it is a whole number of at least :data:`MIN_STEPS_PER_PERIOD`.

    Parameters
    ----------
    period : float or None
        The driving's period ``T`` (time); None when undriven.
    step : float
        The step ``h`` (time).

    Returns
    -------
    int or None
        ``P``, or None when ``T/h`` is not a whole number (to
        :data:`EQUAL_STEP_TOLERANCE`) or is too small.
    """
    if period is None or not (period > 0.0 and step > 0.0):
        return None
    p = round(period / step)
    if p < MIN_STEPS_PER_PERIOD or abs(p * step - period) > EQUAL_STEP_TOLERANCE * period:
        return None
    return int(p)


class PeriodicPredictor:
    """History of a run's step solutions, and the periodic guess made from it.

    Parameters
    ----------
    period : float or None
        The driving's period ``T`` (time); None: never a periodic guess.
    blocks : sequence of slice
        The blocks of the unknowns that choose their guess separately (for the Kirchhoff
        rod ``r₁``, ``u``, ``λ``).
    """

    def __init__(self, period: float | None, blocks: tuple[slice, ...]) -> None:
        self.period = period
        self.blocks = tuple(blocks)
        self._rows: np.ndarray | None = None  # ring of solutions (capacity, size)
        self._count = 0  # entries held (at most the capacity)
        self._head = -1  # row of the newest entry
        self._step = 0.0  # the common step of the entries (0: fewer than two entries)
        # max |guess − solution| of each block on the last step: (periodic, polynomial)
        self._errors = np.full((2, len(self.blocks)), np.inf)
        self._pending: tuple[np.ndarray, np.ndarray] | None = None
        #: whether the last guess was the periodic one in every block, each at least
        #: :data:`MUCH_CLOSER` times closer on the step before (the stepper then refreshes
        #: its Jacobian sooner: ``Stepper.refresh_after_periodic``)
        self.periodic = False

    # -- the history ---------------------------------------------------------
    def _newest(self) -> np.ndarray | None:
        return None if self._count == 0 else self._rows[self._head]

    def _entry(self, back: int) -> np.ndarray:
        """The entry ``back`` steps before the newest (0: the newest)."""
        return self._rows[(self._head - back) % self._rows.shape[0]]

    def _restart(self, solution: np.ndarray, step: float) -> None:
        """Start the history again from ``solution`` alone (``step``: the step it is
        taken with, which sets the capacity ``P + 3``)."""
        p = steps_per_period(self.period, step)
        capacity = 1 if p is None else p + 3
        if self._rows is None or self._rows.shape != (capacity, solution.size):
            self._rows = np.empty((capacity, solution.size))
        self._rows[0] = solution
        self._head, self._count, self._step = 0, 1, 0.0
        self._errors[:] = np.inf
        self._pending = None

    def _continues(self, solution: np.ndarray, step: float) -> bool:
        """Whether a step of ``step`` from ``solution`` continues the history."""
        newest = self._newest()
        if newest is None or not np.array_equal(newest, solution):
            return False
        return self._count == 1 or abs(step - self._step) <= EQUAL_STEP_TOLERANCE * step

    # -- the guess -----------------------------------------------------------
    def guess(self, solution: np.ndarray, step: float, polynomial: np.ndarray) -> np.ndarray:
        """The guess of the step of length ``step`` from the state whose unknowns are
        ``solution``.

        Parameters
        ----------
        solution : ndarray, shape (n,)
            The unknowns of the state the step starts from.
        step : float
            The step (time).
        polynomial : ndarray, shape (n,)
            The extrapolation of the last steps (``Stepper._guess``); returned as it is
            where the periodic guess is not available or was not the closer one.

        Returns
        -------
        ndarray, shape (n,)
            The guess, block by block the periodic or the polynomial one.
        """
        if not self._continues(solution, step):
            self._restart(solution, step)
        p = steps_per_period(self.period, step)
        self.periodic = False
        if p is None or self._count < p + 3 or self._rows.shape[0] != p + 3:
            self._pending = None
            return polynomial
        change = 3.0 * (self._entry(0) - self._entry(p)) \
            - 3.0 * (self._entry(1) - self._entry(p + 1)) \
            + (self._entry(2) - self._entry(p + 2))
        periodic = self._entry(p - 1) + change
        self._pending = (periodic, polynomial.copy())
        out = polynomial.copy()
        for k, block in enumerate(self.blocks):
            if CLOSER * self._errors[0, k] < self._errors[1, k]:
                out[block] = periodic[block]
        self.periodic = bool(np.all(MUCH_CLOSER * self._errors[0] < self._errors[1]))
        return out

    def record(self, start: np.ndarray, solution: np.ndarray, step: float) -> None:
        """Add the converged ``solution`` of a step of ``step`` taken from ``start``.

        Parameters
        ----------
        start : ndarray, shape (n,)
            The unknowns of the state the step started from.
        solution : ndarray, shape (n,)
            The unknowns of the new state.
        step : float
            The step (time).
        """
        if not self._continues(start, step):
            self._restart(start, step)
        if self._pending is not None:
            for k, block in enumerate(self.blocks):
                for j in range(2):
                    self._errors[j, k] = np.max(np.abs(self._pending[j][block]
                                                       - solution[block]))
        self._pending = None
        if self._count == 1:
            self._step = float(step)
        self._head = (self._head + 1) % self._rows.shape[0]
        self._rows[self._head] = solution
        self._count = min(self._count + 1, self._rows.shape[0])

    # -- checkpoints ---------------------------------------------------------
    def arrays(self) -> dict[str, np.ndarray] | None:
        """Everything needed to continue exactly (for checkpoints); None when empty.

        ``history`` (entries, n) oldest first, ``step`` (), ``errors`` (2, blocks).
        """
        if self._count == 0:
            return None
        order = [(self._head - back) % self._rows.shape[0]
                 for back in range(self._count - 1, -1, -1)]
        return {"history": self._rows[order].copy(), "step": np.array(self._step),
                "errors": self._errors.copy(), "capacity": np.array(self._rows.shape[0])}

    def restore(self, arrays: dict[str, np.ndarray] | None) -> None:
        """Restore what :meth:`arrays` returned (None: an empty history)."""
        self._pending = None
        self._errors[:] = np.inf
        if arrays is None:
            self._rows, self._count, self._head, self._step = None, 0, -1, 0.0
            return
        history = np.asarray(arrays["history"], dtype=float)
        capacity = int(arrays["capacity"])
        if history.ndim != 2 or not 1 <= history.shape[0] <= capacity:
            raise ValueError(f"predictor history of shape {history.shape} does not fit a "
                             f"capacity of {capacity}")
        self._rows = np.empty((capacity, history.shape[1]))
        self._rows[: history.shape[0]] = history
        self._count = history.shape[0]
        self._head = self._count - 1
        self._step = float(arrays["step"])
        self._errors[:] = np.asarray(arrays["errors"], dtype=float)
