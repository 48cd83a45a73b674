"""Flight logs as D_meta: PX4 ULog (:mod:`.px4`, read with pyulog) and motion-capture CSV
(:mod:`.csvlog`) become :class:`~.records.FlightRecord` s in the library's frames
(:mod:`.frames`), then one shared path (:mod:`.records`) resamples them, cuts the airborne
segments and computes the residual y with the simulator's own function. The simulator's
flights are written as PX4 logs by :func:`drake_mlmpc.datagen.write_flight_logs`, with a
small ULog writer (:mod:`.ulog_format`).

``drake-mlmpc dataset ulog FILE.ulg ... --output D.npz`` is :func:`dataset_from_logs`.
"""

from __future__ import annotations

import os
from typing import List, Optional, Sequence, Tuple

from ..learning.dataset import MetaDataset
from ..params import QuadrotorParams
from .records import FlightLogError, FlightRecord, LogOptions, to_dataset

#: The log kinds and their readers' modules.
KINDS = ("ulog", "csv")


def read_flight(path: str, kind: str, params: QuadrotorParams = QuadrotorParams(),
                hover_thrust: Optional[float] = None) -> FlightRecord:
    """One flight log of ``kind`` ("ulog" or "csv"; ``hover_thrust`` is a ULog's, see
    :func:`~.px4.read_ulog`)."""
    if kind == "ulog":
        from .px4 import read_ulog
        return read_ulog(path, params, hover_thrust)
    if kind == "csv":
        from .csvlog import read_csv
        return read_csv(path)
    raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")


def dataset_from_logs(paths: Sequence[str], kind: str, labels: Optional[Sequence[str]] = None,
                      held_out: Sequence[str] = (), params: QuadrotorParams = QuadrotorParams(),
                      options: LogOptions = LogOptions(), hover_thrust: Optional[float] = None
                      ) -> Tuple[MetaDataset, List[str]]:
    """D_meta from flight logs (one condition per file, named after it, unless ``labels``
    names one per file) and the notes of what was dropped. Every file is read before
    anything is returned; the first that cannot be used raises :class:`FlightLogError`."""
    if not paths:
        raise ValueError("no flight log given")
    if labels is None or len(labels) == 0:
        labels = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    elif len(labels) != len(paths):
        raise ValueError(f"--condition names {len(labels)} conditions for {len(paths)} files: "
                         "give one per file (files may share a name)")
    if hover_thrust is not None and kind != "ulog":
        raise ValueError(f"--hover-thrust is for PX4 logs (a CSV's thrust is in newtons), "
                         f"got it with {kind}")
    records = [read_flight(p, kind, params, hover_thrust) for p in paths]
    return to_dataset(records, labels, params, options, held_out,
                      provenance={"kind": kind, "hover_thrust": hover_thrust})


__all__ = ["FlightLogError", "FlightRecord", "LogOptions", "KINDS", "read_flight",
           "dataset_from_logs"]
