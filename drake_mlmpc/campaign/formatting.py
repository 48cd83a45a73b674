"""The campaign summary as text: the accuracy table, the worst-case and faults table, and
the configuration x truth pivots, each within 100 columns."""

from __future__ import annotations

import math
import textwrap
from typing import List, Mapping, Optional, Sequence

from ..flight.configurations import names as registered
from ..report.tables import NOT_A_NUMBER, number_cell

#: A cell with fewer runs (or pairs) than this is flagged "*": its interval says little.
FEW_RUNS = 5


def _interval(mean: float, lo: float, hi: float, head: int, digits: int) -> str:
    """ "mean [lo, hi]", the mean right-aligned in ``head`` characters; "n/a" in the same
    width when the mean is not finite."""
    if not math.isfinite(float(mean)):
        return f"{NOT_A_NUMBER:>{head + 2 * digits + 9}}"
    return f"{mean:>{head}.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


#: What the reference's own row reads in the ratio column: its ratio to itself is 1 by
#: definition, not a result.
REFERENCE_CELL = "1 (reference)"


def _self_paired(summary: Sequence[Mapping]) -> list:
    """The configurations whose every paired cell is exactly 1 [1, 1] with none below 1:
    what the reference's own rows read (each of its runs pairs with itself)."""
    exact, other = set(), set()
    for s in summary:
        if not s.get("ratio_pairs"):
            continue
        ones = (s["ratio_mean"] == s["ratio_lo"] == s["ratio_hi"] == 1.0
                and s["ratio_better"] == 0.0)
        (exact if ones else other).add(s["configuration"])
    return sorted(exact - other)


def _reference_line(reference: Optional[str], candidates: Sequence[str]) -> List[str]:
    """The line above the accuracy table that names the reference of "RMSE / ref" (wrapped
    within 100 columns)."""
    if reference is not None:
        line = (f"ref = {reference}: RMSE / ref pairs each run with {reference}'s on the same "
                f"seed and wind")
    elif candidates:
        line = (f"ref = the reference configuration, one of {', '.join(candidates)} (their "
                f"RMSEs are identical on every pair)")
    else:
        line = "ref = the reference configuration (none of its runs paired)"
    return textwrap.wrap(line, 100, subsequent_indent="  ")


def format_summary(summary: Sequence[Mapping], reference: Optional[str] = None) -> str:
    """The summary as two fixed-width tables within 100 columns. First the accuracy: RMSE
    [m] as mean [95 % interval] and the paired RMSE ratio to the reference (where there is
    one) with the fraction of pairs it was below 1, under a line that names the reference;
    the reference's own rows read :data:`REFERENCE_CELL` there, not their ratio to
    themselves. ``reference`` is the configuration the ratios were paired against (None:
    the one configuration whose every ratio is exactly 1 [1, 1], what a configuration
    paired with itself reads). Then the worst case and the faults:
    the maximum error [m] as mean [95 % interval], crashes, obstacle contacts, fallbacks
    and saturated samples per run (means), and the tube coverage (mean; "-" for a
    configuration that claims no tube). A cell of fewer than :data:`FEW_RUNS` runs (or
    paired runs) is flagged "*" after its count of runs, a number that is not finite reads "n/a"
    (:func:`~drake_mlmpc.campaign.statistics.grid_notes` says what the flags mean, and
    which runs crashed or touched an obstacle)."""
    paired = any("ratio_mean" in s for s in summary)
    candidates = _self_paired(summary) if paired and reference is None else []
    if paired and reference is None and len(candidates) == 1:
        reference = candidates[0]
    # The reference's rows, marked before the configurations are labelled with back ends.
    summary = [dict(s, is_reference=paired and s["configuration"] == reference)
               for s in summary]
    several_backends = len({s.get("backend") for s in summary}) > 1
    if several_backends:  # label each row with its back end
        summary = [dict(s, configuration=f"{s['configuration']}/{s['backend']}") for s in summary]

    def key(s) -> str:
        return f"{s['scenario'][:14]:<15}{s['truth'][:10]:<11}{s['configuration'][:18]:<19}"

    head = f"{'scenario':<15}{'truth':<11}{'configuration':<19}{'runs':>5}{'RMSE mean [95% CI]':>25}"
    if paired:
        head += f"{'RMSE / ref [95% CI]':>20}{'<1':>5}"
    lines = (_reference_line(reference, candidates) if paired else []) + [head]
    for s in summary:
        pairs = s.get("ratio_pairs") or 0
        few = s["runs"] < FEW_RUNS or (paired and 0 < pairs < FEW_RUNS)
        runs = f"{s['runs']:>4d}*" if few else f"{s['runs']:>5d}"
        line = f"{key(s)}{runs}{_interval(s['rmse_mean'], s['rmse_lo'], s['rmse_hi'], 9, 4)}"
        if paired:
            # The ratio's interval is 19 characters wide (the runs' cell is 5, the RMSE's 26).
            if s["is_reference"]:
                line += f"{REFERENCE_CELL:>19}{'-':>5}"
            elif pairs:
                line += (_interval(s["ratio_mean"], s["ratio_lo"], s["ratio_hi"], 6, 2)
                         + f"{s['ratio_better']:>5.2f}")
            else:
                line += f"{'-':>19}{'-':>5}"
        lines.append(line)
    lines += ["", f"{'scenario':<15}{'truth':<11}{'configuration':<19}"
              f"{'max err mean [95% CI]':>23}{'crash':>6}{'cont':>5}{'fallb':>6}{'sat':>6}"
              f"{'cover':>7}"]
    for s in summary:
        lines.append(f"{key(s)}"
                     f"{_interval(s['max_error_mean'], s['max_error_lo'], s['max_error_hi'], 7, 3)}"
                     f"{s['crashes']:>6d}{s['contacts']:>5d}{number_cell(s['fallbacks_mean'], 6, 1)}"
                     f"{number_cell(s['saturated_mean'], 6, 0)}"
                     f"{number_cell(s['coverage_mean'], 7, 3, missing='-')}")
    return "\n".join(lines)


def format_pivot(summary: Sequence[Mapping], value: str = "rmse",
                 truths: Optional[Sequence[str]] = None) -> str:
    """One table per scenario: a row per configuration, a column per truth, each cell the
    mean of ``value`` (a metric the summary gives a mean of, "rmse" or "settled_error", or
    "ratio") with
    its 95 % interval; within 100 columns (truths that do not fit follow in a second block).
    Configurations are in registry order; truths in the order ``truths`` gives (default:
    the summary's). A cell of fewer than :data:`FEW_RUNS` runs (pairs, for the ratio) is
    flagged "*", one with no finite value reads "n/a"."""
    order = {name: i for i, name in enumerate(registered())}
    scenarios = list(dict.fromkeys(s["scenario"] for s in summary))
    truths = list(truths) if truths is not None else \
        list(dict.fromkeys(s["truth"] for s in summary))
    configs = sorted({s["configuration"] for s in summary}, key=lambda c: (order.get(c, 99), c))
    cells = {(s["scenario"], s["truth"], s["configuration"]): s for s in summary}
    digits = 2 if value == "ratio" else 4
    width = 24 if value != "ratio" else 18
    # As many truths side by side as fit in 100 columns; the others in a block below.
    per_block = max(1, (100 - 14) // width)
    blocks = [truths[i:i + per_block] for i in range(0, len(truths), per_block)] or [[]]
    lines = []
    for scenario in scenarios:
        lines.append(f"{scenario}: {value} mean [95% CI]")
        for block in blocks:
            lines.append(f"{'configuration':<14}"
                         + "".join(f"{t[:width - 1]:>{width}}" for t in block))
            for config in configs:
                row = f"{config[:13]:<14}"
                for truth in block:
                    s = cells.get((scenario, truth, config))
                    if s is None or value == "ratio" and not s.get("ratio_pairs"):
                        row += f"{'-':>{width}}"
                        continue
                    mean, lo, hi = (s[f"{value}_mean"], s[f"{value}_lo"], s[f"{value}_hi"])
                    text = (f"{mean:.{digits}f} [{lo:.{digits}f},{hi:.{digits}f}]"
                            if math.isfinite(mean) else NOT_A_NUMBER)
                    n = s.get("ratio_pairs", 0) if value == "ratio" else s["runs"]
                    row += f"{text + ('*' if n < FEW_RUNS else ''):>{width}}"
                lines.append(row)
        lines.append("")
    return "\n".join(lines).rstrip()
