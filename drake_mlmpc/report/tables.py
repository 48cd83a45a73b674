"""What a run reports: the tables printed on stdout, the results JSON and the exports.

:func:`format_table` prints the runs within 100 columns (each column explained in
:mod:`drake_mlmpc.report.glossary`), :func:`results_json` / :func:`write_json` the stable JSON
layout :data:`JSON_SCHEMA`, whose ``scenario_data`` loads back with
:func:`~drake_mlmpc.scenario.files.scenario_from_dict`.
"""

from __future__ import annotations

import json as _json
import math
import textwrap
from typing import List, Optional

import numpy as np

from ..core.files import write_text
from ..flight.metrics import REGISTRY as METRICS
from ..flight.runner import Run
from ..model.obstacles import is_contact
from ..scenario.files import scenario_to_dict

#: Identifier of the JSON layout written by :func:`results_json`; bump on any change.
JSON_SCHEMA = "drake-mlmpc/run/6"
#: The keys every run carries in the JSON (landing and obstacle runs add their own, and
#: a configuration whose planner claims a tube adds ``tube_violation_fraction``).
RUN_KEYS = ("configuration", "scenario", "rmse", "max_error", "final_error", "startup_error",
            "settled_error",
            "solve_time_median_ms", "solve_time_p90_ms", "fallbacks", "solves",
            "realtime_factor", "overruns", "saturated_samples", "skipped_estimator_updates",
            "path_length")


def results_json(runs: List[Run], experiment: str, backend: str) -> dict:
    """The results in the stable layout of :data:`JSON_SCHEMA`: the package version, and per
    run its metrics (non-finite numbers as null), its wall time [s] and the whole scenario
    it flew as data (:func:`~drake_mlmpc.scenario.files.scenario_to_dict`, portable: it
    loads back with :func:`~drake_mlmpc.scenario.files.scenario_from_dict`)."""
    from .. import __version__
    return {"schema": JSON_SCHEMA, "version": __version__, "experiment": experiment,
            "backend": backend,
            "runs": [{"configuration": r.configuration, "scenario": r.scenario.name,
                      **{k: _jsonable(v) for k, v in r.metrics.items()},
                      "wall_time_s": float(r.result.wall_time),
                      "scenario_data": scenario_to_dict(r.scenario, portable=True)}
                     for r in runs]}


def _jsonable(value):
    """``value`` with tuples as lists, numpy numbers as Python ones, inf and NaN as None."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    return value


def write_json(runs: List[Run], path: str, experiment: str, backend: str) -> None:
    """Writes :func:`results_json` to ``path`` atomically."""
    write_text(path, _json.dumps(results_json(runs, experiment, backend), indent=2,
                                 sort_keys=True))


def write_outputs(runs: List[Run], experiment: str, backend: str, json: Optional[str] = None,
                  scenarios: Optional[str] = None, timeseries: Optional[str] = None) -> List[str]:
    """Writes what a run was asked to save: the results JSON to ``json``, each scenario as
    flown to ``scenarios`` (YAML, :func:`~drake_mlmpc.scenario.files.save_scenarios`) and
    every logged signal to ``timeseries`` (:func:`~drake_mlmpc.report.timeseries.write_timeseries`);
    returns the paths written."""
    written = []
    if json:
        write_json(runs, json, experiment, backend)
        written.append(json)
    if scenarios:
        from ..scenario.files import save_scenarios
        save_scenarios(list({r.scenario.name: r.scenario for r in runs}.values()), scenarios)
        written.append(scenarios)
    if timeseries:
        from .timeseries import write_timeseries
        write_timeseries(runs, timeseries)
        written.append(timeseries)
    return written


#: Width the run tables keep within [characters].
TABLE_WIDTH = 100
#: Counters the second table shows only when they are not zero.
QUIET_WHEN_ZERO = ("saturated_samples", "skipped_estimator_updates")
#: The main run table's metrics, each with its cell's width and digits (None: a count);
#: their headers are their declarations' labels (:mod:`drake_mlmpc.flight.metrics`). Every
#: other number follows in the second table.
TABLE_CELLS = (("rmse", 8, 4), ("max_error", 7, 3), ("final_error", 8, 4),
               ("solve_time_median_ms", 9, 1), ("solve_time_p90_ms", 8, 1),
               ("fallbacks", 10, None), ("overruns", 9, None), ("realtime_factor", 7, 2))
TABLE_KEYS = tuple(key for key, _, _ in TABLE_CELLS)
#: What a cell holds for a number that is not finite (no solves, nothing to score).
NOT_A_NUMBER = "n/a"


def number_cell(value: float, width: int, digits: int, missing: str = NOT_A_NUMBER) -> str:
    """``value`` right-aligned in ``width`` with ``digits`` decimals; ``missing`` (default
    "n/a") when it is not finite. Every table of the project prints its numbers with it."""
    value = float(value)
    return f"{value:>{width}.{digits}f}" if math.isfinite(value) else f"{missing:>{width}}"


#: Units of the vehicle parameters a true vehicle's note names.
VEHICLE_UNITS = {"mass": "kg", "inertia": "kg m^2", "arm_length": "m", "rotor_radius": "m",
                 "min_thrust": "N", "max_thrust": "N", "max_torque": "N m",
                 "collision_radius": "m", "gravity": "m/s^2"}


def _parameter(value) -> str:
    """A vehicle parameter as text: a number with ``:g``, a vector as "(a, b, c)", a
    diagonal matrix as its diagonal."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 2 and np.array_equal(array, np.diag(np.diag(array))):
        array = np.diag(array)
    if array.ndim == 0:
        return f"{float(array):g}"
    return "(" + ", ".join(f"{v:g}" for v in array.ravel()) + ")"


def true_vehicle_note(scenario) -> Optional[str]:
    """A line saying that ``scenario`` simulates a vehicle other than the one its
    controllers believe (``true_quadrotor``), naming every parameter that differs with
    its believed value, e.g. "true vehicle: scenario heavy flies a vehicle of mass 1.2 kg
    (believed 1 kg)"; None when the two are one."""
    true = getattr(scenario, "true_quadrotor", None)
    believed = getattr(scenario, "quadrotor", None)
    if true is None or believed is None or true == believed:
        return None
    from dataclasses import fields

    def value(params, name: str) -> str:
        v = getattr(params, name)
        return "None" if v is None else f"{_parameter(v)} {VEHICLE_UNITS.get(name, '')}".rstrip()

    differ = [f"{f.name} {value(true, f.name)} (believed {value(believed, f.name)})"
              for f in fields(true) if getattr(true, f.name) != getattr(believed, f.name)]
    return f"true vehicle: scenario {scenario.name} flies a vehicle of {', '.join(differ)}"


def format_table(runs: List[Run]) -> str:
    """The runs as tables within :data:`TABLE_WIDTH` columns: tracking errors [m], the
    planner's solve times [ms], fallbacks, overruns and the real-time factor; every further
    number (what landings, obstacles and tubes add; saturated samples and skipped estimator
    updates when there are any) follows in a second table, one row per run and metric. A
    number that is not finite reads "n/a"; an obstacle clearance below zero (the vehicle's
    body touching the obstacle) is marked "COLLISION" and listed below the tables, and a
    run whose calibrated tube was out of scope says so below them, as does a scenario
    whose true vehicle (``true_quadrotor``) differs from the believed one
    (:func:`true_vehicle_note`: its name stays the same, the table's numbers are of the
    vehicle simulated)."""
    head = f"{'configuration':<14}{'scenario':<18}" + "".join(
        f"{METRICS.get(key).label:>{width}}" for key, width, _ in TABLE_CELLS)
    lines = [head]
    for r in runs:
        m = r.metrics
        lines.append(f"{r.configuration[:13]:<14}{r.scenario.name[:17]:<18}" + "".join(
            f"{m[key]:>{width}d}" if digits is None else number_cell(m[key], width, digits)
            for key, width, digits in TABLE_CELLS))
    extra = [(r, k, v) for r in runs for k, v in sorted(r.metrics.items())
             if k not in TABLE_KEYS and k != "solves" and isinstance(v, (int, float, np.number))
             and not (k in QUIET_WHEN_ZERO and v == 0)]
    collisions = []
    if extra:
        lines += ["", f"{'configuration':<14}{'scenario':<18}{'metric':<40}{'value':>12}"]
        for r, k, v in extra:
            line = (f"{r.configuration[:13]:<14}{r.scenario.name[:17]:<18}{k[:39]:<40}"
                    f"{number_cell(v, 12, 4)}")
            if k.startswith("min_clearance_") and is_contact(float(v)):
                line += "  COLLISION"
                collisions.append(f"collision: {r.configuration} on {r.scenario.name}: its "
                                  f"body entered obstacle {k.rsplit('_', 1)[1]} "
                                  f"({-float(v):.3f} m deep)")
            lines.append(line)
    notes = [f"tube: {r.configuration} on {r.scenario.name}: {r.metrics['tube_note']}"
             for r in runs if r.metrics.get("tube_note")]
    # One note per scenario flown (several configurations share it), wrapped to the width.
    flown = dict.fromkeys(true_vehicle_note(r.scenario) for r in runs)
    vehicles = [wrapped for note in flown if note
                for wrapped in textwrap.wrap(note, TABLE_WIDTH, subsequent_indent="  ")]
    if vehicles or collisions or notes:
        lines += [""] + vehicles + collisions + notes
    return "\n".join(lines)
