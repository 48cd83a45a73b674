"""What every column of every table the project prints or writes means: the one place they
are explained (a metric's meaning is its declaration's, :mod:`drake_mlmpc.flight.metrics`). The command line's ``--help`` prints the tables of its command from here,
and the documentation's glossary page is generated from it (``docs/generate.py``).
"""

from __future__ import annotations

from typing import Dict, Mapping, Tuple

from ..flight.metrics import REGISTRY as METRICS

def _metrics(keep) -> Dict[str, str]:
    return {m.name: m.meaning_with_unit() for m in METRICS.entries() if keep(m)}


#: The run table (``drake-mlmpc run``): one row per configuration and scenario (the
#: metrics' own headers and meanings, :mod:`drake_mlmpc.flight.metrics`).
RUN_TABLE: Dict[str, str] = {
    "configuration": "the configuration flown (drake-mlmpc run --config list)",
    "scenario": "the scenario's name",
    **{m.label: m.meaning_with_unit() for m in METRICS.entries() if m.label},
}

#: The run table's second part: one row per further number of a run.
RUN_METRICS: Dict[str, str] = {
    **_metrics(lambda m: m.source == "run" and not m.label),
    "n/a": "a number that is not finite: nothing to score (e.g. no solve, no goal reached)",
}

#: The campaign summary's first table (``drake-mlmpc campaign``, ``summary``).
SUMMARY_ACCURACY: Dict[str, str] = {
    "scenario, truth, configuration": "the cell: runs of one scenario, truth and "
                                      "configuration (and back end, model, metric)",
    "runs": "runs in the cell; a '*' after it: fewer than 5 runs (or pairs with the "
            "reference), too few for the intervals to mean much",
    "RMSE mean [95% CI]": "mean RMSE over the cell's runs with its 95 % percentile-bootstrap "
                          "interval [m]",
    "RMSE / ref [95% CI]": "paired ratio of RMSE to the reference configuration's on the same "
                           "seed and wind: geometric mean with its 95 % interval (below 1: "
                           "better than the reference)",
    "<1": "fraction of the pairs in which this configuration's RMSE was the lower",
}

#: The campaign summary's second table.
SUMMARY_FAULTS: Dict[str, str] = {
    "max err mean [95% CI]": "mean of the runs' largest position error with its 95 % "
                             "interval [m]",
    "crash": "runs that crashed (an exception or a non-finite state); listed below the table",
    "cont": "runs in which the vehicle's body touched an obstacle; listed below the table",
    "fallb": "mean fallbacks per run (solves that failed; the previous plan was flown)",
    "sat": "mean saturated 100 Hz samples per run",
    "cover": "mean fraction of samples inside the planner's tube; '-': the configuration "
             "claims no tube",
    "n/a": "a cell with no finite value",
}

#: ``summary --pivot``: one table per scenario.
PIVOT: Dict[str, str] = {
    "rows": "configurations, in registry order",
    "columns": "truths; each cell the mean [95 % interval] of the value (rmse, max_error, "
               "startup_error) "
               "or of the paired ratio to the reference; '-': no runs (or no pairs)",
}

#: ``drake-mlmpc tube calibrate|test``: the coverage table.
TUBE_TABLE: Dict[str, str] = {
    "tube": "the tube file scored (or 'heuristic (flown P)': the planner's own heuristic "
            "tube, from each run's flag)",
    "delta": "the miscoverage the tube was calibrated for",
    "runs": "runs scored",
    "left it": "runs with any error outside the tube",
    "fraction [95% CI]": "left it / runs, with its Clopper-Pearson 95 % interval",
    "valid range": "the central 95 % range of that fraction for a valid tube: "
                   "Beta-Binomial(runs, n + 1 - k, k) / runs for one tube calibrated on n "
                   "runs, k = ceil((n + 1)(1 - delta))",
    "width 0 / 1 s / 2 s [m]": "the tube's radius at the plan's start, 1 s and 2 s ahead "
                               "('x sigma_F': scaled by the estimated force's deviation)",
}

#: ``drake-mlmpc dataset ulog|csv``: what the flight logs gave, per condition.
DATASET_TABLE: Dict[str, str] = {
    "condition": "the condition's name (--condition; default: the file's name)",
    "split": "train, or held-out (--held-out: kept out of training, evaluated on)",
    "segments": "airborne segments kept (after --trim, gaps and the 1 s minimum)",
    "samples": "samples on the uniform time base (--rate)",
    "time s": "their duration [s]",
    "|y| rms N": "root mean square of |y|, the residual of eq. (D_i_dataset) [N]",
    "y-f rmse N": "RMSE of y against the true force the log recorded (simulated logs; "
                  "'unknown' otherwise) [N]",
}

#: The campaign's results table (CSV): one row per run (the run's columns, then every
#: metric declared as a column).
CAMPAIGN_COLUMNS: Dict[str, str] = {
    "run_id": "scenario|truth|configuration|backend|wind<i>|seed<s>: what identifies a run",
    "scenario, truth, configuration, backend": "the run's cell",
    "wind_index, seed": "which of the spec's winds, and the seed every draw of the run comes "
                        "from",
    "wind_speed, wind_direction_x/y/z": "the wind the run drew [m/s, -]",
    "duration": "flight time [s]",
    "crashed, error, nan_state": "1 if the run raised or its state went non-finite; the "
                                 "error's first 300 characters",
    **_metrics(lambda m: m.column),
}

#: Every table, with the title the glossary page gives it.
TABLES: Tuple[Tuple[str, Mapping[str, str]], ...] = (
    ("drake-mlmpc run: the run table", RUN_TABLE),
    ("drake-mlmpc run: the further numbers of a run", RUN_METRICS),
    ("drake-mlmpc campaign / summary: accuracy", SUMMARY_ACCURACY),
    ("drake-mlmpc campaign / summary: worst case and faults", SUMMARY_FAULTS),
    ("drake-mlmpc summary --pivot", PIVOT),
    ("drake-mlmpc tube calibrate / test: coverage", TUBE_TABLE),
    ("drake-mlmpc dataset ulog / csv: the flight logs' conditions", DATASET_TABLE),
    ("The campaign's results table (CSV)", CAMPAIGN_COLUMNS),
)


def explain(*tables: Mapping[str, str], width: int = 96) -> str:
    """The columns of ``tables`` as text, a line or two each (for ``--help``)."""
    import textwrap
    lines = []
    for table in tables:
        key_width = min(24, max(len(k) for k in table))
        for key, text in table.items():
            wrapped = textwrap.wrap(text, width - key_width - 4) or [""]
            lines.append(f"  {key:<{key_width}}  {wrapped[0]}")
            lines += [f"  {'':<{key_width}}  {more}" for more in wrapped[1:]]
    return "\n".join(lines)


def glossary_page() -> str:
    """The glossary page of the documentation (Markdown)."""
    out = ["# Glossary of the tables", "",
           "What each column of each table the command line prints or writes means. Generated "
           "by `python docs/generate.py` from `drake_mlmpc/report/glossary.py` and the metrics' declarations, which `--help` prints "
           "from too.", ""]
    for title, table in TABLES:
        out += [f"## {title}", "", "| column | meaning |", "|---|---|"]
        out += [f"| `{k}` | {v.replace('|', '/')} |" for k, v in table.items()]
        out.append("")
    return "\n".join(out)
