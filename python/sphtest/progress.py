"""Progress of long work on stderr, the same for every verb.

On a terminal: one tqdm bar that redraws in place, with the count, the rate and
the time left (ETA), and what is running now after it. Otherwise (a log file, CI):
a line at every tenth of the work and at least every ``every_seconds`` while
something runs, so a log says how far a long run got without a line per step.
With ``quiet``: nothing. Messages (``write``) go above the bar without breaking it.
"""
from __future__ import annotations

import math
import sys
import threading
import time


def duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``, ``2 h 07 min``."""
    if not math.isfinite(seconds):
        return "?"
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{int(seconds // 60)} min {int(seconds % 60):02d} s"
    return f"{int(seconds // 3600)} h {int(seconds % 3600 // 60):02d} min"


class Progress:
    """Count ``total`` units of work called ``unit`` (``step``, ``case``, ``point``).

    ``update(n, **info)`` advances by ``n``; ``info`` (name=value) is shown after the
    count. ``running(key, describe)`` names work in progress (``describe()`` gives its
    text now, e.g. a case's stage and step): shown on the bar, and in a line every
    ``every_seconds`` off a terminal; ``done(key)`` removes it.
    """

    def __init__(self, total: int | None, what: str, unit: str = "step", *, quiet: bool = False, stream=None,
                 every_fraction: float = 0.1, every_seconds: float = 30.0, tty: bool | None = None):
        self.stream = stream if stream is not None else sys.stderr
        self.what, self.unit, self.quiet = what, unit, quiet
        self.every_fraction, self.every_seconds = every_fraction, every_seconds
        self.tty = (not quiet) and (self.stream.isatty() if tty is None else tty)
        self.total, self.count, self.info = None, 0, {}
        self._lock = threading.RLock()
        self._running: dict = {}
        self._bar = None
        self._ticker = None
        self._stop = threading.Event()
        self._closed = False
        self.start(total)

    # -- counting
    def start(self, total: int | None, initial: int = 0) -> None:
        """(Re)start counting towards ``total`` from ``initial`` (a restarted run).

        On a terminal the bar is drawn from the first count, so a display made before
        the total is known (``Progress(None, ...)``, then ``start``) shows one bar only.
        """
        with self._lock:
            self.total, self.count = total, initial
            self._start_time = self._last_line = time.monotonic()
            self._start_count = initial
            self._next_mark = self._mark_after(initial)
            if self._bar is not None:
                self._bar.close()
                self._bar = None

    def _draw(self) -> None:
        if self.tty and self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=self.total, initial=self.count, desc=self.what, unit=self.unit,
                             file=self.stream, dynamic_ncols=True, mininterval=0.25, smoothing=0.1, leave=True)

    def _mark_after(self, count: int) -> int | None:
        if not self.total:
            return None
        step = max(1, math.ceil(self.every_fraction * self.total))
        return (count // step + 1) * step

    def update(self, n: int = 1, **info) -> None:
        self.set(self.count + n, **info)

    def set(self, count: int, **info) -> None:
        """Set the count to ``count`` (and what is shown after it)."""
        if self.quiet:
            return
        with self._lock:
            self._draw()  # at the old count, then moved on
            moved = count - self.count
            self.count = count
            if info:
                self.info = info
            if self._bar is not None:
                if info:
                    self._bar.set_postfix_str(self._postfix(), refresh=False)
                self._bar.update(moved)
                return
            finished = self.total is not None and count >= self.total
            if (self._next_mark is not None and count >= self._next_mark) or finished:
                self._next_mark = self._mark_after(count)
                self._line()
            elif time.monotonic() - self._last_line >= self.every_seconds:
                self._line()

    # -- work in progress (suites, sweeps)
    def running(self, key: str, describe) -> None:
        """Show ``describe()`` (a callable, or a text) for ``key`` until ``done(key)``."""
        if self.quiet:
            return
        with self._lock:
            self._running[key] = describe
            if self._ticker is None:
                self._ticker = threading.Thread(target=self._tick, daemon=True)
                self._ticker.start()

    def done(self, key: str) -> None:
        with self._lock:
            self._running.pop(key, None)

    def _tick(self) -> None:
        while not self._stop.wait(0.5 if self.tty else min(1.0, self.every_seconds / 2)):
            with self._lock:
                if self._closed:
                    return
                self._draw()
                if self._bar is not None:
                    self._bar.set_postfix_str(self._postfix(), refresh=False)
                    self._bar.refresh()
                elif self._running and time.monotonic() - self._last_line >= self.every_seconds:
                    self._line()

    def _now_running(self) -> str:
        parts = []
        for key, describe in self._running.items():
            try:
                text = describe() if callable(describe) else str(describe)
            except Exception:  # noqa: BLE001 - a display must never stop the work
                text = "?"
            parts.append(f"{key}: {text}" if text else key)
        return "; ".join(parts)

    def _postfix(self) -> str:
        info = ", ".join(f"{k} {v}" for k, v in self.info.items())
        running = self._now_running()
        return " | ".join(p for p in (info, running) if p)

    def _line(self) -> None:
        now = time.monotonic()
        self._last_line = now
        elapsed = now - self._start_time
        done = self.count - self._start_count
        rate = done / elapsed if elapsed > 0 else math.nan
        text = f"{self.what}: {self.count}"
        if self.total:
            text += f"/{self.total} {self.unit}s ({100.0 * self.count / self.total:.0f} %)"
            left = (self.total - self.count) / rate if rate > 0 else math.nan
            text += f", {rate:.3g} {self.unit}s/s, ETA {duration(left)}" if done > 0 else ""
        else:
            text += f" {self.unit}s"
        text += f", {duration(elapsed)} so far"
        extra = self._postfix()
        print(text + (f"; {extra}" if extra else ""), file=self.stream, flush=True)

    # -- messages and the end
    def write(self, line: str) -> None:
        """A message above the bar (or a plain line)."""
        if self.quiet:
            return
        with self._lock:
            if self._bar is not None:
                self._bar.write(line, file=self.stream)
            else:
                print(line, file=self.stream, flush=True)

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._stop.set()
            if self._bar is not None:
                self._bar.close()
            elif not self.quiet and self.total and self.count < self.total and self.count > self._start_count:
                self._line()  # stopped early (a target met, a signal): say where

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
