"""Every logged signal of a run, with its time base and units: ``--timeseries FILE``.

A run logs the plant state, the reference, the true disturbance force and, depending on the
configuration, the estimate phi a_hat, the plan's desired state, the estimator's a_hat and
P, the CBAC's input, every plan's knots, the tube and the planner's counters. Each is a
:class:`Signal`: its sample times [s], its values (one row per sample) and a name and unit
per column. :func:`write_timeseries` writes the signals of several runs, one group per
configuration and scenario, to an ``.npz`` file (arrays ``{group}/{signal}`` and
``{group}/{signal}/time``, the columns and units in its metadata) or, for a name ending in
``.csv``, to one wide CSV table (a row per group and time; a signal sampled at another rate
is empty between its samples); :func:`read_timeseries` reads either back.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

from ..core.files import atomic_path

#: The layout of the files :func:`write_timeseries` writes; bump on any change.
TIMESERIES_SCHEMA = "drake-mlmpc/timeseries/1"

_XYZ = ("x", "y", "z")
_STATE9 = ([f"{c}" for c in _XYZ] + [f"v{c}" for c in _XYZ] + ["roll", "pitch", "yaw"],
           ["m"] * 3 + ["m/s"] * 3 + ["rad"] * 3)


@dataclass(frozen=True)
class Signal:
    """One logged signal: ``times`` (T,) [s], ``values`` (T, n), a name and a unit per
    column, and a line saying what it is."""

    times: np.ndarray
    values: np.ndarray
    columns: Tuple[str, ...]
    units: Tuple[str, ...]
    description: str


def _layout(name: str, width: int) -> Tuple[List[str], List[str], str]:
    """(column names, units, description) of signal ``name`` with ``width`` columns."""
    if name == "state":
        return (_STATE9[0] + [f"w{c}" for c in _XYZ], _STATE9[1] + ["rad/s"] * 3,
                "the plant's true state x = [p, v, eta (ZYX Euler), omega (body rates)]")
    if name in ("reference", "desired_state"):
        what = ("the reference x_r(t)" if name == "reference"
                else "the plan's desired state x_d(t) the controller tracks")
        return list(_STATE9[0]), list(_STATE9[1]), what
    if name in ("true_force", "estimate"):
        what = ("the true disturbance force (inertial)" if name == "true_force"
                else "the estimator's learned force phi(x) a_hat (inertial)")
        return [f"f{c}" for c in _XYZ], ["N"] * 3, what
    if name == "adaptation":
        return ([f"a{i + 1}" for i in range(width)], ["-"] * width,
                "the estimator's a_hat, the coefficients of phi (phi a_hat in N)")
    if name == "covariance":
        h = int(round(np.sqrt(width)))
        return ([f"P{i + 1}_{j + 1}" for i in range(h) for j in range(h)], ["-"] * width,
                "the estimator's covariance P of a_hat, row by row")
    if name == "control":
        return (["f_u", "roll_rate", "pitch_rate", "yaw_rate"], ["N"] + ["rad/s"] * 3,
                "the CBAC's input u = [thrust f_u, Euler rates eta_u]")
    if name == "plan_positions":
        knots = (width - 1) // 3
        return (["t0"] + [f"p{k}_{c}" for k in range(knots) for c in _XYZ],
                ["s"] + ["m"] * (3 * knots),
                "each plan's solve time t0 and its knots' positions p_0..p_N")
    if name == "plan_velocities":
        knots = width // 3
        return ([f"v{k}_{c}" for k in range(knots) for c in _XYZ], ["m/s"] * width,
                "each plan's knot velocities v_0..v_N (rows as plan_positions')")
    if name == "tube_margins":
        return ([f"e{k + 1}" for k in range(width)], ["m"] * width,
                "the tube e_bar_k inflating the obstacles at knots 1..N")
    if name == "solver_stats":
        return (["solves", "failures", "last_solve_time", "last_defect", "overruns"],
                ["-", "-", "s", "-", "-"], "the planner's counters and its last solve")
    return ([f"{name}{i + 1}" for i in range(width)], ["-"] * width, f"the logged {name}")


def run_signals(run) -> Dict[str, Signal]:
    """The logged signals of a :class:`~drake_mlmpc.flight.runner.Run`, by name."""
    r = run.result
    raw = {"state": (r.times, r.states), "reference": (r.times, r.references)}
    if r.true_force is not None:
        raw["true_force"] = (r.times, r.true_force)
    if r.estimate is not None:
        raw["estimate"] = (r.times, r.estimate)
    for name, values in r.signals.items():
        raw[name] = (r.signal_times.get(name, r.times[:len(values)]), values)
    if r.solve_log is not None and r.solve_log_times is not None and len(r.solve_log):
        raw["solver_stats"] = (r.solve_log_times, r.solve_log)
    out = {}
    for name, (times, values) in raw.items():
        values = np.asarray(values, dtype=float).reshape(len(values), -1)
        columns, units, description = _layout(name, values.shape[1])
        out[name] = Signal(np.asarray(times, dtype=float)[:len(values)], values,
                           tuple(columns), tuple(units), description)
    return out


def group_name(run) -> str:
    """The group of a run in a timeseries file: "<configuration>/<scenario>"."""
    return f"{run.configuration}/{run.scenario.name}"


def write_timeseries(runs: Sequence, path: str) -> None:
    """Writes every logged signal of ``runs`` to ``path`` (atomically): an ``.npz`` file, or a
    CSV table when ``path`` ends in ``.csv`` (see the module's docstring)."""
    groups = {group_name(r): run_signals(r) for r in runs}
    if len(groups) != len(runs):
        raise ValueError("two runs share a configuration and a scenario name; give the "
                         "scenarios different names")
    if str(path).lower().endswith(".csv"):
        _write_csv(groups, path)
    else:
        _write_npz(groups, path)


def _metadata(groups: Dict[str, Dict[str, Signal]]) -> dict:
    from .. import __version__
    return {"schema": TIMESERIES_SCHEMA, "version": __version__,
            "groups": {g: {name: {"columns": list(s.columns), "units": list(s.units),
                                  "description": s.description}
                           for name, s in signals.items()} for g, signals in groups.items()}}


def _write_npz(groups: Dict[str, Dict[str, Signal]], path: str) -> None:
    arrays = {}
    for g, signals in groups.items():
        for name, s in signals.items():
            arrays[f"{g}/{name}"] = s.values
            arrays[f"{g}/{name}/time"] = s.times
    arrays["metadata"] = np.array(json.dumps(_metadata(groups)))
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)


def _write_csv(groups: Dict[str, Dict[str, Signal]], path: str) -> None:
    header = {}  # every signal's columns, in first-seen order, as "signal.column [unit]"
    for signals in groups.values():
        for name, s in signals.items():
            for c, u in zip(s.columns, s.units):
                header.setdefault(f"{name}.{c} [{u}]", None)
    names = list(header)
    column = {name: j for j, name in enumerate(names)}
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["configuration", "scenario", "time [s]"] + names)
        for g, signals in groups.items():
            configuration, scenario = g.split("/", 1)
            # One row per time of any signal (to the microsecond: the rates are multiples).
            times = np.unique(np.round(np.concatenate([s.times for s in signals.values()]), 6))
            cells = np.full((len(times), len(names)), "", dtype=object)
            for name, s in signals.items():
                rows = np.searchsorted(times, np.round(s.times, 6))
                for j, (c, u) in enumerate(zip(s.columns, s.units)):
                    cells[rows, column[f"{name}.{c} [{u}]"]] = [repr(float(v))
                                                                 for v in s.values[:, j]]
            for t, row in zip(times, cells):
                writer.writerow([configuration, scenario, repr(float(t))] + list(row))


def read_timeseries(path: str) -> Dict[str, Dict[str, Signal]]:
    """{group: {signal: Signal}} from a file :func:`write_timeseries` wrote (npz or CSV)."""
    if str(path).lower().endswith(".csv"):
        return _read_csv(path)
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
        if meta.get("schema") != TIMESERIES_SCHEMA:
            raise ValueError(f"{path}: not a {TIMESERIES_SCHEMA} file")
        return {g: {name: Signal(data[f"{g}/{name}/time"], data[f"{g}/{name}"],
                                 tuple(info["columns"]), tuple(info["units"]),
                                 info["description"])
                    for name, info in signals.items()}
                for g, signals in meta["groups"].items()}


def _read_csv(path: str) -> Dict[str, Dict[str, Signal]]:
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    if header[:3] != ["configuration", "scenario", "time [s]"]:
        raise ValueError(f"{path}: not a timeseries table (its first columns are {header[:3]})")
    columns: Dict[str, List[Tuple[int, str, str]]] = {}
    for j, head in enumerate(header[3:], start=3):
        key, unit = head.rsplit(" [", 1)
        name, column = key.split(".", 1)
        columns.setdefault(name, []).append((j, column, unit.rstrip("]")))
    out: Dict[str, Dict[str, Signal]] = {}
    by_group: Dict[str, list] = {}
    for row in rows:
        by_group.setdefault(f"{row[0]}/{row[1]}", []).append(row)
    for g, group in by_group.items():
        times = np.array([float(r[2]) for r in group])
        out[g] = {}
        for name, cols in columns.items():
            present = [i for i, r in enumerate(group) if r[cols[0][0]] != ""]
            if not present:
                continue
            values = np.array([[float(group[i][j]) for j, _, _ in cols] for i in present])
            _, _, description = _layout(name, len(cols))
            out[g][name] = Signal(times[present], values, tuple(c for _, c, _ in cols),
                                  tuple(u for _, _, u in cols), description)
    return out
