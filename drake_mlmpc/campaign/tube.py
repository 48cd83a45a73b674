"""Calibrating and testing the planner's tube on campaigns (``drake-mlmpc tube``).

A tube campaign is a campaign spec (:mod:`drake_mlmpc.campaign`) with a ``tube`` block::

    tube:
      delta: 0.05              # the miscoverage 1 - coverage
      shape_runs: 20           # the first seeds fix the normalisation s_k (default: a fifth)
      output: out/tube.npz     # the tube file (calibrate)
      normalisation: none      # none | covariance
      score: flown             # flown (the flown path, one margin) | horizon | within
      shape_from: FILE         # recalibrate with an earlier tube's s_k (no shape runs)
      files: [A.npz, B.npz]    # the tubes to score (test)
      fixed_point:             # score flown: calibrate on flights that fly the tube
        start: 0.05            #   the first margin flown [m]
        step_seeds: 100         #   seeds per step before the last (the first ones)
        tolerance: 0.003       #   |q_next - q| [m] that ends the iteration
        max_steps: 4

:func:`calibrate_campaign` flies the spec and writes the split-conformal tube
(:mod:`drake_mlmpc.tube.calibrated`); :func:`test_campaign` flies it and reports each tube's
held-out coverage per scenario and truth.

With ``fixed_point`` the calibration is exchangeable with the flights the tube is then
flown on: every calibration flight flies a tube, step i's flights fly margin q_i and give
q_(i+1), until two successive quantiles agree within ``tolerance``; the last step flies
all seeds with the last q and its quantile is the tube (each step is reported).
"""

from __future__ import annotations

import os
import time
from dataclasses import replace
from typing import List, Mapping, Optional, Sequence

import numpy as np

from . import (CampaignSpecError, expand_campaign, make_executor, row_truth, run_campaign,
               run_scenario)
from ..tube.calibrated import CalibratedTube, calibrate_rows, coverage_lines, load_tube
from ..tube.intervals import conformal_rank
from ..core.files import check_writable

#: The keys of a spec's ``tube`` block.
TUBE_KEYS = ("delta", "shape_runs", "output", "normalisation", "files", "score", "shape_from",
             "fixed_point")
FIXED_POINT_KEYS = ("start", "step_seeds", "tolerance", "max_steps")


def tube_block(spec: Mapping, where: str = "campaign") -> dict:
    """The spec's ``tube`` block, its keys checked (CampaignSpecError naming an unknown one)."""
    block = dict(spec.get("tube") or {})
    for key in block:
        if key not in TUBE_KEYS:
            raise CampaignSpecError(f"{where}: tube: unknown key {key!r}; expected one of "
                                    f"{sorted(TUBE_KEYS)}")
    return block


def campaign_scope(runs, configuration: str) -> dict:
    """The scope a tube calibrated on ``runs`` (RunSpecs) is claimed for: the union of
    their courses, wind kinds, truths, noises and vehicle models, and the spec's wind-speed range (a
    drawn ``speed: [lo, hi]`` counts as its whole range), the QP and the model phi flown
    (one each); see :func:`~drake_mlmpc.tube.scope.out_of_scope`."""
    from ..learning.basis import load_model
    from ..tube.scope import scenario_scope
    courses, kinds, truths, noises, lo, hi = [], set(), set(), [], np.inf, -np.inf
    vehicles, digests, models = set(), {}, set()
    first = None
    for run in runs:
        if run.model not in digests:
            digests[run.model] = load_model(run.model).digest()
        one = scenario_scope(run_scenario(run), configuration, digests[run.model])
        models.add(one["model"])
        first = first or one
        if one["course"] not in courses:
            courses.append(one["course"])
        if one["noise"] not in noises:
            noises.append(one["noise"])
        kinds.add(one["wind_kind"])
        truths.add(one["truth"])
        vehicles.add(one["vehicle"])
        speed = run.wind.get("speed", one["wind_speed"])
        speeds = speed if isinstance(speed, (list, tuple)) else [one["wind_speed"]] * 2
        lo, hi = min(lo, float(speeds[0])), max(hi, float(speeds[1]))
    if len(models) > 1:
        raise CampaignSpecError(f"a tube is calibrated with one model phi; the runs fly "
                                f"{sorted(map(str, digests))} (digests {sorted(models)})")
    return {"configuration": configuration, "backend": first["backend"], "qp": first["qp"],
            "model": first["model"],
            "period": first["period"], "body_radius": first["body_radius"],
            "courses": courses, "wind_kinds": sorted(kinds), "truths": sorted(truths),
            "noise": noises, "wind_speed": [lo, hi], "vehicles": sorted(vehicles)}


def flying(spec: Mapping, tube_file: str, output: str) -> dict:
    """``spec`` with every scenario flying the calibrated tube of ``tube_file``, its
    table written to ``output``."""
    out = dict(spec, output=output)
    scenarios = []
    for entry in spec.get("scenarios", []):
        entry = dict(entry)
        entry["mpc"] = dict(entry.get("mpc") or {}, tube="calibrated", tube_file=tube_file)
        scenarios.append(entry)
    out["scenarios"] = scenarios
    return out


def with_seeds(spec: Mapping, count: int) -> dict:
    """``spec`` with only its first ``count`` seeds."""
    seeds = spec.get("seeds", 1)
    start = int(seeds.get("start", 0)) if isinstance(seeds, Mapping) else 0
    total = int(seeds.get("count", 1)) if isinstance(seeds, Mapping) else int(seeds)
    return dict(spec, seeds={"start": start, "count": min(int(count), total)})


def constant_tube(margin: float, time_step: float, horizon: int, delta: float,
                  metadata: Mapping):
    """A 'flown' tube of one given margin [m] at every knot (a fixed-point step's)."""
    ones = np.ones(int(horizon) + 1)
    return CalibratedTube(float(margin) * ones, float(time_step), float(delta), 1,
                          float(margin), ones, "none", dict(metadata), score="flown")


def _fixed_point(spec, block, runs, delta, workers, scheduler, meta):
    """The fixed-point calibration of a 'flown' tube (see the module's docstring);
    returns (the tube, the last step's rows, the report's lines)."""
    options = dict(block.get("fixed_point") or {})
    for key in options:
        if key not in FIXED_POINT_KEYS:
            raise CampaignSpecError(f"tube.fixed_point: unknown key {key!r}; expected one of "
                                    f"{sorted(FIXED_POINT_KEYS)}")
    margin = float(options.get("start", 0.05))
    step_seeds = int(options.get("step_seeds", 100))
    tolerance = float(options.get("tolerance", 0.003))
    max_steps = int(options.get("max_steps", 4))
    scenario = run_scenario(runs[0])
    dt, N = float(scenario.mpc.time_step), int(scenario.mpc.horizon)
    per_seed = len(runs) // max(1, len({r.seed for r in runs}))
    try:  # a step too small for delta fails here, before any flight
        conformal_rank(min(step_seeds, len(runs) // per_seed) * per_seed, delta)
    except ValueError as err:
        raise CampaignSpecError(f"tube.fixed_point.step_seeds = {step_seeds}: {err}") from err
    root, _ = os.path.splitext(table_path(spec))  # the steps' tubes and tables: beside it
    seeds = sorted({r.seed for r in runs})
    lines, steps, last, converged = [], [], False, False
    for step in range(max_steps):
        # The margin in the names: a resumed step only reuses runs that flew its margin.
        name = f"{root}-step{step}-{1000 * margin:.2f}mm"
        constant_tube(margin, dt, N, delta, meta).save(name + ".npz")
        flown = flying(spec, name + ".npz", name + ".csv")
        if not last:
            flown = with_seeds(flown, step_seeds)
        rows = _fly(flown, flown["output"], workers, scheduler)
        tube = calibrate_rows(rows, seeds, delta, dt, 0, "none", meta, "flown", None, N)
        steps.append({"step": step, "flown_margin_m": round(margin, 6), "runs": len(rows),
                      "quantile_m": round(tube.quantile, 6)})
        lines.append(f"step {step}: flew margin {margin:.4f} m on {len(rows)} runs -> "
                     f"q = {tube.quantile:.4f} m; {flight_line(rows)}")
        if last:
            break
        converged = abs(tube.quantile - margin) <= tolerance
        margin = tube.quantile
        last = converged or step == max_steps - 2
    if not converged:
        lines.append(f"not converged: |q_next - q| > {tolerance:g} m after {max_steps - 1} "
                     f"steps; the last step flew the last quantile all the same")
    tube = replace(tube, metadata=dict(tube.metadata, fixed_point=steps, converged=converged,
                                       flown_margin_m=steps[-1]["flown_margin_m"]))
    return tube, rows, lines


def table_path(spec: Mapping) -> str:
    """The campaign table a tube campaign writes: the spec's ``output``, else out/<name>.csv."""
    return spec.get("output") or f"out/{spec.get('name', 'tube')}.csv"


def _fly(spec: Mapping, output: str, workers=None, scheduler=None) -> list:
    executor = make_executor(workers, scheduler)
    start = time.perf_counter()
    try:
        rows = run_campaign(spec, output, executor)
    finally:
        close = getattr(executor, "close", None)
        if close is not None:
            close()
    print(f"{len(rows)} runs in {output} ({time.perf_counter() - start:.0f} s now, "
          f"{sum(float(r['wall_time']) for r in rows):.0f} s of runs in all)")
    return rows


def calibrate_campaign(spec: Mapping, spec_file: str, delta: Optional[float] = None,
                       output: Optional[str] = None, normalisation: Optional[str] = None,
                       score: Optional[str] = None, workers=None, scheduler=None) -> List[str]:
    """Flies the tube campaign ``spec`` (runs already in its table are kept) and writes the
    calibrated tube; the arguments override the spec's ``tube`` block. Returns the report's
    lines (the quantile, the margins and the in-sample coverage)."""
    from .. import __version__
    block = tube_block(spec, spec_file)
    runs = expand_campaign(spec)
    seeds = sorted({r.seed for r in runs})
    table = table_path(spec)
    target = output or block.get("output") or f"out/{spec.get('name', 'tube')}.npz"
    check_writable(table, "campaign table")
    check_writable(target, "tube file")
    delta = float(delta if delta is not None else block.get("delta", 0.05))
    score = str(score or block.get("score", "horizon"))
    if block.get("fixed_point") and score != "flown":
        raise CampaignSpecError(f"{spec_file}: tube.fixed_point needs score: flown")
    configs = {r.configuration for r in runs}
    if len(configs) != 1:
        raise CampaignSpecError(f"{spec_file}: a tube is calibrated for one configuration, "
                                f"the spec flies {sorted(configs)}")
    scope = campaign_scope(runs, runs[0].configuration)
    meta = {"spec": dict(spec), "spec_file": os.path.basename(spec_file), "version": __version__,
            "seeds": [seeds[0], seeds[-1]], "scope": scope}
    if block.get("fixed_point"):
        meta.update(configuration=scope["configuration"], backend=scope["backend"])
        tube, rows, lines = _fixed_point(spec, block, runs, delta, workers, scheduler, meta)
        tube = replace(tube, metadata=dict(
            tube.metadata, runs=len(rows),
            wall_time_s=round(sum(float(r["wall_time"]) for r in rows), 1)))
        tube.save(target)
        return (lines + [f"n = {tube.n} calibration runs, delta = {delta:g}: "
                         f"q = {tube.quantile:.4f} m (the margin at every knot)"]
                + coverage_lines(rows, {"calibrated (in-sample)": tube}) + [f"wrote {target}"])
    rows = _fly(spec, table, workers, scheduler)
    shape_runs = int(block.get("shape_runs", max(1, len(seeds) // 5)))
    mpc = run_scenario(runs[0]).mpc
    meta.update(runs=len(rows), wall_time_s=round(sum(float(r["wall_time"]) for r in rows), 1))
    scale = None
    if block.get("shape_from"):  # recalibrate with an earlier tube's normalisation
        scale = load_tube(str(block["shape_from"])).scale
        shape_runs = 0
        meta["shape_from"] = str(block["shape_from"])
    tube = calibrate_rows(rows, seeds, delta, float(mpc.time_step), shape_runs,
                          str(normalisation or block.get("normalisation", "none")), meta,
                          score, scale, mpc.horizon)
    tube.save(target)
    shape_seeds = set(seeds[:shape_runs])
    return ([f"n = {tube.n} calibration runs (+ {shape_runs} shape runs), delta = {delta:g}: "
             f"q = {tube.quantile:.3f}",
             "margins e_k [m], k = 0..N: " + " ".join(f"{v:.3f}" for v in tube.margins)]
            + coverage_lines([r for r in rows if int(r["seed"]) not in shape_seeds],
                             {"calibrated (in-sample)": tube})
            + [f"wrote {target}"])


def test_campaign(spec: Mapping, spec_file: str, files: Sequence[str] = (), workers=None,
                  scheduler=None) -> List[str]:
    """Flies the tube campaign ``spec`` and scores each tube of ``files`` (default: the spec's
    ``tube.files``) on it, per scenario and truth and over all runs. Returns the report's
    lines."""
    block = tube_block(spec, spec_file)
    expand_campaign(spec)  # a bad spec fails before any tube is read or run flown
    files = list(files) or list(block.get("files") or [])
    if not files:
        raise ValueError("tube test: name the tube files (--tube FILE or tube.files)")
    tubes = {f: load_tube(f) for f in files}  # a bad file fails before any run
    table = table_path(spec)
    check_writable(table, "campaign table")
    rows = _fly(spec, table, workers, scheduler)
    groups = {}
    for row in rows:
        groups.setdefault((str(row["scenario"]), row_truth(row)), []).append(row)
    lines = []
    for (scenario, truth), group in groups.items():
        lines += ["", f"{scenario} / {truth}: {flight_line(group)}"]
        lines += coverage_lines(group, tubes)
    if len(groups) > 1:  # the spec's whole distribution, the one a tube is claimed for
        lines += ["", f"all {len(rows)} runs: {flight_line(rows)}"]
        lines += coverage_lines(rows, tubes)
    return lines


#: A run binds when its closest approach lies this close to the inflated surface [m].
BINDING = 0.02


def _values(rows, key) -> np.ndarray:
    return np.array([float(r[key]) if r.get(key) not in (None, "") else np.nan
                     for r in rows], dtype=float)


def flight_line(rows) -> str:
    """Contacts, the body's closest approach, the binding fraction, time to goal, path
    length and the flown tube of a group of runs."""
    clear = _values(rows, "min_clearance")
    goal = _values(rows, "time_to_goal")
    length = _values(rows, "path_length")
    binding = _values(rows, "tube_clearance")
    contacts = int(np.sum(np.nan_to_num(_values(rows, "obstacle_contacts")) > 0))
    crashed = int(np.nansum(_values(rows, "crashed")))
    flown = sorted({str(r.get("tube", "")) for r in rows})
    reached = np.isfinite(goal)
    bind = (f"; binding (within {BINDING:g} m of the inflated surface) "
            f"{int(np.sum(binding <= BINDING))}/{int(np.isfinite(binding).sum())}"
            if np.isfinite(binding).any() else "")
    closest = (f"; body clearance min {np.nanmin(clear):.3f} m, median "
               f"{np.nanmedian(clear):.3f} m" if np.isfinite(clear).any() else "")
    return (f"{len(rows)} runs, flown tube {'/'.join(flown)}; crashed {crashed}, runs with a "
            f"body contact {contacts}{closest}{bind}; reached the goal {int(reached.sum())}"
            + (f", time to goal mean {goal[reached].mean():.2f} s" if reached.any() else "")
            + (f", path length mean {np.nanmean(length):.2f} m"
               if np.isfinite(length).any() else ""))
