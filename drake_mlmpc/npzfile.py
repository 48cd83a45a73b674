"""Model files: ``.npz`` archives of arrays plus a JSON ``metadata`` entry, read without pickle.

Shared by the learned basis and the contraction metric: a file is written to a
temporary name and moved into place, and reading never executes code
(``allow_pickle=False``); any unreadable, truncated or foreign file raises the
caller's error class naming the file.
"""

from __future__ import annotations

import json
import zipfile
from typing import Dict, Tuple, Type

import numpy as np


def save_npz(path: str, arrays: Dict[str, np.ndarray], metadata: dict) -> None:
    """Writes ``arrays`` and ``metadata`` (JSON) to ``path`` atomically."""
    from .outputs import atomic_path
    with atomic_path(path) as tmp:
        np.savez_compressed(tmp, **arrays, metadata=np.array(json.dumps(metadata)))


def load_npz(path: str, error: Type[Exception], what: str, format_version: int
             ) -> Tuple[Dict[str, np.ndarray], dict]:
    """Reads a file written by :func:`save_npz`; returns (arrays, metadata).

    Raises ``error`` naming ``path`` for an unreadable file, a missing or malformed
    ``metadata`` entry, or another ``format_version``; FileNotFoundError as is.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as err:
        raise error(f"{path}: not a readable {what} file ({err})") from err
    if "metadata" not in arrays:
        raise error(f"{path}: no 'metadata' entry: not a {what} file")
    try:
        meta = json.loads(str(arrays.pop("metadata")))
        if not isinstance(meta, dict):
            raise ValueError("metadata is not a JSON object")
    except ValueError as err:
        raise error(f"{path}: bad metadata ({err})") from err
    if meta.get("format_version") != format_version:
        raise error(f"{path}: format_version {meta.get('format_version')!r}, expected "
                    f"{format_version}")
    return arrays, meta
