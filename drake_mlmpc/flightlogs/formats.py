"""The registry of flight-log formats: each kind ``drake-mlmpc dataset KIND`` and
:func:`~drake_mlmpc.flightlogs.dataset_from_logs` read, with its reader.

A reader is a callable ``(path, params, hover_thrust) -> FlightRecord`` that raises
:class:`~drake_mlmpc.flightlogs.records.FlightLogError` (one line, naming the file) for a
log it cannot use; everything after it (resampling, airborne segments, the residual y) is
the shared path of :mod:`~drake_mlmpc.flightlogs.records`. Adding a format is one call::

    register(LogFormat("my-log", "what it is, in one line", (".mylog",), read_my_log))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Tuple

from ..core.registry import Registry


@dataclass(frozen=True)
class LogFormat:
    """A kind of flight log.

    Fields:
        name: lower-case, what ``drake-mlmpc dataset`` takes (e.g. "ulog").
        description: one line, shown by ``drake-mlmpc dataset --help``.
        suffixes: the file name endings of such logs (e.g. (".ulg",)).
        read: callable (path, params, hover_thrust) -> FlightRecord; ``params`` is the
            vehicle (its mass scales a normalised thrust), ``hover_thrust`` the normalised
            thrust that hovers it (None: the log's own estimate, where it has one).
        hover_thrust: whether the format takes ``--hover-thrust`` (a log whose thrust is
            in newtons does not).
    """

    name: str
    description: str
    suffixes: Tuple[str, ...]
    read: Callable
    hover_thrust: bool = False

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name and self.name == self.name.lower()
                and " " not in self.name):
            raise ValueError(f"a log format's name is lower-case without spaces, got "
                             f"{self.name!r}")
        if not callable(self.read):
            raise TypeError(f"log format {self.name!r}: read must be callable, got "
                            f"{self.read!r}")


#: The one list of flight-log formats ("simulate" is the command line's word for writing
#: the simulator's own flights as logs).
REGISTRY: Registry[LogFormat] = Registry("flight-log format", LogFormat,
                                        reserved=("simulate",))
register, names, get, describe = (REGISTRY.register, REGISTRY.names, REGISTRY.get,
                                  REGISTRY.describe)


def _read_ulog(path, params, hover_thrust=None):
    from .px4 import read_ulog  # pyulog only when a ULog is read
    return read_ulog(path, params, hover_thrust)


def _read_csv(path, params, hover_thrust=None):
    from .csvlog import read_csv
    return read_csv(path)


register(LogFormat("ulog", "PX4 logs (.ulg), read with pyulog", (".ulg",), _read_ulog,
                   hover_thrust=True))
register(LogFormat("csv", "motion-capture CSV (the columns are in docs/flight-logs.md)",
                   (".csv",), _read_csv))
