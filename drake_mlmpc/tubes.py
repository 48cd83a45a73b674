"""Calibrating and testing the planner's tube on campaigns (``drake-mlmpc tube``).

A tube campaign is a campaign spec (:mod:`drake_mlmpc.campaign`) with a ``tube`` block::

    tube:
      delta: 0.05              # the miscoverage 1 - coverage
      shape_runs: 20           # the first seeds fix the normalisation s_k (default: a fifth)
      output: out/tube.npz     # the tube file (calibrate)
      normalisation: none      # none | covariance
      score: horizon           # horizon (every knot's k-step error) | within (the flown plan)
      shape_from: FILE         # recalibrate with an earlier tube's s_k (no shape runs)
      files: [A.npz, B.npz]    # the tubes to score (test)

:func:`calibrate_campaign` flies the spec and writes the split-conformal tube
(:mod:`drake_mlmpc.conformal`); :func:`test_campaign` flies it and reports each tube's
held-out coverage per scenario and truth.
"""

from __future__ import annotations

import os
import time
from typing import List, Mapping, Optional, Sequence

import numpy as np

from .campaign import (CampaignSpecError, expand_campaign, make_executor, row_truth,
                       run_campaign, run_scenario)
from .conformal import calibrate_rows, coverage_lines, load_tube
from .outputs import check_writable

#: The keys of a spec's ``tube`` block.
TUBE_KEYS = ("delta", "shape_runs", "output", "normalisation", "files", "score", "shape_from")


def tube_block(spec: Mapping, where: str = "campaign") -> dict:
    """The spec's ``tube`` block, its keys checked (CampaignSpecError naming an unknown one)."""
    block = dict(spec.get("tube") or {})
    for key in block:
        if key not in TUBE_KEYS:
            raise CampaignSpecError(f"{where}: tube: unknown key {key!r}; expected one of "
                                    f"{sorted(TUBE_KEYS)}")
    return block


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
    from . import __version__
    block = tube_block(spec, spec_file)
    runs = expand_campaign(spec)
    seeds = sorted({r.seed for r in runs})
    table = table_path(spec)
    target = output or block.get("output") or f"out/{spec.get('name', 'tube')}.npz"
    check_writable(table, "campaign table")
    check_writable(target, "tube file")
    rows = _fly(spec, table, workers, scheduler)
    delta = float(delta if delta is not None else block.get("delta", 0.05))
    shape_runs = int(block.get("shape_runs", max(1, len(seeds) // 5)))
    time_step = run_scenario(runs[0]).mpc.time_step
    meta = {"spec": dict(spec), "spec_file": os.path.basename(spec_file), "version": __version__,
            "seeds": [seeds[0], seeds[-1]], "runs": len(rows),
            "wall_time_s": round(sum(float(r["wall_time"]) for r in rows), 1)}
    scale = None
    if block.get("shape_from"):  # recalibrate with an earlier tube's normalisation
        scale = load_tube(str(block["shape_from"])).scale
        shape_runs = 0
        meta["shape_from"] = str(block["shape_from"])
    tube = calibrate_rows(rows, seeds, delta, float(time_step), shape_runs,
                          str(normalisation or block.get("normalisation", "none")), meta,
                          str(score or block.get("score", "horizon")), scale)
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
    ``tube.files``) on it, per scenario and truth. Returns the report's lines."""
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
    return lines


def flight_line(rows) -> str:
    """Contacts, closest approach, time to goal and the flown tube of a group of runs."""
    clear = np.array([float(r["min_clearance"]) for r in rows], dtype=float)
    goal = np.array([float(r.get("time_to_goal", "nan") or "nan") for r in rows], dtype=float)
    contacts = sum(int(float(r["obstacle_contacts"] or 0)) > 0 for r in rows)
    crashed = sum(int(float(r["crashed"] or 0)) for r in rows)
    flown = sorted({str(r.get("tube", "")) for r in rows})
    reached = np.isfinite(goal)
    return (f"{len(rows)} runs, flown tube {'/'.join(flown)}; crashed {crashed}, runs with a "
            f"contact {contacts}; closest approach min {np.nanmin(clear):.3f} m, mean "
            f"{np.nanmean(clear):.3f} m; reached the goal {int(reached.sum())}"
            + (f", time to goal mean {goal[reached].mean():.2f} s" if reached.any() else ""))
