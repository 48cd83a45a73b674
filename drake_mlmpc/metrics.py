"""The numbers a flight is scored with: tracking errors, solve times, fault counters, and
what landings, obstacle courses and the planner's tubes add.

:func:`run_metrics` is what every table, JSON file and campaign row reports; the names of
its keys are explained in :mod:`drake_mlmpc.glossary`.
"""

from __future__ import annotations

from typing import Dict, Optional

import numpy as np

from .scenarios import Scenario
from .simulation import RunResult

#: The start-up window of ``startup_error``: the first plans predict with the prior [s].
STARTUP = 2.0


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
    start = result.times < STARTUP
    m = {"rmse": result.rmse, "max_error": result.max_error,
         "final_error": float(np.mean(err[last])),
         "startup_error": float(err[start].max()) if start.any() else float("nan"),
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
        m.update(plan_error_metrics(result, scenario, tubes or {}))
        if tubes:
            m["tube"] = next((name for name, t in tubes.items() if t is tube),
                             "none" if tube is None else "other")
    return m


def plan_error_metrics(result: RunResult, scenario: Scenario,
                       tubes: Dict[str, object]) -> Dict[str, object]:
    """The tube metrics of :func:`run_metrics`: ``plan_errors`` (and ``plan_errors_cov``),
    with logged plan velocities ``flown_error`` (the run's flown-path score,
    :func:`~drake_mlmpc.conformal.flown_path_errors`) and ``flown_sag`` (its sag part), on
    obstacles ``tube_clearance`` (the least body clearance minus the margin flown at that
    instant: near 0 where the inflated constraint binds), and each tube's
    ``{name}_tube_exceeded`` and ``{name}_tube_width``."""
    # Imported here: conformal brings scipy.stats (over a second), which a run without a
    # logged plan never needs.
    from .conformal import (WARMUP, CalibratedTube, exceeded, flown_path_errors, force_std,
                            format_errors, scored_errors)
    sig = result.signals
    dt, period = scenario.mpc.time_step, scenario.mpc.period
    scored = scored_errors(result.times, result.states[:, 0:3], sig["desired_state"],
                           sig["plan_positions"], dt)
    maxima = scored.largest()
    out: Dict[str, object] = {"plan_errors": format_errors(maxima)}
    body = scenario.simulated_quadrotor.body_radius
    margins = sig.get("tube_margins")
    flown = None
    if "plan_velocities" in sig:
        flown = flown_path_errors(result.times, result.states[:, 0:3], sig["plan_positions"],
                                  sig["plan_velocities"], dt, scenario.obstacles, body,
                                  margins)
        out["flown_error"] = flown.largest()
        out["flown_sag"] = float(np.max(flown.sag)) if len(flown.sag) else float("nan")
    late = result.times >= WARMUP - 1e-9
    if scenario.obstacles:
        # The margin flown at each instant: the last re-plan's knot-1 margin.
        at = result.signal_times.get("tube_margins", result.solve_log_times)
        row = np.searchsorted(at, result.times, side="right") - 1
        e = (np.zeros(len(result.times)) if margins is None
             else np.where(row >= 0, margins[np.maximum(row, 0), 0], 0.0))
        clear = np.min([o.clearance(result.states[:, 0:3], body) for o in scenario.obstacles],
                       axis=0)
        out["tube_clearance"] = float(np.min((clear - e)[late]))
    if "covariance" not in sig or "adaptation" not in sig:
        return out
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
        if isinstance(t, CalibratedTube):  # what its calibration scored, as it scored it
            if t.score == "flown":
                runs = np.array([flown.largest() if flown is not None else np.inf])
            elif t.normalisation == "covariance":
                runs = scored.largest(np.array([force_std(phi, P) for P in Ps]))
            else:
                runs = maxima
            beyond = bool(exceeded(t, runs)[0])
        else:  # the heuristic tube claims every knot and the error to the flown plan
            beyond = bool(np.any((errors > radii[:, 1:]) & np.isfinite(errors)))
            r0 = np.array([t(np.array([tt]), a, P)[0] for tt, a, P in zip(tau, a_hats, Ps)])
            beyond = beyond or bool(np.any(scored.within > r0))
        out[f"{name}_tube_exceeded"] = int(beyond)
        out[f"{name}_tube_width"] = float(np.mean(radii[:, -1])) if len(radii) else float("nan")
    return out
