"""What every column of every table the project prints or writes means: the one place they
are explained. The command line's ``--help`` prints the tables of its command from here,
and the documentation's glossary page is generated from it (``docs/generate.py``).
"""

from __future__ import annotations

from typing import Dict, Mapping, Tuple

#: The run table (``drake-mlmpc run``): one row per configuration and scenario.
RUN_TABLE: Dict[str, str] = {
    "configuration": "the configuration flown (drake-mlmpc run --config list)",
    "scenario": "the scenario's name",
    "RMSE m": "root-mean-square position error |p - p_r| to the reference over the flight [m]",
    "max m": "largest position error to the reference [m]",
    "final m": "mean position error over the last second [m]",
    "solve ms": "median wall time of the planner's solves [ms] (machine-dependent)",
    "p90 ms": "90th percentile of the solve times [ms]",
    "fallbacks": "solves that failed or were discarded: the shifted previous plan was flown",
    "overruns": "re-planning instants skipped while a (modelled) delayed solve was in flight",
    "RTF": "real-time factor: simulated time / wall time (machine-dependent)",
}

#: The run table's second part: one row per further number of a run.
RUN_METRICS: Dict[str, str] = {
    "startup_error": "largest position error to the reference in the first 2 s [m]: the "
                     "first plans are solved with the estimator's prior",
    "tube_violation_fraction": "fraction of 100 Hz samples with |p - p_d| outside the tube "
                               "the planner claims (configurations with a tube)",
    "min_clearance_<i>": "closest approach of the vehicle's body (a sphere of the collision "
                         "radius about the true centre) to obstacle i's surface [m]; below "
                         "zero: a contact, marked COLLISION",
    "path_length": "length of the true position's path over the flight [m]",
    "flown_error": "the run's flown-path score [m]: the largest distance of the true position "
                   "from the path of the plan whose constrained knots guard that instant, "
                   "plus that path's sag into the inflated obstacles ('flown' tubes' score)",
    "flown_sag": "the sag part of flown_error: how far the guarding path dipped inside the "
                 "obstacles inflated as its knots were [m]",
    "tube_clearance": "least body clearance minus the tube margin flown at that instant [m], "
                      "from 0.5 s on: within 0.02 m the inflated constraint binds",
    "tube_note": "why the planner flew the heuristic tube with tube: auto (the calibrated "
                 "tube's scope did not cover the run); empty otherwise",
    "time_to_goal": "first time within 0.1 m of a transit's goal [s] (n/a: never)",
    "final_height_error": "a landing's mean |z - z_r| over the last second [m]",
    "touchdown_vertical_speed": "a landing's vertical speed relative to the surface when the "
                                "reference touches down [m/s]",
    "<tube>_tube_exceeded": "1 if the run's score left that tube (calibrated: the score it "
                            "was calibrated on; heuristic: any plan error), else 0",
    "<tube>_tube_width": "that tube's mean radius at the horizon's end [m]",
    "saturated_samples": "100 Hz samples at which the attitude loop's output was clipped to "
                         "the actuator limits (shown when not zero)",
    "skipped_estimator_updates": "estimator samples skipped for non-finite inputs (shown when "
                                 "not zero)",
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

#: The campaign's results table (CSV): one row per run.
CAMPAIGN_COLUMNS: Dict[str, str] = {
    "run_id": "scenario|truth|configuration|backend|wind<i>|seed<s>: what identifies a run",
    "scenario, truth, configuration, backend": "the run's cell",
    "wind_index, seed": "which of the spec's winds, and the seed every draw of the run comes "
                        "from",
    "wind_speed, wind_direction_x/y/z": "the wind the run drew [m/s, -]",
    "duration": "flight time [s]",
    "crashed, error, nan_state": "1 if the run raised or its state went non-finite; the "
                                 "error's first 300 characters",
    "rmse, max_error, final_error, startup_error": "as in the run table [m]",
    "min_clearance, obstacle_contacts": "the body's closest approach to any obstacle [m]; "
                                        "obstacles touched by the body",
    "path_length, flown_error, flown_sag, tube_clearance, tube_note": "as in the run table",
    "bound_coverage": "1 - tube_violation_fraction (empty: no tube)",
    "fallbacks, overruns, saturated_samples, skipped_estimator_updates, solves": "the fault "
                                                                                "counters",
    "solve_time_median_ms, wall_time, realtime_factor": "timings (machine-dependent) [ms, s, -]",
    "model, metric": "the model and metric files flown (empty: the shipped ones)",
    "time_to_goal": "as in the run table [s]",
    "tube": "the tube the planner flew (heuristic, calibrated, none)",
    "<tube>_tube_exceeded, <tube>_tube_width": "as in the run table",
    "plan_errors, plan_errors_cov": "the run's largest plan errors m_0..m_N [m] (per unit "
                                    "sigma_F), the tube's calibration data",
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
           "by `python docs/generate.py` from `drake_mlmpc/glossary.py`, which `--help` prints "
           "from too.", ""]
    for title, table in TABLES:
        out += [f"## {title}", "", "| column | meaning |", "|---|---|"]
        out += [f"| `{k}` | {v.replace('|', '/')} |" for k, v in table.items()]
        out.append("")
    return "\n".join(out)
