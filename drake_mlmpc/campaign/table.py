"""The results table of a campaign: one CSV row per run, its columns, reading it back
(malformed rows left out and named) and resuming after an interrupted writer.

A metric's column is declared with the metric (:mod:`drake_mlmpc.flight.metrics`); every
column is explained in :mod:`drake_mlmpc.report.glossary` (and the docs' glossary page).
"""

from __future__ import annotations

import csv
import os
from typing import Dict, List, Mapping, Optional

from ..flight.metrics import REGISTRY as METRICS
from ..flight.metrics import campaign_columns



class ResultsTableError(ValueError):
    """A file that is not a results table of this version; the message names it."""

#: The columns that say which run a row is and how it ended (the campaign's own).
RUN_COLUMNS = ("run_id", "scenario", "truth", "configuration", "backend", "wind_index", "seed",
               "wind_speed", "wind_direction_x", "wind_direction_y", "wind_direction_z",
               "duration", "crashed", "error", "nan_state")
#: Columns of the results table, in order: the run's, then every metric declared as a
#: column (:mod:`drake_mlmpc.flight.metrics`).
COLUMNS = RUN_COLUMNS + campaign_columns()
#: Text columns (the rest are numbers).
TEXT_COLUMNS = (("run_id", "scenario", "truth", "configuration", "backend", "error")
                + tuple(m.name for m in METRICS.entries() if m.column and m.text))
#: Columns that depend on the machine, not on the run's inputs.
TIMING_COLUMNS = tuple(m.name for m in METRICS.entries() if m.column and m.machine)


def read_table(path: str, problems: Optional[List[str]] = None) -> List[Dict[str, object]]:
    """The rows of a campaign CSV, numbers as floats (empty list when there is no file).

    A malformed row (a torn line, two rows glued together, a number that does not read)
    is left out, with a line saying which in ``problems`` when given; an empty number
    cell reads as NaN."""
    if not os.path.exists(path):
        return []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return []
        rows = []
        for line, cells in enumerate(reader, start=2):
            if not cells:
                continue
            problem = None
            if len(cells) != len(header):
                problem = f"{len(cells)} cells for {len(header)} columns"
            else:
                row: Dict[str, object] = dict(zip(header, cells))
                for key, value in row.items():
                    if key in TEXT_COLUMNS:
                        continue
                    if value == "":
                        row[key] = float("nan")
                        continue
                    try:
                        row[key] = float(value)
                    except ValueError:
                        problem = f"column {key!r} holds {value[:40]!r}"
                        break
            if problem is not None:
                if problems is not None:
                    problems.append(f"{path}, line {line}: malformed row left out ({problem})")
                continue
            rows.append(row)
    return rows


def read_results(path: str, problems: Optional[List[str]] = None,
                 one_model: bool = False) -> List[Dict[str, object]]:
    """:func:`read_table` of a file that must be a results table of this version: a missing
    file, a file that is not a results table (another CSV, any other file) or one written
    with other columns raises naming it (FileNotFoundError, ResultsTableError); with
    ``one_model``, so does a table in which one configuration was flown with several model
    or metric files (two campaigns' runs in one table; a variant flying its own model is
    one configuration with one model, and is summarised beside the others)."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such results table")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            header = next(csv.reader(f), [])
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise ResultsTableError(f"{path}: not a results table ({err})") from err
    if not {"run_id", "configuration", "rmse"} <= set(header):
        shown = ", ".join(header[:4]) + (", ..." if len(header) > 4 else "")
        raise ResultsTableError(f"{path}: not a results table of 'drake-mlmpc campaign' (its "
                                f"first line is {shown or 'empty'!s}; a results table starts "
                                f"{', '.join(COLUMNS[:4])}, ...)")
    check_header(path)
    rows = read_table(path, problems)
    files: Dict[str, set] = {}
    for r in rows:
        files.setdefault(str(r["configuration"]), set()).add((r.get("model") or "",
                                                              r.get("metric") or ""))
    mixed = {c: sorted(f) for c, f in files.items() if len(f) > 1}
    if one_model and mixed:
        config, flown = next(iter(sorted(mixed.items())))
        raise ResultsTableError(f"{path}: holds runs of {config} flown with several model and "
                                f"metric files {flown}; summarise each campaign's own table")
    return rows


def drop_torn_tail(path: str) -> Optional[str]:
    """Cuts a last line without its newline (what a killed writer leaves) off the table at
    ``path``; returns a line saying so, or None when the file ends cleanly."""
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return None
    with open(path, "rb+") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - 1))
        if f.read(1) == b"\n":
            return None
        f.seek(0)
        data = f.read()
        cut = data.rfind(b"\n") + 1
        f.truncate(cut)
    torn = data[cut:].decode("utf-8", "replace")
    return (f"{path}: dropped a torn last row ({len(torn)} characters: "
            f"{torn[:40]!r}...); its run is flown again")


def row_key(run_id, model, metric) -> tuple:
    """What identifies a row: its run and the model and metric files it flew."""
    return (run_id, model or "", metric or "")


def check_header(path: str) -> None:
    """Refuses (ResultsTableError) a table at ``path`` written with other columns."""
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return
    with open(path, newline="", encoding="utf-8") as f:
        header = next(csv.reader(f), [])
    if tuple(header) != COLUMNS:
        raise ResultsTableError(
            f"{path}: its columns are not this version's ({len(header)} against "
            f"{len(COLUMNS)}: {sorted(set(COLUMNS) ^ set(header))} differ); write the "
            f"campaign to a new --output")


def row_truth(row: Mapping) -> str:
    """A row's truth ("in-class" for tables of campaigns without a truth axis)."""
    return row.get("truth") or "in-class"


def _flown_with(row: Mapping) -> tuple:
    return (row.get("backend") or "", row.get("model") or "", row.get("metric") or "")
