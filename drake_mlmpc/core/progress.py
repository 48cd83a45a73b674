"""Progress: one helper for every long loop of the project (a simulation, a campaign,
D_meta's generation, the metric synthesis, DAIML training).

On a terminal it is a tqdm bar on stderr. Elsewhere (a log file, a pipe, CI) it is plain
lines without carriage returns, ``label: done/total unit (percent), elapsed, time left``:
the first when the work starts, then at most one every :data:`LINE_INTERVAL` seconds, and
the last when it ends. ``enabled=False`` silences it anyway, and :func:`set_quiet` silences
every one (the command line's ``--quiet``).
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Optional


_QUIET = False

#: Off a terminal, the least time [s] between two progress lines (the first and the last
#: are always written).
LINE_INTERVAL = 30.0


def set_quiet(quiet: bool = True) -> None:
    """Silences (or restores) every progress bar and line of the process."""
    global _QUIET
    _QUIET = bool(quiet)


def _is_terminal(stream) -> bool:
    """tqdm's test: a stream without ``isatty`` counts as a terminal."""
    return not hasattr(stream, "isatty") or bool(stream.isatty())


def clock_time(seconds: float) -> str:
    """``m:ss``, or ``h:mm:ss`` from an hour on."""
    seconds = max(int(round(seconds)), 0)
    hours, rest = divmod(seconds, 3600)
    minutes, seconds = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{seconds:02d}" if hours else f"{minutes}:{seconds:02d}"


class _Lines:
    """The plain progress lines of one :class:`Progress` on a stream that is no terminal."""

    def __init__(self, stream, total: float, label: str, unit: str, fractional: bool,
                 interval: float, clock: Callable[[], float]):
        self._stream, self._total, self._label, self._unit = stream, total, label, unit
        self._fractional, self._interval, self._clock = fractional, interval, clock
        self._start = clock()
        self._last_time: Optional[float] = None
        self._last_state = None

    def line(self, done: float, info: dict, now: float) -> str:
        elapsed = now - self._start
        count = f"{done:.1f}" if self._fractional else f"{done:g}"
        text = f"{self._label}: {count}/{self._total:g} {self._unit}"
        if self._total > 0:
            text += f" ({100.0 * min(done / self._total, 1.0):.0f}%)"
        left = (clock_time(elapsed * max(self._total - done, 0.0) / done)
                if done > 0 and self._total > 0 else "?")
        text += f", {clock_time(elapsed)} elapsed, {left} left"
        return text + "".join(f", {k}={v}" for k, v in info.items())

    def show(self, done: float, info: dict, last: bool = False) -> None:
        """Writes the line of ``done`` if it is the first, if ``last`` brings news, or if
        :data:`LINE_INTERVAL` has passed since the one before."""
        now = self._clock()
        state = (done, tuple(info.items()))
        if self._last_time is not None:
            if last and state == self._last_state:
                return
            if not last and now - self._last_time < self._interval:
                return
        self._stream.write(self.line(done, info, now) + "\n")
        if hasattr(self._stream, "flush"):
            self._stream.flush()
        self._last_time, self._last_state = now, state


class Progress:
    """Progress over ``total`` units of work, labelled ``label``: a bar on a terminal,
    plain lines elsewhere (the module's docstring).

    ``update(n, **info)`` adds ``n`` done units and shows ``info`` after the count;
    ``set(done, **info)`` sets the done count (e.g. simulated seconds); ``close()`` (or the
    end of a ``with`` block) finishes it. ``clock`` (seconds, monotonic) times the lines.
    """

    def __init__(self, total: float, label: str, unit: str = "it", enabled: bool = True,
                 fractional: bool = False, clock: Callable[[], float] = time.monotonic):
        from tqdm import tqdm
        on = enabled and not _QUIET
        terminal = _is_terminal(sys.stderr)
        self._fractional = fractional
        self._done = 0.0
        self._info: dict = {}
        self._closed = False
        self._bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr, leave=True,
                         dynamic_ncols=True, disable=not (on and terminal),
                         bar_format=("{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:g} "
                                     "{unit} [{elapsed}<{remaining}{postfix}]")
                         if fractional else None)
        self._lines = None
        if on and not terminal and total > 0:
            self._lines = _Lines(sys.stderr, total, label, unit, fractional, LINE_INTERVAL,
                                 clock)
            self._lines.show(0.0, {})

    @property
    def shown(self) -> bool:
        """Whether progress is shown: a bar on a terminal, plain lines elsewhere (not when
        disabled or quiet)."""
        return not self._bar.disable or self._lines is not None

    def update(self, n: float = 1, **info) -> None:
        self._done += n
        if info:
            self._info = dict(info)
            self._bar.set_postfix(info, refresh=False)
        self._bar.update(n)
        if self._lines is not None:
            self._lines.show(self._done, self._info)

    def set(self, done: float, **info) -> None:
        """Sets the count of done units to ``done`` (never backwards)."""
        step = done - self._done
        if step > 0 or info:
            self.update(max(step, 0.0), **info)

    def write(self, line: str) -> None:
        """Prints ``line`` on stderr above the bar (or plainly when the bar is hidden)."""
        self._bar.write(line, file=sys.stderr)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._bar.close()
        if self._lines is not None:
            self._lines.show(self._done, self._info, last=True)

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
