"""A registry of named entries: the one list of configurations, of planner back ends, of
disturbance truths, of metrics and of flight-log formats
(:mod:`drake_mlmpc.flight.configurations`, :mod:`drake_mlmpc.planner.backends`,
:mod:`drake_mlmpc.scenario.truths`, :mod:`drake_mlmpc.flight.metrics` and
:mod:`drake_mlmpc.flightlogs.formats` each hold one)."""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import sys
from typing import Callable, Dict, Generic, Iterable, Iterator, Tuple, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """Entries of type ``kind`` by their ``name`` field, in registration order.

    Args:
        what: what an entry is, for the error messages ("configuration", ...).
        kind: the entries' class; registering anything else is a TypeError.
        reserved: names no entry may take (e.g. "all", "list" on the command line).
    """

    def __init__(self, what: str, kind: type, reserved: Iterable[str] = ()):
        self._what, self._kind, self._reserved = what, kind, tuple(reserved)
        self._entries: Dict[str, T] = {}

    def register(self, entry: T) -> T:
        """Adds ``entry`` (a name registered twice, or a reserved one, is a ValueError)."""
        if not isinstance(entry, self._kind):
            raise TypeError(f"expected a {self._kind.__name__}, got {type(entry).__name__}")
        name = entry.name
        if name in self._entries or name in self._reserved:
            raise ValueError(f"{self._what} {name!r} is already registered (or reserved)")
        self._entries[name] = entry
        return entry

    def names(self) -> Tuple[str, ...]:
        """The registered names, in registration order."""
        return tuple(self._entries)

    def entries(self) -> Tuple[T, ...]:
        """The registered entries, in registration order."""
        return tuple(self._entries.values())

    def get(self, name: str) -> T:
        """The entry called ``name``; a ValueError naming it and the choices otherwise."""
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise ValueError(f"unknown {self._what} {name!r}; choose from "
                             f"{list(self._entries)}") from None

    def __contains__(self, name) -> bool:
        return name in self._entries

    def describe(self) -> str:
        """One line per entry: its name and its ``description``."""
        width = max(len(n) for n in self._entries)
        return "\n".join(f"{e.name:<{width}}  {e.description}" for e in self._entries.values())

    @contextlib.contextmanager
    def temporarily(self) -> Iterator["Registry[T]"]:
        """A block after which the registry holds what it held before it (for entries
        registered to try something, e.g. in a test)."""
        saved = dict(self._entries)
        try:
            yield self
        finally:
            self._entries = saved


@functools.lru_cache(maxsize=None)
def import_object(path: str, what: str) -> Callable:
    """The callable at ``"module:attribute"`` (a truth's factory, a configuration's builder);
    the module is found on the Python path or in the current directory (appended to the
    path, as ``python -m`` would have it, so that a file of one's own next to a scenario
    file imports from the ``drake-mlmpc`` command too). A ValueError names ``what`` and
    ``path`` for one that cannot be had."""
    module_name, _, attribute = path.partition(":")
    here = os.getcwd()
    if here not in sys.path and "" not in sys.path:
        sys.path.append(here)
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ValueError(f"{what} {path!r}: cannot import {module_name!r} ({err})") from err
    found = module
    for part in attribute.split("."):
        found = getattr(found, part, None)
        if found is None:
            raise ValueError(f"{what} {path!r}: {module_name!r} has no {attribute!r}")
    if not callable(found):
        raise ValueError(f"{what} {path!r}: {attribute!r} is not callable")
    return found

