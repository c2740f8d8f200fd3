"""One progress display for a whole sweep: done, failed, running, pending, time left."""

from __future__ import annotations

import sys
import threading
import time
from typing import Any, TextIO


def _clock(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"


class SweepProgress:
    """The state of a sweep in progress and its one-line summary.

    Parameters
    ----------
    total : int
        Points of the sweep.
    done, failed : int
        Points already finished before this invocation.
    stream : file, optional
        Where to write (stderr by default); a live line on a terminal, else one line
        per finished run.
    quiet : bool
        Write nothing.
    """

    def __init__(self, total: int, done: int, failed: int, stream: TextIO | None = None,
                 quiet: bool = False) -> None:
        self.total = total
        self.done = done
        self.failed = failed
        self.running: set[str] = set()
        self.finished_here = 0
        self.started_at = time.monotonic()
        self.stream = stream or sys.stderr
        self.quiet = quiet
        self._live: Any = None
        self._lock = threading.Lock()

    # -- state ---------------------------------------------------------------
    @property
    def n_running(self) -> int:
        """Runs in progress."""
        return len(self.running)

    @property
    def pending(self) -> int:
        """Points neither finished nor running."""
        return self.total - self.done - self.failed - self.n_running

    def eta(self) -> float | None:
        """Seconds left at this invocation's pace so far; None before a run finished."""
        if self.finished_here == 0:
            return None
        left = self.total - self.done - self.failed
        return left * (time.monotonic() - self.started_at) / self.finished_here

    def line(self) -> str:
        """``sweep: 12/418 done, 1 failed, 2 running, 403 pending; 3m10s elapsed, ~1h05m left``."""
        elapsed = time.monotonic() - self.started_at
        return (f"sweep: {self.done}/{self.total} done, {self.failed} failed, "
                f"{self.n_running} running, {self.pending} pending; {_clock(elapsed)} "
                f"elapsed, ~{_clock(self.eta())} left")

    # -- events --------------------------------------------------------------
    def started(self, key: str) -> None:
        """A run was handed to a worker."""
        with self._lock:
            self.running.add(key)
        self._refresh()

    def running_now(self, keys: set[str]) -> None:
        """The runs in progress now are ``keys`` (what a Dask scheduler reports)."""
        with self._lock:
            self.running = set(keys)
        self._refresh()

    def finished(self, key: str, record: dict, label: str) -> None:
        """A run ended with ``record``; ``label`` says which point it was."""
        with self._lock:
            self.running.discard(key)
            self.finished_here += 1
            if record["status"] == "done":
                self.done += 1
            else:
                self.failed += 1
        if self.quiet:
            return
        what = (record.get("summary", {}).get("beat_type") if record["status"] == "done"
                else f"failed: {record.get('reason')}")
        if record["status"] == "done" and "stability" in record:  # a [stability] sweep
            what = f"leading multiplier {record['stability']['leading_multiplier']:.4g}"
        secs = record.get("seconds")
        msg = f"{label}: {what}" + (f" ({secs:.1f} s)" if secs is not None else "")
        if self._live is not None:
            self._live.console.print(msg, highlight=False, markup=False)
        else:
            print(f"{msg}\n  {self.line()}", file=self.stream, flush=True)
        self._refresh()

    # -- display -------------------------------------------------------------
    def __enter__(self) -> SweepProgress:
        if not self.quiet and self.stream.isatty():
            from rich.console import Console
            from rich.live import Live
            from rich.text import Text

            class _Line:
                def __rich__(inner) -> Text:  # noqa: N805 - rendered by rich each refresh
                    return Text(self.line())

            self._live = Live(_Line(), console=Console(file=self.stream),
                              refresh_per_second=2, transient=False)
            self._live.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._live is not None:
            self._live.__exit__(*exc)
            self._live = None

    def _refresh(self) -> None:
        if self._live is not None:
            self._live.refresh()
