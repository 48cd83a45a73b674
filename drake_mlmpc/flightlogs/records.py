"""A flight as its logged signals in the library's frames, and how flights become D_meta.

Every reader (:mod:`~drake_mlmpc.flightlogs.px4` for ULog, :mod:`~drake_mlmpc.flightlogs.csvlog`
for motion-capture CSV) makes a :class:`FlightRecord`: each signal at its own
timestamps, already in the library's frames (world z up, body z along the thrust). From
there everything is shared:

1. the airborne intervals, shortened by ``trim`` at each end (take-off and touch-down
   carry ground reaction forces no disturbance model should learn);
2. a check for time gaps: a signal with two consecutive samples further apart than
   ``max_gap`` inside an airborne interval is refused (``on_gap="refuse"``, the default)
   or the interval is split there and the gap dropped (``on_gap="split"``);
3. every signal resampled onto one uniform time base (``rate``, 100 Hz by default) by
   linear interpolation between its own samples (Euler angles unwrapped first);
4. the residual y of eq. (D_i_dataset) computed by the very function the simulator's D_meta
   uses, :func:`~drake_mlmpc.learning.dataset.residual_samples`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..learning.dataset import FIELDS, MetaDataset, residual_samples
from ..model.params import QuadrotorParams

#: Default resampling rate [Hz] (the simulator's D_meta is logged at 100 Hz).
RATE = 100.0
#: Default longest tolerated interval between two samples of one signal [s].
MAX_GAP = 0.2
#: Default time cut from each end of an airborne interval [s].
TRIM = 0.5
#: Airborne pieces shorter than this are dropped [s].
MIN_SEGMENT = 1.0
GAP_POLICIES = ("refuse", "split")


class FlightLogError(ValueError):
    """A flight log that cannot become D_meta; the message is one line naming the file."""


@dataclass(frozen=True)
class Signal:
    """One logged signal: increasing sample times [s] and values (n, k)."""

    time: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.time, dtype=float)
        v = np.asarray(self.values, dtype=float)
        if v.ndim == 1:
            v = v[:, None]
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "values", v)
        if t.ndim != 1 or len(t) != len(v):
            raise ValueError(f"{len(t)} sample times for {len(v)} values")


@dataclass(frozen=True)
class FlightRecord:
    """One flight's signals in the library's frames.

    Fields:
        source: where it came from (a file name), for messages.
        position [m], velocity [m/s]: world frame, z up.
        attitude: ZYX Euler angles eta [rad] of the body (z along the thrust).
        rates: body angular velocity omega [rad/s] (zeros where not logged).
        thrust: collective thrust f_u [N].
        airborne: 1 while flying, 0 on the ground (held from each sample to the next).
        surface: x_r, the surface under the vehicle, position [m] and velocity [m/s]
            (None: the ground plane z = 0, at rest).
        true_force: the disturbance force [N] where known (simulated flights), else None.
        origins: per signal, what the log called it (e.g. ``vehicle_local_position``), for
            messages.
    """

    source: str
    position: Signal
    velocity: Signal
    attitude: Signal
    rates: Signal
    thrust: Signal
    airborne: Signal
    surface: Optional[Signal] = None
    true_force: Optional[Signal] = None
    origins: Dict[str, str] = field(default_factory=dict)

    def origin(self, name: str) -> str:
        """What the log called signal ``name``."""
        return self.origins.get(name, name)

    def signals(self) -> Dict[str, Signal]:
        out = {"position": self.position, "velocity": self.velocity,
               "attitude": self.attitude, "rates": self.rates, "thrust": self.thrust}
        if self.surface is not None:
            out["surface"] = self.surface
        if self.true_force is not None:
            out["true_force"] = self.true_force
        return out


def airborne_intervals(record: FlightRecord, trim: float = TRIM) -> List[Tuple[float, float]]:
    """The intervals in which the vehicle flies, ``trim`` seconds cut from each end.

    An interval runs from a sample that says airborne to the next that says landed
    (exclusive), and is then narrowed to where every signal has its own samples inside
    it: from each signal's first sample at or after the start to its last before the end,
    so that no resampled value leans on a sample taken on the ground."""
    t, up = record.airborne.time, record.airborne.values[:, 0] > 0.5
    signals = list(record.signals().values())
    out = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], up.astype(int), [0]])))
    for i0, i1 in zip(edges[::2], edges[1::2]):
        start = t[i0]
        end = t[i1] if i1 < len(t) else np.inf
        firsts, lasts = [], []
        for sig in signals:
            inside = sig.time[(sig.time >= start) & (sig.time < end)]
            if len(inside) == 0:
                break
            firsts.append(inside[0])
            lasts.append(inside[-1])
        else:
            start, end = max(firsts) + trim, min(lasts) - trim
            if end > start:
                out.append((float(start), float(end)))
    return out


def split_at_gaps(record: FlightRecord, intervals: Sequence[Tuple[float, float]],
                  max_gap: float = MAX_GAP, on_gap: str = "refuse"
                  ) -> Tuple[List[Tuple[float, float]], List[str]]:
    """The intervals with no gap longer than ``max_gap`` in any signal, and a note per gap;
    raises :class:`FlightLogError` at the first gap when ``on_gap`` is "refuse"."""
    if on_gap not in GAP_POLICIES:
        raise ValueError(f"on_gap must be one of {GAP_POLICIES}, got {on_gap!r}")
    notes = []
    out = list(intervals)
    for name, sig in record.signals().items():
        gaps = np.flatnonzero(np.diff(sig.time) > max_gap)
        for g in gaps:
            a, b = float(sig.time[g]), float(sig.time[g + 1])
            pieces = []
            for start, end in out:
                if b <= start or a >= end:
                    pieces.append((start, end))
                    continue
                if on_gap == "refuse":
                    raise FlightLogError(
                        f"{record.source}: {record.origin(name)} has no sample for {b - a:.3f} s "
                        f"(t = {a:.3f} to {b:.3f} s) inside an airborne segment, longer than "
                        f"--max-gap {max_gap:g} s; refused (--on-gap split drops the gap)")
                pieces += [p for p in ((start, a), (b, end)) if p[1] > p[0]]
                notes.append(f"{record.source}: dropped a {b - a:.3f} s gap in "
                             f"{record.origin(name)} at "
                             f"t = {a:.3f} s")
            out = pieces
    return out, notes


def interpolate(signal: Signal, t: np.ndarray, unwrap: bool = False) -> np.ndarray:
    """``signal`` at times ``t`` by linear interpolation ((len(t), k))."""
    v = np.unwrap(signal.values, axis=0) if unwrap else signal.values
    return np.column_stack([np.interp(t, signal.time, v[:, i]) for i in range(v.shape[1])])


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def resample(record: FlightRecord, t: np.ndarray) -> Dict[str, np.ndarray]:
    """The record on the time base ``t``: state (n, 12), input (n, 4) ([f_u, 0, 0, 0]: logs
    carry no torque and neither y nor phi needs it), surface (n, 6), true_force (n, 3)
    (NaN where unknown) and time."""
    eta = interpolate(record.attitude, t, unwrap=True)
    eta = wrap_angle(eta)
    state = np.column_stack([interpolate(record.position, t), interpolate(record.velocity, t),
                             eta, interpolate(record.rates, t)])
    inputs = np.zeros((len(t), 4))
    inputs[:, 0] = interpolate(record.thrust, t)[:, 0]
    surface = np.zeros((len(t), 6)) if record.surface is None else interpolate(record.surface, t)
    force = (np.full((len(t), 3), np.nan) if record.true_force is None
             else interpolate(record.true_force, t))
    return {"state": state, "input": inputs, "surface": surface, "true_force": force,
            "time": t}


@dataclass(frozen=True)
class LogOptions:
    """How flight logs become D_meta.

    Fields:
        rate: the uniform time base [Hz].
        max_gap: the longest tolerated interval between two samples of a signal [s].
        on_gap: "refuse" (the file is refused) or "split" (the segment is split there).
        trim: time cut from each end of an airborne interval [s].
        fd_half_window: samples each side of the central velocity difference.
    """

    rate: float = RATE
    max_gap: float = MAX_GAP
    on_gap: str = "refuse"
    trim: float = TRIM
    fd_half_window: int = 2

    def __post_init__(self):
        for name in ("rate", "max_gap"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not self.trim >= 0:
            raise ValueError(f"trim must be non-negative, got {self.trim!r}")
        if self.on_gap not in GAP_POLICIES:
            raise ValueError(f"on_gap must be one of {GAP_POLICIES}, got {self.on_gap!r}")
        if self.fd_half_window < 1:
            raise ValueError(f"fd_half_window must be >= 1, got {self.fd_half_window!r}")


def sparse_signals(record: FlightRecord, window: float) -> List[str]:
    """A note per signal logged more sparsely (median interval) than the residual's
    finite-difference ``window`` [s]: y then averages over the signal's own interval."""
    notes = []
    for name in ("velocity", "attitude", "thrust"):
        sig = getattr(record, name)
        step = float(np.median(np.diff(sig.time))) if len(sig.time) > 1 else math.inf
        if step > window * (1 + 1e-6):
            notes.append(f"{record.source}: {record.origin(name)} is logged every "
                         f"{step * 1e3:.0f} ms, more sparsely than y's {window * 1e3:.0f} ms "
                         "window (log it faster, or widen --fd-half-window)")
    return list(dict.fromkeys(notes))


def segments(record: FlightRecord, params: QuadrotorParams,
             options: LogOptions = LogOptions()) -> Tuple[List[Dict[str, np.ndarray]], List[str]]:
    """The record's airborne segments as D_meta samples (with the residual y), and notes."""
    intervals, notes = split_at_gaps(record, airborne_intervals(record, options.trim),
                                     options.max_gap, options.on_gap)
    notes += sparse_signals(record, 2 * options.fd_half_window / options.rate)
    out = []
    dt = 1.0 / options.rate
    for start, end in intervals:
        if end - start < MIN_SEGMENT:
            notes.append(f"{record.source}: dropped an airborne piece of {end - start:.2f} s "
                         f"(shorter than {MIN_SEGMENT:g} s) at t = {start:.2f} s")
            continue
        t = start + dt * np.arange(int(math.floor((end - start) / dt)) + 1)
        samples = residual_samples(resample(record, t), params, dt, options.fd_half_window)
        samples["time"] = samples["time"] - start
        out.append(samples)
    if not out:
        raise FlightLogError(f"{record.source}: no airborne segment of at least "
                             f"{MIN_SEGMENT:g} s (after trimming {options.trim:g} s at each end)")
    return out, notes


def to_dataset(records: Sequence[FlightRecord], labels: Sequence[str], params: QuadrotorParams,
               options: LogOptions = LogOptions(), held_out: Sequence[str] = (),
               provenance: Optional[dict] = None) -> Tuple[MetaDataset, List[str]]:
    """D_meta from flights: one condition per distinct label (files may share one), in the
    order the labels first appear; ``held_out`` labels are kept out of training."""
    if len(labels) != len(records):
        raise ValueError(f"{len(labels)} condition labels for {len(records)} flights")
    names = list(dict.fromkeys(labels))
    unknown = [h for h in held_out if h not in names]
    if unknown:
        raise ValueError(f"held-out conditions {unknown} are not among {names}")
    if held_out and len(set(held_out)) >= len(names):
        raise ValueError(f"every condition is held out ({names}): nothing to train on")
    parts = {k: [] for k in FIELDS}
    notes = []
    count = dict.fromkeys(names, 0)  # segments so far per condition: numbered across its files
    for record, label in zip(records, labels):
        segs, seg_notes = segments(record, params, options)
        notes += seg_notes
        for s in segs:
            i, count[label] = count[label], count[label] + 1
            for k in ("state", "input", "surface", "residual", "true_force", "time"):
                parts[k].append(s[k])
            parts["condition"].append(np.full(len(s["time"]), names.index(label)))
            parts["segment"].append(np.full(len(s["time"]), i))
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    dataset = MetaDataset(**arrays, config=None, winds=(None,) * len(names), labels=tuple(names),
                          held_out=tuple(names.index(h) for h in dict.fromkeys(held_out)),
                          provenance=dict(provenance or {}, mass=params.mass,
                                          rate=options.rate, trim=options.trim,
                                          max_gap=options.max_gap, on_gap=options.on_gap,
                                          files=[r.source for r in records]))
    return dataset, notes
