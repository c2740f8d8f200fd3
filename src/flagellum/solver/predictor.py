"""The guess of a step from the same phase one beat earlier: the periodic predictor.

A driven flagellum settles onto a beat that repeats with the driving's period ``T``, and
at the default fixed step a beat is a whole number ``P = T/h`` of steps. One beat earlier
the unknowns ``X = (r₁, u, λ)`` of the step were what they are now, up to the slow change
of a beat, ``d_m = X_m − X_{m−P}``. So

    X_{n+1} ≈ X_{n+1−P} + 3 d_n − 3 d_{n−1} + d_{n−2}

(the quadratic extrapolation of that change) is exact on a periodic solution and on one
whose change over a beat is quadratic in time.

A rolling or a helical beat does not repeat in the lab frame: its shape repeats while the
whole filament turns about its axis. So the history is kept in the frame of the first
segment at each step's start (its rotation ``Q`` and centre ``r₁``): the change of ``r₁``
over the step, and every vector of ``u`` and ``λ`` as ``Qᵀ v``. In that frame a shape
that repeats while the filament turns steadily repeats too, and a beat that repeats in
the lab frame still does (its ``Q`` repeats with it). At 40 steps a beat and the default
tolerance (whose noise the history carries), 20 beats in, this guess of ``u`` is 10⁴
times closer than the quadratic extrapolation of the last three steps (``Stepper._guess``,
whose error comes from the tip's fast harmonics) on the planar beat S = 9, A = 15,
k = 4π, 2·10⁵ times on the rolling beat S = 5, A = 18, k = 2π and 130 times on the helical
beat S = 12, A = 15, k = 4π (``CHANGELOG.md``, ninth session). A complex beat
(S = 15, A = 20, k = 4π) repeats in no such frame, and no beat repeats in its transient.

So :class:`PeriodicPredictor` keeps the last ``P + 3`` solutions of a run of equal steps,
and both guesses are made at every step: the run's own solution then tells, block by
block (``r₁``, ``u``, ``λ``), which of the two was closer on the last step, and that one
(where it was at least :data:`CLOSER` times closer) is the block's next guess. A guess
only starts Broyden's iteration: where a step stops is set by the residual and the
tolerance alone, as with any guess.

The history is valid only while the states handed to the stepper continue it: a state
whose unknowns are not, bit for bit, the newest solution (another run, a perturbed copy, a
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


@numba.njit(cache=True)
def _to_frame(x: np.ndarray, frame: np.ndarray, origin: np.ndarray, out: np.ndarray) -> None:
    """``out`` = ``x`` (a position, then 3-vectors: (3 + 3m,)) in the frame ``frame`` (3, 3;
    columns its axes) at ``origin`` (3,): ``Qᵀ (x₀ − origin)``, then ``Qᵀ v`` for each vector."""
    for j in range(3):
        out[j] = (frame[0, j] * (x[0] - origin[0]) + frame[1, j] * (x[1] - origin[1])
                  + frame[2, j] * (x[2] - origin[2]))
    for b in range(3, x.shape[0], 3):
        for j in range(3):
            out[b + j] = frame[0, j] * x[b] + frame[1, j] * x[b + 1] + frame[2, j] * x[b + 2]


@numba.njit(cache=True)
def _from_frame(y: np.ndarray, frame: np.ndarray, origin: np.ndarray, out: np.ndarray) -> None:
    """The inverse of :func:`_to_frame`: ``origin + Q y₀``, then ``Q v``."""
    for j in range(3):
        out[j] = origin[j] + frame[j, 0] * y[0] + frame[j, 1] * y[1] + frame[j, 2] * y[2]
    for b in range(3, y.shape[0], 3):
        for j in range(3):
            out[b + j] = frame[j, 0] * y[b] + frame[j, 1] * y[b + 1] + frame[j, 2] * y[b + 2]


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

    The unknowns are a position followed by 3-vectors, all in the lab frame (the Kirchhoff
    rod's ``(r₁, u, λ)``); each step hands in the frame it starts from (a rotation and an
    origin, the first segment's), in which its solution is kept.

    Parameters
    ----------
    period : float or None
        The driving's period ``T`` (time); None: never a periodic guess.
    blocks : sequence of slice
        The blocks of the unknowns that choose their guess separately (for the Kirchhoff
        rod ``r₁``, ``u``, ``λ``), consecutive from 0.
    """

    def __init__(self, period: float | None, blocks: tuple[slice, ...]) -> None:
        self.period = period
        self.blocks = tuple(blocks)
        starts = [b.start for b in self.blocks]
        pairs = zip(self.blocks[:-1], starts[1:], strict=True)
        if starts[0] != 0 or any(b.stop != c for b, c in pairs):
            raise ValueError("the blocks must be consecutive slices from 0")
        self._starts = np.array(starts)
        self._rows: np.ndarray | None = None  # ring of solutions in their frames (capacity, n)
        self._newest: np.ndarray | None = None  # the newest solution in the lab frame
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

    def applies(self, step: float) -> bool:
        """Whether a step of ``step`` can have a periodic guess (``T/h`` a whole number).

        Where it cannot, the caller need not hand the step to :meth:`guess` and
        :meth:`record` at all: the guess would be the polynomial one, and a later step
        that applies finds the history broken (its start is not the newest solution) and
        starts it again.
        """
        return steps_per_period(self.period, step) is not None

    # -- the history ---------------------------------------------------------
    def _restart(self, solution: np.ndarray, step: float) -> None:
        """Start the history again at the state whose unknowns are ``solution`` (``step``:
        the step taken from it, which sets the capacity ``P + 3``)."""
        p = steps_per_period(self.period, step)
        capacity = 1 if p is None else p + 3
        if self._rows is None or self._rows.shape != (capacity, solution.size):
            self._rows = np.empty((capacity, solution.size))
        self._newest = solution.copy()
        self._head, self._count, self._step = -1, 0, 0.0
        self._errors[:] = np.inf
        self._pending = None

    def _continues(self, solution: np.ndarray, step: float) -> bool:
        """Whether a step of ``step`` from ``solution`` continues the history."""
        if self._newest is None or not (self._newest == solution).all():
            return False
        return self._count == 0 or abs(step - self._step) <= EQUAL_STEP_TOLERANCE * step

    # -- the guess -----------------------------------------------------------
    def guess(self, solution: np.ndarray, step: float, polynomial: np.ndarray,
              frame: np.ndarray, origin: np.ndarray) -> np.ndarray:
        """The guess of the step of length ``step`` from the state whose unknowns are
        ``solution``.

        Parameters
        ----------
        solution : ndarray, shape (n,)
            The unknowns of the state the step starts from.
        step : float
            The step (time).
        frame : ndarray, shape (3, 3)
            The rotation of the frame the step starts in (columns its axes; the first
            segment's ``R(q₁)``).
        origin : ndarray, shape (3,)
            Its origin (``r₁`` at the step's start).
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
        in_frame = np.empty_like(polynomial)
        _periodic_guess(self._rows, self._head, p, in_frame)
        periodic = np.empty_like(polynomial)
        _from_frame(in_frame, frame, origin, periodic)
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

    def record(self, start: np.ndarray, solution: np.ndarray, step: float,
               frame: np.ndarray, origin: np.ndarray) -> None:
        """Add the converged ``solution`` of a step of ``step`` taken from ``start``.

        Parameters
        ----------
        start : ndarray, shape (n,)
            The unknowns of the state the step started from.
        solution : ndarray, shape (n,)
            The unknowns of the new state (lab frame).
        step : float
            The step (time).
        frame, origin : ndarray, shapes (3, 3) and (3,)
            The frame the step started in (as for :meth:`guess`).
        """
        if start is not self._start and not self._continues(start, step):
            self._restart(start, step)
        self._start = None
        if self._pending is not None:
            _guess_errors(*self._pending, solution, self._starts, self._errors)
        self._pending = None
        if self._count == 0:
            self._step = float(step)
        self._head = (self._head + 1) % self._rows.shape[0]
        _to_frame(solution, frame, origin, self._rows[self._head])
        self._newest = solution.copy()
        self._count = min(self._count + 1, self._rows.shape[0])

    # -- checkpoints ---------------------------------------------------------
    def arrays(self) -> dict[str, np.ndarray] | None:
        """Everything needed to continue exactly (for checkpoints); None when empty.

        ``history`` (entries, n) in their frames, oldest first; ``newest`` (n) the newest
        solution in the lab frame; ``step`` (); ``errors`` (2, blocks); ``capacity`` ().
        """
        if self._count == 0:
            return None
        order = [(self._head - back) % self._rows.shape[0]
                 for back in range(self._count - 1, -1, -1)]
        return {"history": self._rows[order].copy(), "newest": self._newest.copy(),
                "step": np.array(self._step), "errors": self._errors.copy(),
                "capacity": np.array(self._rows.shape[0])}

    def restore(self, arrays: dict[str, np.ndarray] | None) -> None:
        """Restore what :meth:`arrays` returned (None: an empty history)."""
        self._pending = None
        self._start = None
        self._errors[:] = np.inf
        if arrays is None:
            self._rows, self._newest = None, None
            self._count, self._head, self._step = 0, -1, 0.0
            return
        history = np.asarray(arrays["history"], dtype=float)
        capacity = int(arrays["capacity"])
        if history.ndim != 2 or not 1 <= history.shape[0] <= capacity:
            raise ValueError(f"predictor history of shape {history.shape} does not fit a "
                             f"capacity of {capacity}")
        self._rows = np.empty((capacity, history.shape[1]))
        self._rows[: history.shape[0]] = history
        self._newest = np.array(arrays["newest"], dtype=float)
        self._count = history.shape[0]
        self._head = self._count - 1
        self._step = float(arrays["step"])
        self._errors[:] = np.asarray(arrays["errors"], dtype=float)
