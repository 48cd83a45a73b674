"""The numbers a flight is scored with, each declared once, and :func:`run_metrics`.

A :class:`Metric` says what a number is (name, unit, meaning), whether a campaign keeps it
as a column of its results table (and how that column's value comes from the flight's
numbers), and what the campaign summary makes of it. The campaign table's columns
(:mod:`drake_mlmpc.campaign.table`), each campaign row (:func:`~drake_mlmpc.campaign.execution.execute_run`),
the summary's means and intervals (:func:`~drake_mlmpc.campaign.statistics.summarize`), the
run table's headers (:func:`~drake_mlmpc.report.tables.format_table`) and the glossary
every ``--help`` prints (:mod:`drake_mlmpc.report.glossary`) all read these
declarations; adding a metric is computing it in :func:`run_metrics` and one
:func:`register` call::

    register(Metric("hover_error", "m", "mean |p - p_r| while hovering", summary="mean_ci"))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Dict, Mapping, Optional, Tuple

import numpy as np

from ..core.registry import Registry
from ..model.obstacles import is_contact

if TYPE_CHECKING:  # annotations only: a metric's declaration needs no simulator
    from ..scenario.scenario import Scenario
    from .simulation import RunResult

#: The start-up window of ``startup_error``: the first plans predict with the prior [s].
STARTUP = 2.0

#: What ``settled_error`` leaves out: Neural-Fly's metric is the mean error after the
#: first 10 s of a flight [s].
SETTLE = 10.0

#: What the summary makes of a metric: "mean_ci", the mean over a cell's runs with its 95 %
#: bootstrap interval (``<name>_mean``, ``_lo``, ``_hi``); "" nothing of its own.
SUMMARIES = ("", "mean_ci")


@dataclass(frozen=True)
class Metric:
    """A number a flight (or a campaign's run) is scored with, declared once.

    Fields:
        name: the key in :func:`run_metrics`' result (a pattern such as
            ``min_clearance_<i>`` for a family of keys).
        unit: "m", "m/s", "N", "s", "ms", "-", "count" or "text".
        meaning: one line, for the glossary and ``--help``.
        column: whether it is a column of a campaign's results table (False: a number
            the run table shows only).
        value: its campaign-row value from :func:`run_metrics`' dict (default: the dict's
            entry of that name, NaN when the flight gives none).
        label: its header in the run table of ``drake-mlmpc run`` ("" for the second table).
        summary: what the campaign summary makes of it (see :data:`SUMMARIES`).
        source: "run" (:func:`run_metrics` gives it) or "campaign" (the campaign's row adds
            it: the files flown, the run's wall time).
        machine: whether it depends on the machine rather than on the run's inputs.
    """

    name: str
    unit: str
    meaning: str
    column: bool = True
    value: Optional[Callable[[Mapping], object]] = None
    label: str = ""
    summary: str = ""
    source: str = "run"
    machine: bool = False

    def __post_init__(self):
        if self.unit not in ("m", "m/s", "N", "s", "ms", "-", "count", "text"):
            raise ValueError(f"metric {self.name!r}: unknown unit {self.unit!r}")
        if self.summary not in SUMMARIES:
            raise ValueError(f"metric {self.name!r}: summary must be one of {SUMMARIES}, got "
                             f"{self.summary!r}")
        if self.source not in ("run", "campaign"):
            raise ValueError(f"metric {self.name!r}: source must be 'run' or 'campaign', got "
                             f"{self.source!r}")

    @property
    def text(self) -> bool:
        """Whether its values are text."""
        return self.unit == "text"

    def meaning_with_unit(self) -> str:
        """The meaning, with the unit in brackets where it has one."""
        unit = "" if self.unit in ("text", "count", "-") else f" [{self.unit}]"
        return self.meaning + unit

    def row_value(self, metrics: Mapping):
        """Its campaign-row value from a flight's :func:`run_metrics`."""
        if self.value is not None:
            return self.value(metrics)
        return metrics.get(self.name, float("nan"))


#: The one list of metrics, in the order of the campaign table's columns.
REGISTRY: Registry[Metric] = Registry("metric", Metric)
register, names, get = REGISTRY.register, REGISTRY.names, REGISTRY.get


def campaign_columns() -> Tuple[str, ...]:
    """The campaign results table's metric columns, in declaration order."""
    return tuple(m.name for m in REGISTRY.entries() if m.column)


def _clearances(metrics: Mapping) -> list:
    return [metrics[k] for k in metrics if k.startswith("min_clearance_")]


def _min_clearance(metrics: Mapping) -> float:
    clearances = _clearances(metrics)
    return min(clearances) if clearances else float("nan")


def _contacts(metrics: Mapping) -> int:
    return int(sum(is_contact(c) for c in _clearances(metrics)))


def _coverage(metrics: Mapping) -> float:
    return (1.0 - metrics["tube_violation_fraction"] if "tube_violation_fraction" in metrics
            else float("nan"))


def _tube_metrics():
    """Each tube's two numbers (the heuristic tube's and the calibrated one's)."""
    for tube in ("heuristic", "calibrated"):
        yield Metric(f"{tube}_tube_exceeded", "-", f"1 if the run's score left the {tube} "
                     "tube (calibrated: the score it was calibrated on; heuristic: any plan "
                     "error), else 0")
        yield Metric(f"{tube}_tube_width", "m", f"the {tube} tube's mean radius at the "
                     "horizon's end")


for _metric in (
    Metric("rmse", "m", "root-mean-square position error |p - p_r| to the reference over the "
           "flight", label="RMSE m", summary="mean_ci"),
    Metric("max_error", "m", "largest position error to the reference", label="max m",
           summary="mean_ci"),
    Metric("final_error", "m", "mean position error over the last second", label="final m"),
    Metric("startup_error", "m", "largest position error to the reference in the first 2 s: "
           "the first plans are solved with the estimator's prior", summary="mean_ci"),
    Metric("settled_error", "m", "mean position error |p - p_r| after the first 10 s "
           "(Neural-Fly's tracking metric; empty for a flight of 10 s or less)",
           summary="mean_ci"),
    Metric("force_error", "N", "root-mean-square |f - phi a_hat| of the estimator's "
           "disturbance estimate against the true force, from 2 s on (empty: no estimator)",
           label="force err N", summary="mean_ci"),
    Metric("min_clearance", "m", "the body's closest approach to any obstacle (the least "
           "min_clearance_<i>)", value=_min_clearance),
    Metric("obstacle_contacts", "count", "obstacles the vehicle's body touched (a "
           "min_clearance_<i> below zero)", value=_contacts),
    Metric("bound_coverage", "-", "1 - tube_violation_fraction (empty: no tube)",
           value=_coverage),
    Metric("fallbacks", "count", "solves that failed or were discarded: the shifted "
           "previous plan was flown", label="fallbacks"),
    Metric("overruns", "count", "re-planning instants skipped while a (modelled) delayed "
           "solve was in flight", label="overruns", value=lambda m: m.get("overruns", 0)),
    Metric("saturated_samples", "count", "100 Hz samples at which the attitude loop's output "
           "was clipped to the actuator limits (shown when not zero)",
           value=lambda m: m.get("saturated_samples", 0)),
    Metric("skipped_estimator_updates", "count", "estimator samples skipped for non-finite "
           "inputs (shown when not zero)"),
    Metric("solves", "count", "the planner's solves"),
    Metric("solve_time_median_ms", "ms", "median wall time of the planner's solves "
           "(machine-dependent)", label="solve ms", machine=True),
    Metric("solve_time_p90_ms", "ms", "90th percentile of the solve times", column=False,
           label="p90 ms", machine=True),
    Metric("wall_time", "s", "the run's wall time, building and scoring included "
           "(machine-dependent)", source="campaign", machine=True),
    Metric("realtime_factor", "-", "real-time factor: simulated time / wall time "
           "(machine-dependent)", label="RTF", machine=True),
    Metric("model", "text", "the model file flown (empty: the shipped one)",
           source="campaign"),
    Metric("metric", "text", "the metric file flown (empty: the shipped one)",
           source="campaign"),
    Metric("time_to_goal", "s", "first time within 0.1 m of a transit's goal (n/a: never)"),
    Metric("tube", "text", "the tube the planner flew (heuristic, calibrated, none)",
           value=lambda m: m.get("tube", "")),
    *_tube_metrics(),
    Metric("plan_errors", "text", "the run's largest plan errors m_0..m_N [m], the tube's "
           "calibration data"),
    Metric("plan_errors_cov", "text", "plan_errors per unit sigma_F (a tube that knows phi)"),
    Metric("flown_error", "m", "the run's flown-path score: the largest distance of the true "
           "position from the path of the plan whose constrained knots guard that instant, "
           "plus that path's sag into the inflated obstacles ('flown' tubes' score)"),
    Metric("flown_sag", "m", "the sag part of flown_error: how far the guarding path dipped "
           "inside the obstacles inflated as its knots were"),
    Metric("tube_clearance", "m", "least body clearance minus the tube margin flown at that "
           "instant, from 0.5 s on: within 0.02 m the inflated constraint binds"),
    Metric("path_length", "m", "length of the true position's path over the flight"),
    Metric("tube_note", "text", "why the planner flew the heuristic tube with tube: auto "
           "(the calibrated tube's scope did not cover the run); empty otherwise",
           value=lambda m: m.get("tube_note", "")),
    Metric("tube_violation_fraction", "-", "fraction of 100 Hz samples with |p - p_d| outside "
           "the tube the planner claims (configurations with a tube)", column=False),
    Metric("min_clearance_<i>", "m", "closest approach of the vehicle's body (a sphere of the "
           "collision radius about the true centre) to obstacle i's surface; below zero: a "
           "contact, marked COLLISION", column=False),
    Metric("final_height_error", "m", "a landing's mean |z - z_r| over the last second",
           column=False),
    Metric("touchdown_vertical_speed", "m/s", "a landing's vertical speed relative to the "
           "surface when the reference touches down", column=False),
):
    register(_metric)


def run_metrics(result: RunResult, scenario: Scenario, tube=None,
                tubes: Optional[Dict[str, object]] = None) -> Dict[str, object]:
    """The numbers reported for one run; with the planner's ``tube``, also the fraction of
    samples where the position error to the plan, |p - p_d|, left the tube e_bar(tau)
    at the time tau since the last replan.

    With a logged ``plan_positions`` signal: ``plan_errors``, the run's largest error m_k
    of every knot k = 0..N (:func:`~drake_mlmpc.tube.scores.run_plan_errors`, the tube's
    calibration data; ``plan_errors_cov`` the same per unit sigma_F when a tube knows phi),
    and for every tube in ``tubes`` (name -> tube): ``{name}_tube_exceeded`` (1 if any
    error of the run left it) and ``{name}_tube_width`` (its mean radius at the horizon's
    end [m])."""
    err = np.linalg.norm(result.states[:, 0:3] - result.references[:, 0:3], axis=1)
    last = result.times >= result.times[-1] - 1.0
    ms = 1000 * np.asarray(result.solve_times)
    start = result.times < STARTUP
    m = {"rmse": result.rmse, "max_error": result.max_error,
         "final_error": float(np.mean(err[last])),
         "startup_error": float(err[start].max()) if start.any() else float("nan"),
         "settled_error": (float(np.mean(err[result.times > SETTLE]))
                           if result.times[-1] > SETTLE else float("nan")),
         "solve_time_median_ms": float(np.median(ms)) if len(ms) else float("nan"),
         "solve_time_p90_ms": float(np.percentile(ms, 90)) if len(ms) else float("nan"),
         "fallbacks": int(result.failures), "solves": int(result.solves),
         "realtime_factor": float(result.realtime_factor)}
    if result.estimate is not None and (~start).any():
        miss = result.true_force[~start] - result.estimate[~start]
        m["force_error"] = float(np.sqrt(np.mean(np.sum(miss ** 2, axis=1))))
    for name in ("overruns", "skipped_estimator_updates", "saturated_samples"):
        if name in result.counters:
            m[name] = int(result.counters[name])
    if scenario.is_landing:
        motion = scenario.reference
        dz = result.states[:, 2] - result.references[:, 2]
        m["final_height_error"] = float(np.mean(np.abs(dz[last])))
        t_touch = (motion.start_height - motion.final_height) / max(motion.descent_rate, 1e-9)
        k = min(int(np.searchsorted(result.times, t_touch)), len(result.times) - 1)
        surface_vz = motion.surface(result.times[k])[0, 5]
        m["touchdown_vertical_speed"] = float(result.states[k, 5] - surface_vz)
    goal = getattr(scenario.reference, "goal", None)
    if goal is not None:  # a transit: the first time within 0.1 m of the goal [s]
        near = np.linalg.norm(result.states[:, 0:3] - np.asarray(goal), axis=1) < 0.1
        m["time_to_goal"] = float(result.times[np.argmax(near)]) if near.any() else float("nan")
    positions = result.states[:, 0:3]  # the true state's, not the measured one
    m["path_length"] = float(np.linalg.norm(np.diff(positions, axis=0), axis=1).sum())
    if scenario.obstacles:
        body = scenario.simulated_quadrotor.body_radius
        for i, o in enumerate(scenario.obstacles):
            m[f"min_clearance_{i}"] = float(o.clearance(positions, body).min())
    if tube is not None and "desired_state" in result.signals:
        h = int(round(np.sqrt(result.signals["covariance"].shape[1])))
        tau = np.mod(result.times, scenario.mpc.period)
        radius = np.array([tube(np.array([t]), a, P.reshape(h, h))[0] for t, a, P in zip(
            tau, result.signals["adaptation"], result.signals["covariance"])])
        off = np.linalg.norm(result.states[:, 0:3] - result.signals["desired_state"][:, 0:3], axis=1)
        m["tube_violation_fraction"] = float(np.mean(off > radius))
    if "plan_positions" in result.signals and "desired_state" in result.signals:
        # Imported here: the tube's scores bring scipy.stats, which a run without a logged
        # plan never needs.
        from ..tube.calibrated import plan_error_metrics
        m.update(plan_error_metrics(result, scenario, tubes or {}))
        if tubes:
            m["tube"] = next((name for name, t in tubes.items() if t is tube),
                             "none" if tube is None else "other")
    return m


