"""The one runner: ``drake-mlmpc run figure8|landing|obstacles``, campaigns and benchmarks.

:func:`fly` builds a configuration of the registry (:mod:`drake_mlmpc.configurations`)
for a scenario, simulates it and scores it. An experiment is a list of scenarios flown
by each requested configuration (:func:`run_experiment`); the results go to a table on
stdout, optionally to JSON (a stable schema, see :data:`JSON_SCHEMA`), PNG plots and a
standalone Meshcat HTML replay.
"""

from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, replace
from typing import Dict, List, Optional, Sequence

import numpy as np

from .configurations import get as get_configuration
from .configurations import names as configuration_names
from .scenarios import Scenario, figure8, landing_on, obstacle_course
from .simulation import RunResult, simulate

#: Identifier of the JSON layout written by :func:`results_json`; bump on any change.
JSON_SCHEMA = "drake-mlmpc/run/3"
#: The keys every run carries in the JSON (landing and obstacle runs add their own, and
#: a configuration whose planner claims a tube adds ``tube_violation_fraction``).
RUN_KEYS = ("configuration", "scenario", "rmse", "max_error", "final_error",
            "solve_time_median_ms", "solve_time_p90_ms", "fallbacks", "solves",
            "realtime_factor", "overruns", "saturated_samples", "skipped_estimator_updates")
EXPERIMENTS = ("figure8", "landing", "obstacles")


def experiment_scenarios(name: str, backend: str = "ipopt",
                         duration: Optional[float] = None) -> List[Scenario]:
    """The scenarios of an experiment, with the planner back end set."""
    if name == "figure8":
        scenarios = [figure8(12.0, duration=16.0)]
    elif name == "landing":
        scenarios = [landing_on("ground"), landing_on("platform")]
    elif name == "obstacles":
        scenarios = [obstacle_course(12.0)]
    else:
        raise ValueError(f"unknown experiment {name!r}; choose from {EXPERIMENTS}")
    return [with_backend(s, backend, duration) for s in scenarios]


def with_backend(scenario: Scenario, backend: str, duration: Optional[float] = None) -> Scenario:
    """``scenario`` with the planner back end set (RTI re-plans at 50 Hz) and, if given,
    the flight time."""
    mpc = replace(scenario.mpc, backend=backend)
    if backend == "rti":
        mpc = replace(mpc, period=0.02)
    return replace(scenario, mpc=mpc, duration=duration or scenario.duration)


@dataclass(frozen=True)
class Run:
    """One flight: the configuration's name, the scenario, what the simulation produced
    and the numbers :func:`run_metrics` scored it with."""

    configuration: str
    scenario: Scenario
    result: RunResult
    metrics: Dict[str, float]


def load_artefacts(model: Optional[str] = None, metric_file: Optional[str] = None,
                   basis=None, metric=None):
    """(basis, metric): the given ``basis`` and ``metric`` objects, else read from the
    files ``model`` and ``metric_file`` (None: the shipped ones); a file that cannot be
    used raises ModelFileError or MetricFileError naming it."""
    from .ccm import load_metric
    from .learning import load_model
    return (load_model(model) if basis is None else basis,
            load_metric(metric_file) if metric is None else metric)


def build(configuration: str, scenario: Scenario, meshcat=None, basis=None, metric=None,
          disturbance=None):
    """The diagram of the registered ``configuration`` (e.g. "nominal", "ml-cbac",
    "ml-mpc") for ``scenario``; ``disturbance``: a callable scenario -> LeafSystem in place
    of the built-in disturbance source."""
    return get_configuration(configuration).build(scenario, meshcat=meshcat, basis=basis,
                                                  metric=metric, disturbance=disturbance)


def fly(configuration: str, scenario: Scenario, basis=None, metric=None, meshcat=None,
        disturbance=None, progress: bool = False) -> Run:
    """Builds ``configuration`` for ``scenario``, simulates it (recording into ``meshcat``
    if given) and scores it (:func:`run_metrics`, with the planner's tube)."""
    built = build(configuration, scenario, meshcat, basis, metric, disturbance)
    result = simulate(built, meshcat=meshcat, progress=progress)
    return Run(configuration, scenario, result,
               run_metrics(result, scenario, built.tube, getattr(built, "tubes", None)))


def run_metrics(result: RunResult, scenario: Scenario, tube=None,
                tubes: Optional[Dict[str, object]] = None) -> Dict[str, object]:
    """The numbers reported for one run; with the planner's ``tube``, also the fraction of
    samples where the position error to the plan, |p - p_d|, left the tube e_bar(tau)
    at the time tau since the last replan.

    With a logged ``plan_positions`` signal: ``plan_errors``, the run's largest error m_k
    of every knot k = 0..N (:func:`~drake_mlmpc.conformal.run_plan_errors`, the tube's
    calibration data; ``plan_errors_cov`` the same per unit sigma_F when a tube knows phi),
    and for every tube in ``tubes`` (name -> tube): ``{name}_tube_exceeded`` (1 if any
    error of the run left it) and ``{name}_tube_width`` (its mean radius at the horizon's
    end [m])."""
    err = np.linalg.norm(result.states[:, 0:3] - result.references[:, 0:3], axis=1)
    last = result.times >= result.times[-1] - 1.0
    ms = 1000 * np.asarray(result.solve_times)
    m = {"rmse": result.rmse, "max_error": result.max_error,
         "final_error": float(np.mean(err[last])),
         "solve_time_median_ms": float(np.median(ms)) if len(ms) else float("nan"),
         "solve_time_p90_ms": float(np.percentile(ms, 90)) if len(ms) else float("nan"),
         "fallbacks": int(result.failures), "solves": int(result.solves),
         "realtime_factor": float(result.realtime_factor)}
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
    if scenario.obstacles:
        for i, o in enumerate(scenario.obstacles):
            m[f"min_clearance_{i}"] = float(o.clearance(result.states[:, 0:3]).min())
    if tube is not None and "desired_state" in result.signals:
        h = int(round(np.sqrt(result.signals["covariance"].shape[1])))
        tau = np.mod(result.times, scenario.mpc.period)
        radius = np.array([tube(np.array([t]), a, P.reshape(h, h))[0] for t, a, P in zip(
            tau, result.signals["adaptation"], result.signals["covariance"])])
        off = np.linalg.norm(result.states[:, 0:3] - result.signals["desired_state"][:, 0:3], axis=1)
        m["tube_violation_fraction"] = float(np.mean(off > radius))
    if "plan_positions" in result.signals and "desired_state" in result.signals:
        m.update(plan_error_metrics(result, scenario, tubes or {}))
        if tubes:
            m["tube"] = next((name for name, t in tubes.items() if t is tube),
                             "none" if tube is None else "other")
    return m


def plan_error_metrics(result: RunResult, scenario: Scenario,
                       tubes: Dict[str, object]) -> Dict[str, object]:
    """The tube metrics of :func:`run_metrics` (see there)."""
    from .conformal import WARMUP, force_std, format_errors, scored_errors
    sig = result.signals
    dt, period = scenario.mpc.time_step, scenario.mpc.period
    scored = scored_errors(result.times, result.states[:, 0:3], sig["desired_state"],
                           sig["plan_positions"], dt)
    out: Dict[str, object] = {"plan_errors": format_errors(scored.largest())}
    if "covariance" not in sig or "adaptation" not in sig:
        return out
    late = result.times >= WARMUP - 1e-9
    h = int(round(np.sqrt(sig["covariance"].shape[1])))
    Ps, a_hats = sig["covariance"][late].reshape(-1, h, h), sig["adaptation"][late]
    phi = next((t.phi_hover for t in tubes.values()
                if getattr(t, "phi_hover", None) is not None), None)
    if phi is not None:
        sigma = np.array([force_std(phi, P) for P in Ps])
        out["plan_errors_cov"] = format_errors(scored.largest(sigma))
    at_start = np.clip(np.searchsorted(scored.times, scored.starts - 1e-9), 0,
                       len(scored.times) - 1)
    offsets = dt * np.arange(scored.errors.shape[1])
    tau = np.mod(scored.times, period)
    errors = scored.errors[:, 1:]
    for name, t in tubes.items():
        radii = np.array([t(offsets, a_hats[i], Ps[i]) for i in at_start]
                         ).reshape(len(at_start), len(offsets))
        beyond = bool(np.any((errors > radii[:, 1:]) & np.isfinite(errors)))
        r0 = np.array([t(np.array([tt]), a, P)[0] for tt, a, P in zip(tau, a_hats, Ps)])
        beyond = beyond or bool(np.any(scored.within > r0))
        out[f"{name}_tube_exceeded"] = int(beyond)
        out[f"{name}_tube_width"] = float(np.mean(radii[:, -1])) if len(radii) else float("nan")
    return out


def run_experiment(name: str, configurations: Optional[Sequence[str]] = None,
                   backend: str = "ipopt", html: Optional[str] = None,
                   plots: Optional[str] = None, progress: bool = True,
                   duration: Optional[float] = None,
                   scenarios: Optional[Sequence[Scenario]] = None, basis=None, metric=None,
                   disturbance=None) -> List[Run]:
    """Flies every scenario of ``name`` with every configuration (default: all registered),
    with the same learned model and metric throughout, as in the paper (``basis``,
    ``metric``; None: the shipped ones). ``html``: write the replay of the first scenario
    there, every configuration's vehicle in its colour (each under its own path, which
    Meshcat's controls show and hide); ``plots``: a folder for the PNGs.
    ``scenarios``: fly these (e.g. from a scenario file) instead of the experiment's,
    with ``backend`` applied; ``disturbance``: as in :func:`build`."""
    configurations = configuration_names() if configurations is None else tuple(configurations)
    for c in configurations:
        get_configuration(c)  # an unknown name fails before any flight
    basis, metric = load_artefacts(basis=basis, metric=metric)
    if scenarios is None:
        scenarios = experiment_scenarios(name, backend, duration)
    else:
        scenarios = [with_backend(s, backend, duration) for s in scenarios]
    meshcat = None
    if html is not None:
        from pydrake.geometry import Meshcat
        meshcat = Meshcat()
    runs = []
    for si, scenario in enumerate(scenarios):
        for ci, config in enumerate(configurations):
            # Every configuration of the first scenario goes into the one replay, each vehicle
            # under its own path (visualizer/<configuration>) in its registry colour.
            record = meshcat is not None and si == 0
            named = replace(scenario, name=f"{config}:{scenario.name}")
            run = fly(config, named, basis, metric, meshcat if record else None, disturbance,
                      progress)
            runs.append(replace(run, scenario=scenario))
            if record:
                meshcat.Delete(f"/drake/mlmpc/{config}/plan")  # the last plan's static line
        if meshcat is not None and si == 0:
            from .outputs import write_text
            write_text(html, meshcat.StaticHtml())
    if plots is not None:
        write_plots(runs, plots, name)
    return runs


def results_json(runs: List[Run], experiment: str, backend: str) -> dict:
    """The results in the stable layout of :data:`JSON_SCHEMA`: the package version, and per
    run its metrics, its wall time [s] and the whole scenario it flew as data (non-finite
    numbers as null)."""
    from . import __version__
    return {"schema": JSON_SCHEMA, "version": __version__, "experiment": experiment,
            "backend": backend,
            "runs": [{"configuration": r.configuration, "scenario": r.scenario.name,
                      **{k: _jsonable(v) for k, v in r.metrics.items()},
                      "wall_time_s": float(r.result.wall_time),
                      "scenario_data": _jsonable(dataclasses.asdict(r.scenario))}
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


#: Width the run tables keep within [characters].
TABLE_WIDTH = 100
#: Counters the second table shows only when they are not zero.
QUIET_WHEN_ZERO = ("saturated_samples", "skipped_estimator_updates")
#: The metrics of the main run table; every other number follows in the second table.
TABLE_KEYS = ("rmse", "max_error", "final_error", "solve_time_median_ms", "solve_time_p90_ms",
              "fallbacks", "overruns", "realtime_factor")


def format_table(runs: List[Run]) -> str:
    """The runs as tables within :data:`TABLE_WIDTH` columns: tracking errors [m], the
    planner's solve times [ms], fallbacks, overruns and the real-time factor; every further
    number (what landings, obstacles and tubes add; saturated samples and skipped estimator
    updates when there are any) follows in a second table, one row per run and metric."""
    head = (f"{'configuration':<14}{'scenario':<18}{'RMSE m':>8}{'max m':>7}{'final m':>8}"
            f"{'solve ms':>9}{'p90 ms':>8}{'fallbacks':>10}{'overruns':>9}{'RTF':>7}")
    lines = [head]
    for r in runs:
        m = r.metrics
        lines.append(f"{r.configuration[:13]:<14}{r.scenario.name[:17]:<18}{m['rmse']:>8.4f}"
                     f"{m['max_error']:>7.3f}{m['final_error']:>8.4f}"
                     f"{m['solve_time_median_ms']:>9.1f}{m['solve_time_p90_ms']:>8.1f}"
                     f"{m['fallbacks']:>10d}{m['overruns']:>9d}{m['realtime_factor']:>7.2f}")
    extra = [(r, k, v) for r in runs for k, v in sorted(r.metrics.items())
             if k not in TABLE_KEYS and k != "solves" and isinstance(v, (int, float, np.number))
             and not (k in QUIET_WHEN_ZERO and v == 0)]
    if extra:
        lines += ["", f"{'configuration':<14}{'scenario':<18}{'metric':<40}{'value':>12}"]
        lines += [f"{r.configuration[:13]:<14}{r.scenario.name[:17]:<18}{k[:39]:<40}"
                  f"{float(v):>12.4f}" for r, k, v in extra]
    return "\n".join(lines)


def write_plots(runs: List[Run], folder: str, experiment: str) -> List[str]:
    """Three PNGs per scenario flown, ``{scenario}_path.png``, ``{scenario}_error.png`` and
    ``{scenario}_force.png``, drawn for what the scenario is (its reference and obstacles,
    not the experiment's name), each configuration in its registry colour:

    * path: a figure-8 in the x-z plane with, below, the deviation along y (the crosswind's
      direction) over time; a landing as height over the surface against time, with the
      surface; an obstacle course in the x-y plane with the obstacles and the wind;
    * error: the position error to the reference over time and, where the plan was logged,
      to the plan, with the radius of the tube the planner flew;
    * force: the true disturbance force and each estimate phi a_hat per axis [N] (left out
      when no configuration estimates it).

    ``experiment`` names the figures' titles."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(folder, exist_ok=True)
    groups: Dict[str, List[Run]] = {}
    for r in runs:
        groups.setdefault(r.scenario.name, []).append(r)
    paths = []
    for name, group in groups.items():
        scenario = group[0].scenario
        paths.append(_plot_path(plt, group, scenario, folder, f"{experiment}: {name}"))
        paths.append(_plot_error(plt, group, folder, f"{experiment}: {name}"))
        if any(r.result.estimate is not None for r in group):
            paths.append(_plot_force(plt, group, folder, f"{experiment}: {name}"))
    return paths


def _label(r: Run) -> str:
    return f"{r.configuration} (RMSE {r.metrics['rmse']:.3f} m)"


def _plot_path(plt, group: List[Run], scenario: Scenario, folder: str, title: str) -> str:
    first = group[0].result
    if scenario.is_landing:
        fig, ax = plt.subplots(figsize=(8, 4.5))
        surface = scenario.reference.surface(first.times)[:, 2]
        ax.plot(first.times, first.references[:, 2] - surface, "k--", lw=1,
                label="reference")
        ax.axhline(0.0, color="0.3", lw=3, label="surface")
        for r in group:
            s = scenario.reference.surface(r.result.times)[:, 2]
            ax.plot(r.result.times, r.result.states[:, 2] - s, color=colour(r.configuration),
                    label=_label(r))
        ax.set(xlabel="t [s]", ylabel="height over the surface [m]",
               title=f"{title}: height over the surface (reference dashed)")
        return _save(fig, ax, folder, f"{scenario.name}_path.png")
    if scenario.obstacles:
        import matplotlib.patches as patches
        fig, ax = plt.subplots(figsize=(8, 5))
        ax.plot(first.references[:, 0], first.references[:, 1], "k--", lw=1, label="reference")
        for o in scenario.obstacles:
            ax.add_patch(patches.Circle(o.centre[:2], o.radius, color="r", alpha=0.3))
        for r in group:
            ax.plot(r.result.states[:, 0], r.result.states[:, 1], color=colour(r.configuration),
                    label=_label(r))
        w = scenario.wind.speed * np.asarray(scenario.wind.unit_direction)
        if np.linalg.norm(w[:2]) > 0:
            x0, y0 = first.references[0, 0:2]
            ax.annotate("", xy=(x0 + 0.05 * w[0], y0 - 0.6 + 0.05 * w[1]), xytext=(x0, y0 - 0.6),
                        arrowprops=dict(arrowstyle="->", color="0.25", lw=2))
            ax.text(x0, y0 - 0.7, f"wind {scenario.wind.speed:g} m/s", color="0.25",
                    fontsize=8, va="top")
        ax.set(xlabel="x [m]", ylabel="y [m]",
               title=f"{title}: path seen from above (reference dashed)")
        ax.set_aspect("equal", adjustable="datalim")
        return _save(fig, ax, folder, f"{scenario.name}_path.png")
    fig, (ax, ax_y) = plt.subplots(2, 1, figsize=(8, 7), height_ratios=(2, 1))
    ax.plot(first.references[:, 0], first.references[:, 2], "k--", lw=1, label="reference")
    for r in group:
        ax.plot(r.result.states[:, 0], r.result.states[:, 2], color=colour(r.configuration),
                label=_label(r))
        ax_y.plot(r.result.times, r.result.states[:, 1] - r.result.references[:, 1],
                  color=colour(r.configuration))
    ax.set(xlabel="x [m]", ylabel="z [m]", title=f"{title}: path in the x-z plane "
           "(reference dashed)")
    ax.set_aspect("equal", adjustable="datalim")
    ax_y.axhline(0.0, color="k", lw=0.8, ls="--")
    ax_y.set(xlabel="t [s]", ylabel="y - y_r [m]",
             title="deviation along y, the crosswind's direction")
    ax_y.grid(True, alpha=0.3)
    return _save(fig, ax, folder, f"{scenario.name}_path.png")


def _plot_error(plt, group: List[Run], folder: str, title: str) -> str:
    plan_logged = any("desired_state" in r.result.signals for r in group)
    fig, axes = plt.subplots(2 if plan_logged else 1, 1, figsize=(8, 7 if plan_logged else 4),
                             squeeze=False)
    ax = axes[0, 0]
    for r in group:
        e = np.linalg.norm(r.result.states[:, 0:3] - r.result.references[:, 0:3], axis=1)
        ax.plot(r.result.times, e, color=colour(r.configuration), label=_label(r))
    ax.set(xlabel="t [s]", ylabel="|p - p_r| [m]", title=f"{title}: error to the reference")
    if plan_logged:
        ax_p = axes[1, 0]
        for r in group:
            d = r.result.signals.get("desired_state")
            if d is None:
                continue
            n = min(len(d), len(r.result.states))
            e = np.linalg.norm(r.result.states[:n, 0:3] - d[:n, 0:3], axis=1)
            ax_p.plot(r.result.times[:n], e, color=colour(r.configuration), label=r.configuration)
            flown = r.metrics.get("tube")
            width = r.metrics.get(f"{flown}_tube_width") if flown else None
            if width is not None and np.isfinite(width):
                ax_p.axhline(width, color=colour(r.configuration), ls=":", lw=1.5,
                             label=f"{r.configuration}: {flown} tube radius {width:.3f} m")
        ax_p.set(xlabel="t [s]", ylabel="|p - p_d| [m]",
                 title="error to the plan being flown (dotted: the tube radius it keeps)")
        ax_p.grid(True, alpha=0.3)
        if ax_p.get_lines():
            ax_p.legend(fontsize=7)
    return _save(fig, ax, folder, f"{group[0].scenario.name}_error.png")


def _plot_force(plt, group: List[Run], folder: str, title: str) -> str:
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    first = group[0].result
    for k, axis in enumerate("xyz"):
        ax = axes[k]
        if first.true_force is not None:
            ax.plot(first.times, first.true_force[:, k], "k", lw=2, alpha=0.5, label="true")
        for r in group:
            if r.result.estimate is not None:
                ax.plot(r.result.times, r.result.estimate[:, k], color=colour(r.configuration),
                        label=f"{r.configuration}: phi a_hat")
        ax.set(ylabel=f"f_{axis} [N]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"{title}: disturbance force, true and estimated")
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    return _save(fig, axes[0], folder, f"{group[0].scenario.name}_force.png")


def colour(configuration: str) -> str:
    """The configuration's colour in every plot and replay: its place in the registry."""
    from .configurations import colour_of
    return colour_of(configuration)


def _save(fig, ax, folder: str, name: str) -> str:
    import matplotlib.pyplot as plt
    ax.grid(True, alpha=0.3)
    if ax.get_lines():
        ax.legend(fontsize=7)
    from .outputs import atomic_path
    fig.tight_layout()
    path = os.path.join(folder, name)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def write_json(runs: List[Run], path: str, experiment: str, backend: str) -> None:
    """Writes :func:`results_json` to ``path`` atomically."""
    from .outputs import write_text
    write_text(path, json.dumps(results_json(runs, experiment, backend), indent=2,
                                sort_keys=True))
