"""What a calibration's n scores give: split conformal prediction's rank and quantile, and
the intervals of a miscoverage (Binomial, Beta-Binomial, Clopper-Pearson).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np


def conformal_rank(n: int, delta: float) -> int:
    """k = ceil((n + 1)(1 - delta)), the rank of split conformal prediction's quantile.

    Raises ValueError when n calibration scores are too few for 1 - delta (k > n)."""
    if not 0 < delta < 1:
        raise ValueError(f"delta must lie in (0, 1), got {delta!r}")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be a positive count of calibration scores, got {n!r}")
    # The small epsilon keeps (n + 1)(1 - delta) = an integer from rounding up.
    k = int(math.ceil((n + 1) * (1 - delta) - 1e-9))
    if k > n:
        need = int(math.ceil((1 - delta) / delta - 1e-9))
        raise ValueError(f"{n} calibration scores cannot give 1 - delta = {1 - delta:g}: "
                         f"split conformal prediction needs n >= {need}")
    return k


def conformal_quantile(scores: Sequence[float], delta: float) -> float:
    """The ceil((n + 1)(1 - delta))-th smallest of the n ``scores``: a new exchangeable
    score is <= it with probability >= 1 - delta. Non-finite scores (a crashed run) count
    as the largest."""
    s = np.asarray(scores, dtype=float).ravel()
    s = np.where(np.isfinite(s), s, np.inf)
    k = conformal_rank(len(s), delta)
    return float(np.sort(s)[k - 1])


def binomial_interval(n: int, delta: float, confidence: float = 0.95) -> tuple:
    """The central ``confidence`` interval of the miscoverage fraction of n runs when
    each leaves the tube with probability delta (Binomial(n, delta) / n)."""
    from scipy.stats import binom
    lo, hi = binom.interval(confidence, n, delta)
    return float(lo) / n, float(hi) / n


def beta_binomial_interval(n_test: int, n: int, delta: float,
                           confidence: float = 0.95) -> tuple:
    """The central ``confidence`` range of the held-out miscoverage fraction of ``n_test``
    runs for *one* tube calibrated on n exchangeable runs: its miscoverage is
    Beta(n + 1 - k, k) with k = ceil((n + 1)(1 - delta)) (the quantile's rank), so the
    number of held-out runs outside it is Beta-Binomial(n_test, n + 1 - k, k), wider than
    Binomial(n_test, delta), which ignores that the tube itself was drawn."""
    from scipy.stats import betabinom
    k = conformal_rank(n, delta)
    lo, hi = betabinom.interval(confidence, int(n_test), n + 1 - k, k)
    return float(lo) / n_test, float(hi) / n_test


def proportion_ci(k: int, n: int, confidence: float = 0.95) -> tuple:
    """Clopper-Pearson interval of a fraction k / n."""
    from scipy.stats import binomtest
    ci = binomtest(int(k), int(n)).proportion_ci(confidence, method="exact")
    return float(ci.low), float(ci.high)
