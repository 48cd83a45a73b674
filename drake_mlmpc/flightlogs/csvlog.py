"""Motion-capture flights as CSV: one row per sample, a header row naming the columns.

Required columns (the library's frames: world z up, body z along the thrust):

==========================  ==============================================================
``time``                    [s], increasing
``x``, ``y``, ``z``         position [m]
``vx``, ``vy``, ``vz``      velocity [m/s]
``qw``, ``qx``, ``qy``, ``qz``  attitude, the Hamilton quaternion rotating body vectors
                            into the world frame
``thrust``                  collective thrust f_u [N] along the body z axis
==========================  ==============================================================

Optional: ``wx``, ``wy``, ``wz`` body rates [rad/s] (else zero: neither y nor phi needs
them); ``airborne`` 1 while flying, 0 on the ground (else every row is airborne);
``fx``, ``fy``, ``fz`` the true disturbance [N] where known; ``sx``, ``sy``, ``sz``,
``svx``, ``svy``, ``svz`` the surface under the vehicle (else the ground plane z = 0).
Columns may come in any order; others are ignored. Everything after the parsing is
shared with the ULog reader (:mod:`~drake_mlmpc.flightlogs.records`).
"""

from __future__ import annotations

import csv
import os

import numpy as np

from ..model.dynamics import euler_from_rotation
from .frames import quaternion_to_rotation
from .records import FlightLogError, FlightRecord, Signal

REQUIRED = ("time", "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "thrust")
OPTIONAL = ("wx", "wy", "wz", "airborne", "fx", "fy", "fz", "sx", "sy", "sz", "svx", "svy",
            "svz")


def read_csv(path: str) -> FlightRecord:
    """One CSV flight as a :class:`FlightRecord`; raises :class:`FlightLogError` (one line,
    naming the file, the row or the column) for a file that cannot be used."""
    path = os.fspath(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as err:
        raise FlightLogError(f"{path}: cannot read ({type(err).__name__}: {err})") from err
    if not rows:
        raise FlightLogError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise FlightLogError(f"{path}: no column {missing[0]!r} (columns: {', '.join(header)})")
    wanted = [c for c in REQUIRED + OPTIONAL if c in header]
    cols = {c: header.index(c) for c in wanted}
    data = np.empty((len(rows) - 1, len(wanted)))
    for r, row in enumerate(rows[1:]):
        for j, c in enumerate(wanted):
            try:
                data[r, j] = float(row[cols[c]])
            except (IndexError, ValueError):
                cell = row[cols[c]] if cols[c] < len(row) else "<missing>"
                raise FlightLogError(f"{path}: row {r + 2}, column {c!r}: {cell!r} is not a "
                                     "number") from None
    if len(data) < 2:
        raise FlightLogError(f"{path}: {len(data)} data rows")
    col = {c: data[:, j] for j, c in enumerate(wanted)}
    t = col["time"]
    if not np.all(np.diff(t) > 0):
        k = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise FlightLogError(f"{path}: time is not increasing at row {k + 3} "
                             f"({t[k]!r} then {t[k + 1]!r})")
    if not np.all(np.isfinite(data)):
        r, j = np.argwhere(~np.isfinite(data))[0]
        raise FlightLogError(f"{path}: row {r + 2}, column {wanted[j]!r} is not finite")

    def stack(*names):
        return np.column_stack([col[n] for n in names])

    q = stack("qw", "qx", "qy", "qz")
    if np.any(np.linalg.norm(q, axis=1) < 1e-6):
        r = int(np.flatnonzero(np.linalg.norm(q, axis=1) < 1e-6)[0])
        raise FlightLogError(f"{path}: row {r + 2}: the quaternion is zero")
    eta = euler_from_rotation(quaternion_to_rotation(q))
    rates = stack("wx", "wy", "wz") if all(c in col for c in ("wx", "wy", "wz")) \
        else np.zeros((len(t), 3))
    airborne = col["airborne"] if "airborne" in col else np.ones(len(t))
    extra = {}
    if all(c in col for c in ("fx", "fy", "fz")):
        extra["true_force"] = Signal(t, stack("fx", "fy", "fz"))
    if all(c in col for c in ("sx", "sy", "sz", "svx", "svy", "svz")):
        extra["surface"] = Signal(t, stack("sx", "sy", "sz", "svx", "svy", "svz"))
    return FlightRecord(path, Signal(t, stack("x", "y", "z")), Signal(t, stack("vx", "vy", "vz")),
                        Signal(t, eta), Signal(t, rates), Signal(t, col["thrust"]),
                        Signal(t, airborne), **extra)


def write_csv(path: str, record: FlightRecord) -> None:
    """Writes a record whose signals share one time base as a CSV :func:`read_csv` reads
    (for tests and for converting a flight to the documented columns)."""
    from .frames import rotation_to_quaternion
    from ..model.dynamics import rotation
    t = record.position.time
    for name, sig in record.signals().items():
        if len(sig.time) != len(t) or not np.array_equal(sig.time, t):
            raise ValueError(f"{name} is not sampled at the position's times")
    q = rotation_to_quaternion(rotation(record.attitude.values))
    cols = {"time": t[:, None], "xyz": record.position.values, "v": record.velocity.values,
            "q": q, "thrust": record.thrust.values, "w": record.rates.values,
            "airborne": np.interp(t, record.airborne.time, record.airborne.values[:, 0])[:, None]}
    header = list(REQUIRED) + ["wx", "wy", "wz", "airborne"]
    parts = [cols["time"], cols["xyz"], cols["v"], cols["q"], cols["thrust"], cols["w"],
             cols["airborne"]]
    if record.true_force is not None:
        header += ["fx", "fy", "fz"]
        parts.append(record.true_force.values)
    if record.surface is not None:
        header += ["sx", "sy", "sz", "svx", "svy", "svz"]
        parts.append(record.surface.values)
    from ..core.files import atomic_path
    with atomic_path(path) as tmp:
        np.savetxt(tmp, np.hstack(parts), delimiter=",", header=",".join(header), comments="",
                   fmt="%.9g")
