"""Progress bars: one helper, on tqdm, for every long loop of the project (a simulation, a
campaign, D_meta's generation, the metric synthesis, DAIML training).

A bar is drawn on stderr only when stderr is a terminal (tqdm's ``disable=None``), so
logs, pipes and CI stay free of carriage returns; ``enabled=False`` silences it anyway, and
:func:`set_quiet` silences every bar (the command line's ``--quiet``).
"""

from __future__ import annotations

import sys


_QUIET = False


def set_quiet(quiet: bool = True) -> None:
    """Silences (or restores) every progress bar of the process."""
    global _QUIET
    _QUIET = bool(quiet)


class Progress:
    """A progress bar over ``total`` units of work, labelled ``label``.

    ``update(n, **info)`` adds ``n`` done units and shows ``info`` after the bar;
    ``set(done, **info)`` sets the done count (e.g. simulated seconds); ``close()`` (or the
    end of a ``with`` block) finishes the line.
    """

    def __init__(self, total: float, label: str, unit: str = "it", enabled: bool = True,
                 fractional: bool = False):
        from tqdm import tqdm
        self._fractional = fractional
        self._bar = tqdm(total=total, desc=label, unit=unit, file=sys.stderr, leave=True,
                         dynamic_ncols=True,
                         disable=None if enabled and not _QUIET else True,
                         bar_format=("{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:g} "
                                     "{unit} [{elapsed}<{remaining}{postfix}]")
                         if fractional else None)

    @property
    def shown(self) -> bool:
        """Whether the bar is drawn (stderr is a terminal and the bar is enabled)."""
        return not self._bar.disable

    def update(self, n: float = 1, **info) -> None:
        if info:
            self._bar.set_postfix(info, refresh=False)
        self._bar.update(n)

    def set(self, done: float, **info) -> None:
        """Sets the count of done units to ``done`` (never backwards)."""
        step = done - self._bar.n
        if step > 0 or info:
            self.update(max(step, 0.0), **info)

    def write(self, line: str) -> None:
        """Prints ``line`` on stderr above the bar (or plainly when the bar is hidden)."""
        self._bar.write(line, file=sys.stderr)

    def close(self) -> None:
        self._bar.close()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
