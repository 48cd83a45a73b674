"""Flight logs as D_meta: PX4 ULog (:mod:`.px4`, read with pyulog) and motion-capture CSV
(:mod:`.csvlog`) become :class:`~.records.FlightRecord` s in the library's frames
(:mod:`.frames`), then one shared path (:mod:`.records`) resamples them, cuts the airborne
segments and computes the residual y with the simulator's own function. The simulator's
flights are written as PX4 logs by :func:`drake_mlmpc.flight.datagen.write_flight_logs`, with a
small ULog writer (:mod:`.ulog_format`).

``drake-mlmpc dataset ulog FILE.ulg ... --output D.npz`` is :func:`dataset_from_logs`.
"""

from __future__ import annotations

import os
from typing import List, Optional, Sequence, Tuple

from ..learning.dataset import MetaDataset
from ..model.params import QuadrotorParams
from .records import FlightLogError, FlightRecord, LogOptions, to_dataset

from ..core.moved import module_getattr as _module_getattr
from .formats import get as get_format
from .formats import names as format_names


def read_flight(path: str, kind: str, params: QuadrotorParams = QuadrotorParams(),
                hover_thrust: Optional[float] = None) -> FlightRecord:
    """One flight log of ``kind``, a name of :mod:`~drake_mlmpc.flightlogs.formats`
    ("ulog", "csv", or one registered there; ``hover_thrust`` is a ULog's, see
    :func:`~.px4.read_ulog`)."""
    return get_format(kind).read(path, params, hover_thrust)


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
    if hover_thrust is not None and not get_format(kind).hover_thrust:
        raise ValueError(f"--hover-thrust is for PX4 logs (a normalised thrust), got it with "
                         f"{kind} (its thrust is in newtons)")
    records = [read_flight(p, kind, params, hover_thrust) for p in paths]
    return to_dataset(records, labels, params, options, held_out,
                      provenance={"kind": kind, "hover_thrust": hover_thrust})


# KINDS (the tuple of kinds before 0.10) imports from the registry, with a warning.
__getattr__ = _module_getattr(__name__)


__all__ = ["FlightLogError", "FlightRecord", "LogOptions", "read_flight", "dataset_from_logs",
           "format_names"]
