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

import numba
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



@numba.njit(cache=True)
def _periodic_guess(rows: np.ndarray, head: int, p: int, out: np.ndarray) -> None:
    """``out = X_{n+1-P} + 3 (d_n - d_{n-1}) + d_{n-2}`` with ``d_m = X_m - X_{m-P}``, from
    the ring ``rows`` (capacity, n) whose newest entry ``X_n`` is row ``head``."""
    capacity = rows.shape[0]
    a = (head - p + 1) % capacity
    b0, b1, b2 = head, (head - 1) % capacity, (head - 2) % capacity
    c0, c1, c2 = (head - p) % capacity, (head - p - 1) % capacity, (head - p - 2) % capacity
    for i in range(rows.shape[1]):
        out[i] = rows[a, i] + (3.0 * ((rows[b0, i] - rows[c0, i]) - (rows[b1, i] - rows[c1, i]))
                               + (rows[b2, i] - rows[c2, i]))


@numba.njit(cache=True)
def _guess_errors(periodic: np.ndarray, polynomial: np.ndarray, solution: np.ndarray,
                  starts: np.ndarray, errors: np.ndarray) -> None:
    """``errors[0, k]``, ``errors[1, k]``: ``max |guess − solution|`` over block ``k`` (from
    ``starts[k]`` to the next start) of the periodic and the polynomial guess."""
    blocks = starts.shape[0]
    for k in range(blocks):
        stop = solution.shape[0] if k == blocks - 1 else starts[k + 1]
        e0 = 0.0
        e1 = 0.0
        for i in range(starts[k], stop):
            d0 = abs(periodic[i] - solution[i])
            d1 = abs(polynomial[i] - solution[i])
            if not d0 <= e0:  # NaN counts as the largest
                e0 = d0
            if not d1 <= e1:
                e1 = d1
        errors[0, k] = e0
        errors[1, k] = e1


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
        starts = [b.start for b in self.blocks]
        pairs = zip(self.blocks[:-1], starts[1:], strict=True)
        if starts[0] != 0 or any(b.stop != c for b, c in pairs):
            raise ValueError("the blocks must be consecutive slices from 0")
        self._starts = np.array(starts)
        self._rows: np.ndarray | None = None  # ring of solutions (capacity, size)
        self._count = 0  # entries held (at most the capacity)
        self._head = -1  # row of the newest entry
        self._step = 0.0  # the common step of the entries (0: fewer than two entries)
        # max |guess − solution| of each block on the last step: (periodic, polynomial)
        self._errors = np.full((2, len(self.blocks)), np.inf)
        self._pending: tuple[np.ndarray, np.ndarray] | None = None
        self._start: np.ndarray | None = None  # the start checked by the last guess()
        #: whether the last guess was the periodic one in every block, each at least
        #: :data:`MUCH_CLOSER` times closer on the step before (the stepper then refreshes
        #: its Jacobian sooner: ``Stepper.refresh_after_periodic``)
        self.periodic = False

    # -- the history ---------------------------------------------------------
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
        if self._count == 0 or not (self._rows[self._head] == solution).all():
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
            (the same array, not modified) where the periodic guess is not available or
            was not the closer one in any block.

        Returns
        -------
        ndarray, shape (n,)
            The guess, block by block the periodic or the polynomial one.
        """
        self.periodic = False
        self._pending = None
        if not self._continues(solution, step):
            self._restart(solution, step)
        self._start = solution  # record() of this step skips the check
        p = steps_per_period(self.period, step)
        capacity = self._rows.shape[0]
        if p is None or self._count < p + 3 or capacity != p + 3:
            return polynomial
        periodic = np.empty_like(polynomial)
        _periodic_guess(self._rows, self._head, p, periodic)
        self._pending = (periodic, polynomial)
        mine, other = self._errors.tolist()
        self.periodic = all(MUCH_CLOSER * e < f for e, f in zip(mine, other, strict=True))
        chosen = [CLOSER * e < f for e, f in zip(mine, other, strict=True)]
        if not any(chosen):
            return polynomial
        out = polynomial.copy()
        for block, take in zip(self.blocks, chosen, strict=True):
            if take:
                out[block] = periodic[block]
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
        if start is not self._start and not self._continues(start, step):
            self._restart(start, step)
        self._start = None
        if self._pending is not None:
            _guess_errors(*self._pending, solution, self._starts, self._errors)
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
        self._start = None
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
