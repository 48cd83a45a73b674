"""Campaign statistics: per cell (scenario, truth, configuration, and the back end, model and
metric, never pooled) the mean RMSE with its bootstrap interval, percentiles, faults, and the
paired RMSE ratio to a reference configuration on the same seeds and winds."""

from __future__ import annotations

import math
from typing import Dict, Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..flight.metrics import REGISTRY as METRICS
from .table import row_truth

def _flown_with(row: Mapping) -> tuple:
    """(back end, model file, metric file) of a row: what a cell never pools over."""
    return (row.get("backend") or "", row.get("model") or "", row.get("metric") or "")


def _number(value) -> float:
    """A table cell as a float; an empty or unreadable cell is NaN."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _finite(group: Sequence[Mapping], name: str) -> np.ndarray:
    v = np.array([_number(r.get(name)) for r in group], dtype=float)
    return v[np.isfinite(v)]


def mean_ci(values: np.ndarray, confidence: float = 0.95,
            resamples: int = 2000) -> Tuple[float, float, float]:
    """(mean, lo, hi): the mean of ``values`` and its percentile bootstrap interval
    (scipy.stats.bootstrap, fixed seed); NaNs without values, the mean itself for one."""
    values = np.asarray(values, dtype=float)
    if len(values) == 0:
        return float("nan"), float("nan"), float("nan")
    mean = float(np.mean(values))
    if len(values) < 2 or np.all(values == values[0]):
        return mean, mean, mean
    from scipy.stats import bootstrap
    ci = bootstrap((values,), np.mean, confidence_level=confidence, n_resamples=resamples,
                   method="percentile", rng=np.random.default_rng(0)).confidence_interval
    return mean, float(ci.low), float(ci.high)


def summarize(rows: Iterable[Mapping], reference: Optional[str] = None,
              ratio_of: str = "rmse") -> List[Dict[str, object]]:
    """Per (scenario, truth, configuration) (and back end, model and metric files, which
    are never pooled): counts, the mean RMSE and max error with 95 % bootstrap intervals,
    percentiles, clearances, fallbacks, saturation and coverage. With a ``reference``
    configuration, also the paired ratio of RMSE to the reference's on the same seed and
    wind: its geometric mean (the mean of the log-ratios, so that 0.5 and 2 average to 1)
    with a 95 % interval, how often this configuration's RMSE was the lower, and the pairs
    left out because one side crashed (``ratio_crashed_pairs``; the crashes themselves
    are counted in ``crashes``). A run pairs with the reference flown with the same model;
    one flown with a model the reference never flew (a variant's own) pairs with the
    reference's run on its seed where the reference flew one model there. ``ratio_of``:
    the metric the ratio is of (default the RMSE; ``settled_error`` for Neural-Fly's)."""
    rows = list(rows)
    groups: Dict[tuple, List[Mapping]] = {}
    for row in rows:
        groups.setdefault((row["scenario"], row_truth(row), row["configuration"],
                           _flown_with(row)), []).append(row)
    by_pair = {(r["scenario"], row_truth(r), _flown_with(r), r["wind_index"], r["seed"]): r
               for r in rows if r["configuration"] == reference}
    # A variant flying its own model has no reference row with that model: it pairs with
    # the reference's run on the same seed when there is exactly one (one model flown).
    by_seed: Dict[tuple, List[Mapping]] = {}
    for (scenario, truth, (backend, _, metric), wind, seed), r in by_pair.items():
        by_seed.setdefault((scenario, truth, backend, metric, wind, seed), []).append(r)
    out = []
    for (scenario, truth, config, flown_with), group in sorted(groups.items()):
        rmse = _finite(group, "rmse")
        clear, fb, cov = (_finite(group, k) for k in ("min_clearance", "fallbacks",
                                                      "bound_coverage"))
        sat = _finite(group, "saturated_samples")
        entry = {
            "scenario": scenario, "truth": truth, "configuration": config, "runs": len(group),
            "backend": flown_with[0],
            "crashes": int(sum(_number(r["crashed"]) > 0 for r in group)),
            "contacts": int(sum(_number(r["obstacle_contacts"]) > 0 for r in group)),
            "rmse_p50": _stat(np.median, rmse),
            "rmse_p90": _stat(lambda v: np.percentile(v, 90), rmse),
            "rmse_max": _stat(np.max, rmse),
            "clearance_min": _stat(np.min, clear),
            "clearance_p10": _stat(lambda v: np.percentile(v, 10), clear),
            "fallbacks_mean": _stat(np.mean, fb), "fallbacks_max": _stat(np.max, fb),
            "saturated_mean": _stat(np.mean, sat),
            "coverage_mean": _stat(np.mean, cov), "coverage_min": _stat(np.min, cov),
        }
        for metric in METRICS.entries():  # the metrics declared with summary "mean_ci"
            if metric.summary == "mean_ci":
                name = metric.name
                entry[f"{name}_mean"], entry[f"{name}_lo"], entry[f"{name}_hi"] = mean_ci(
                    _finite(group, name))
        if reference is not None:
            logs, crashed_pairs = [], 0
            for r in group:
                ref = by_pair.get((scenario, truth, flown_with, r["wind_index"], r["seed"]))
                if ref is None:
                    refs = by_seed.get((scenario, truth, flown_with[0], flown_with[2],
                                        r["wind_index"], r["seed"]), [])
                    if len(refs) != 1:
                        continue
                    ref = refs[0]
                if _number(r["crashed"]) or _number(ref["crashed"]):
                    crashed_pairs += 1
                elif _number(ref.get(ratio_of)) > 0 and _number(r.get(ratio_of)) > 0:
                    logs.append(math.log(_number(r[ratio_of]) / _number(ref[ratio_of])))
            logs = np.array(logs)
            mean, lo, hi = mean_ci(logs)
            entry["ratio_pairs"] = len(logs)
            entry["ratio_crashed_pairs"] = crashed_pairs
            entry["ratio_mean"], entry["ratio_lo"], entry["ratio_hi"] = \
                (math.exp(v) if np.isfinite(v) else float("nan") for v in (mean, lo, hi))
            entry["ratio_better"] = float(np.mean(logs < 0.0)) if len(logs) else float("nan")
        out.append(entry)
    return out


def _stat(fn, values: np.ndarray) -> float:
    return float(fn(values)) if len(values) else float("nan")


def paired_reference(rows: Sequence[Mapping], requested: Optional[str] = None) -> Optional[str]:
    """The configuration a summary pairs ratios against: ``requested`` ("" for none; a name
    the rows do not hold is a ValueError naming the ones they do), else ml-mpc where the
    rows hold it, else None."""
    configs = sorted({str(r["configuration"]) for r in rows})
    if requested is None:
        return "ml-mpc" if "ml-mpc" in configs else None
    if requested and requested not in configs:
        raise ValueError(f"--reference {requested!r}: the table holds no such configuration; "
                         f"it holds {configs}")
    return requested or None


def grid_notes(rows: Sequence[Mapping], summary: Sequence[Mapping],
               expected: Optional[int] = None, few: int = 5, listed: int = 4) -> List[str]:
    """Lines that say what a summary's tables cannot: which cells hold fewer than ``few``
    runs or pairs (flagged "*"), whether the grid is incomplete (cells of unequal runs, or
    a configuration missing from a scenario and truth; with ``expected``, the campaign's
    count of runs, how many the table holds), and which runs crashed or touched an
    obstacle (up to ``listed`` of each, then a count)."""
    rows = list(rows)
    lines = []
    flagged = [s for s in summary if s["runs"] < few or 0 < (s.get("ratio_pairs") or few) < few]
    if flagged:
        lines.append(f"* {len(flagged)} of {len(summary)} cells hold fewer than {few} runs or "
                     f"pairs: their intervals say little")
    if expected is not None and len(rows) < expected:
        lines.append(f"the grid is incomplete: the table holds {len(rows)} of the campaign's "
                     f"{expected} runs (--limit, or an interrupted campaign); rerun the same "
                     f"command to fly the rest")
    else:
        counts = sorted({s["runs"] for s in summary})
        settings: Dict[tuple, set] = {}
        for s in summary:
            settings.setdefault((s["scenario"], s["truth"], s.get("backend")), set()).add(
                s["configuration"])
        configs = set().union(*settings.values()) if settings else set()
        missing = sum(len(configs - have) for have in settings.values())
        if len(counts) > 1 or missing:
            what = [f"cells hold {counts[0]} to {counts[-1]} runs"] if len(counts) > 1 else []
            if missing:
                what.append(f"{missing} (scenario, truth, configuration) cells are missing")
            lines.append(f"the grid is incomplete: {'; '.join(what)}; paired ratios use only "
                         f"the seeds and winds both configurations flew")

    def run_list(chosen: List[Mapping], what: str) -> None:
        if not chosen:
            return
        named = [f"{r['configuration']} on {r['scenario']}/{row_truth(r)} seed "
                 f"{int(float(r['seed']))}" for r in chosen[:listed]]
        more = f" and {len(chosen) - listed} more" if len(chosen) > listed else ""
        lines.append(f"{what}: {len(chosen)} runs ({'; '.join(named)}{more})")

    run_list([r for r in rows if _number(r.get("crashed")) > 0],
             "crashed (an exception or a non-finite state; see the table's error column)")
    run_list([r for r in rows if _number(r.get("obstacle_contacts")) > 0],
             "obstacle contacts (the vehicle's centre entered an obstacle)")
    import textwrap
    return [wrapped for line in lines
            for wrapped in textwrap.wrap(line, 100, subsequent_indent="  ")]
