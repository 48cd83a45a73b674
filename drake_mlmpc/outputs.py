"""Output files: checked writable before anything is flown, and written atomically.

Every file the project writes (results JSON, Meshcat replay, plots, model, metric and
tube files) goes to a temporary name in its folder first and is moved into place
(``os.replace``), so that an interrupted or failing run never leaves a half-written
file under the final name. :func:`check_writable` creates the folder and proves it
takes a file, so that a bad path fails before a simulation rather than after it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile


class OutputPathError(ValueError):
    """An output path that cannot be written."""


def check_writable(path: str, label: str, folder: bool = False) -> None:
    """Raises OutputPathError naming ``label`` (e.g. "--json") and ``path`` unless a file
    can be created at ``path`` (a file) or inside it (``folder``); creates the folder."""
    target = os.path.abspath(os.fspath(path))
    directory = target if folder else os.path.dirname(target)
    if not folder and os.path.isdir(target):
        raise OutputPathError(f"{label} {path}: is a folder, expected a file name")
    # A file where a folder of the path must be (e.g. a/x.json with a a file).
    parent = directory
    while parent and not os.path.exists(parent):
        parent = os.path.dirname(parent) if os.path.dirname(parent) != parent else ""
    if parent and not os.path.isdir(parent):
        raise OutputPathError(f"{label} {path}: cannot write there ({parent} is a file, not a "
                              f"folder)")
    try:
        os.makedirs(directory, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-check-", dir=directory)
        os.close(fd)
        os.remove(probe)
    except OSError as err:
        raise OutputPathError(f"{label} {path}: cannot write there "
                              f"({err.strerror or err})") from err


@contextlib.contextmanager
def atomic_path(path: str):
    """Yields a temporary path beside ``path`` (same extension, so that writers that pick
    their format from it still do); moves it to ``path`` if the block succeeds and
    removes it otherwise."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    base = os.path.basename(path)
    _, ext = os.path.splitext(base)
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=f".tmp{ext}", dir=directory)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # as open() would have made it, not mkstemp's 0600
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_text(path: str, text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
