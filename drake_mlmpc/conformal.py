"""A calibrated tube: split conformal prediction of the planner's error, per flight.

The planner keeps knot k = 1..N of a plan outside every obstacle grown by the body's
radius R and a margin e_k (eq. ch6_p_2). Split conformal prediction (Vovk et al. 2005;
Angelopoulos & Bates 2021; for trajectories Lindemann et al. 2023) turns flights into a
margin with a finite-sample guarantee: each of n calibration flights scores one number,
q is the ceil((n + 1)(1 - delta))-th smallest (:func:`conformal_quantile`), and a new
flight exchangeable with them (drawn from the same distribution of courses, winds,
truths and noise, on the same configuration and back end, flying the same tube) scores
above q with probability <= delta (and >= delta - 1 / (n + 1) for continuous scores).
The guarantee is per flight, not per sample, and holds for no other distribution.

The score of the shipped tubes, ``score="flown"`` (:func:`flown_path_errors`), is the
largest distance of the *true* position from the path of the plan whose constrained
knots guard each instant, plus that path's sag into the grown obstacles; since
clearance is 1-Lipschitz, a flight that stays inside margin q, flying margins >= q,
touches no obstacle (docs/tube.md states the guarantee). The number of held-out flights
outside one calibrated tube is Beta-Binomial (:func:`beta_binomial_interval`).

Two older scores remain for comparison. ``score="horizon"``: the plan's k-step errors
e_k(t) = |p(t + k dt) - p_k(plan solved at t)|, normalised by s_k, the mean largest e_k
of a first, disjoint set of shape runs, the flight scoring max_k max_t e_k / s_k and the
tube being e_k = q s_k. ``score="within"``: the error to the plan being flown,
|p(t) - p_d(t)| (k = 0), which at knot 0 is the measured state's noise.

With ``normalisation="covariance"`` the errors are divided by the estimated force's
standard deviation sigma_F = sqrt(lambda_max(phi P phi^T)) (phi at hover) at the plan's
solve time, and the tube scales with it.

A tube is stored as an npz (the margins) with a JSON sidecar (delta, n, the conditions
and seeds, the project's version): :meth:`CalibratedTube.save`, :func:`load_tube`.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

import numpy as np

from .ccm.bounds import force_std


#: The shipped tube, ``tube: calibrated``'s default file on RTI: the flown-path tube
#: (score "flown") of the full method on RTI at 50 Hz over the binding courses (its
#: scope and conditions in its JSON).
SHIPPED_TUBE = os.path.join(os.path.dirname(__file__), "data", "tube_obstacles.npz")

#: The shipped tube of each back end that has one (Ipopt: re-planning at 5 Hz).
SHIPPED_TUBES = {"rti": SHIPPED_TUBE,
                 "ipopt": os.path.join(os.path.dirname(__file__), "data",
                                       "tube_obstacles_ipopt.npz")}

#: Plans solved before this [s] are not scored: the estimator starts from the model's
#: prior a_init, and the first plans predict with it (k-step errors of metres at 2 s in a
#: 12 m/s wind) until its first updates arrive. The tube is claimed from then on.
WARMUP = 0.5

#: The file format's version.
FORMAT = 1

#: The scores a tube may be calibrated on (see :class:`CalibratedTube`).
SCORES = ("flown", "horizon", "within")


class TubeFileError(ValueError):
    """A tube file that cannot be read; the message names the file."""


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


def plan_errors(times: np.ndarray, positions: np.ndarray, plans: np.ndarray,
                time_step: float) -> tuple:
    """The k-step position errors of every plan of a run.

    Args:
        times: (T,) log times [s]; positions: (T, 3) the vehicle's positions [m].
        plans: (S, 1 + 3 (N+1)) logged ``plan_positions`` rows [t_0, p_0, ..., p_N];
            repeated rows (a plan kept over a failed solve) count once.
        time_step: the plan's dt [s].
    Returns (starts (S',), errors (S', N+1)): e_k = |p(t_0 + k dt) - p_k| for k = 0..N
    (k = 0: the plan's start against the vehicle there), NaN past the end of the log.
    """
    plans = np.asarray(plans, dtype=float)
    starts, first = np.unique(plans[:, 0], return_index=True)
    knots = plans[first, 1:].reshape(len(first), -1, 3)
    N = knots.shape[1] - 1
    at = starts[:, None] + time_step * np.arange(N + 1)[None, :]
    actual = np.stack([np.interp(at, times, positions[:, i]) for i in range(3)], axis=-1)
    errors = np.linalg.norm(actual - knots, axis=-1)
    errors[at > times[-1] + 1e-9] = np.nan
    return starts, errors


@dataclass(frozen=True)
class ScoredErrors:
    """A run's errors from the warm-up on (:func:`scored_errors`).

    Fields: starts (S,) the scored plans' solve times [s]; errors (S, N+1) their e_k [m]
    (:func:`plan_errors`); times (T,) the scored log times [s] and within (T,) the error
    to the flown plan there, |p - p_d| [m]."""

    starts: np.ndarray
    errors: np.ndarray
    times: np.ndarray
    within: np.ndarray

    def largest(self, scale: Optional[np.ndarray] = None) -> np.ndarray:
        """The run's largest errors m_k, k = 0..N: m_0 = max_t |p - p_d|, m_k = max over
        the plans of e_k (NaN where no plan reached knot k inside the log).

        ``scale``: (T,) a per-sample normalisation on :attr:`times` (e.g. sigma_F); each
        error is divided by it (a plan's by its value at the solve time) before the maxima."""
        within, errors = self.within, self.errors
        if scale is not None:
            scale = np.maximum(np.asarray(scale, dtype=float), 1e-12)
            within = within / scale
            errors = errors / np.interp(self.starts, self.times, scale)[:, None]
        out = np.full(errors.shape[1], np.nan)
        out[0] = np.max(within) if len(within) else np.nan
        for k in range(1, errors.shape[1]):
            col = errors[:, k][np.isfinite(errors[:, k])]
            if len(col):
                out[k] = col.max()
        return out


def scored_errors(times: np.ndarray, positions: np.ndarray, desired: np.ndarray,
                  plans: np.ndarray, time_step: float, warmup: float = WARMUP) -> ScoredErrors:
    """The errors a tube is scored on: the k-step errors of the plans solved from ``warmup``
    [s] on and the error to the flown plan, |p(t) - p_d(t)|, from ``warmup`` on."""
    times = np.asarray(times, dtype=float)
    starts, errors = plan_errors(times, positions, plans, time_step)
    keep = starts >= warmup - 1e-9
    late = times >= warmup - 1e-9
    within = np.linalg.norm(np.asarray(positions) - np.asarray(desired)[:, 0:3], axis=1)
    return ScoredErrors(starts[keep], errors[keep], times[late], within[late])


@dataclass(frozen=True)
class FlownErrors:
    """The flown-path score of a run, per scored log sample (:func:`flown_path_errors`).

    Fields: times (T,) [s]; distance (T,) |p(t) - gamma_j(t)| [m], the true position's
    distance from the guarding plan's path; sag (T,) [m], how far that path point lies
    inside the obstacles inflated as the plan's knots were (body and tube); score (T,)
    their sum [m]; plan_times (T,) t_j, the guarding plan's solve time [s]."""

    times: np.ndarray
    distance: np.ndarray
    sag: np.ndarray
    score: np.ndarray
    plan_times: np.ndarray

    def largest(self) -> float:
        """The run's score: the largest over its samples (NaN with none scored)."""
        return float(np.max(self.score)) if len(self.score) else float("nan")


def flown_path_errors(times: np.ndarray, positions: np.ndarray, plans: np.ndarray,
                      velocities: np.ndarray, time_step: float, obstacles=(),
                      body_radius: float = 0.0, margins: Optional[np.ndarray] = None,
                      warmup: float = WARMUP) -> FlownErrors:
    """The score of ``score: flown`` tubes: how far the *true* position strays from the
    path the planner kept clear, at every logged instant t from ``warmup`` on.

    Knot 0 of a plan is the measured state and is not constrained (the obstacle rows start
    at knot 1), so the path that guards t is that of the latest plan j solved at or before
    t - dt: at offset t - t_j >= dt the path lies between two constrained knots. Its
    point gamma_j(t) is the cubic Hermite between the knots
    (:func:`~drake_mlmpc.references.hermite_position`, the path x_d(t) the controller is
    given), and

        score(t) = |p(t) - gamma_j(t)| + max_o max(0, e_j - c_o(gamma_j(t))),

    with c_o the body's clearance from obstacle o (surface distance minus ``body_radius``)
    and e_j the tube margin the plan's knots were inflated by (the smaller of the two
    knots'). The second term is the path's sag between knots (or a knot the solve left
    inside), measured, not bounded. Since clearance is 1-Lipschitz, c_o(p(t)) >=
    e_j - score(t): a flight whose score stays <= e everywhere, flying margins >= e,
    touches no obstacle at any logged instant.

    Args:
        times, positions: (T,), (T, 3) the log's times [s] and true positions [m].
        plans, velocities: the logged ``plan_positions`` (S, 1 + 3 (N+1)) and
            ``plan_velocities`` (S, 3 (N+1)) rows (a repeated row counts once).
        obstacles: the scenario's :class:`~drake_mlmpc.obstacles.Obstacle` s.
        margins: the logged ``tube_margins`` rows (S, N), e_bar_k at knots 1..N, on the
            plans' rows; None: no tube (zero).
    """
    from .references import hermite_position
    times, positions = np.asarray(times, dtype=float), np.asarray(positions, dtype=float)
    plans, velocities = np.asarray(plans, dtype=float), np.asarray(velocities, dtype=float)
    starts, first = np.unique(plans[:, 0], return_index=True)
    knots = plans[first, 1:].reshape(len(first), -1, 3)
    slopes = velocities[first].reshape(len(first), -1, 3)
    N = knots.shape[1] - 1
    tube = (np.zeros((len(first), N)) if margins is None
            else np.asarray(margins, dtype=float)[first].reshape(len(first), N))
    late = times >= warmup - 1e-9
    j = np.searchsorted(starts, times - time_step + 1e-9, side="right") - 1
    keep = late & (j >= 0)
    t, p, j = times[keep], positions[keep], j[keep]
    offset = np.clip((t - starts[j]) / time_step, 0.0, N)
    k = np.minimum(np.floor(offset).astype(int), N - 1)
    frac = offset - k
    gamma = hermite_position(knots[j, k], slopes[j, k], knots[j, k + 1], slopes[j, k + 1],
                             time_step, frac)
    distance = np.linalg.norm(p - gamma, axis=1)
    e = np.minimum(tube[j, np.maximum(k - 1, 0)], tube[j, np.minimum(k, N - 1)])
    sag = np.zeros(len(t))
    for o in obstacles:
        sag = np.maximum(sag, e - o.clearance(gamma, body_radius))
    return FlownErrors(t, distance, sag, distance + sag, starts[j])


def run_plan_errors(times: np.ndarray, positions: np.ndarray, desired: np.ndarray,
                    plans: np.ndarray, time_step: float,
                    scale: Optional[np.ndarray] = None, warmup: float = WARMUP) -> np.ndarray:
    """A run's largest errors m_k, k = 0..N, from ``warmup`` [s] on
    (:meth:`ScoredErrors.largest`); ``scale`` (T,) is given on the whole log's times."""
    scored = scored_errors(times, positions, desired, plans, time_step, warmup)
    if scale is not None:
        scale = np.asarray(scale, dtype=float)[np.asarray(times) >= warmup - 1e-9]
    return scored.largest(scale)


def format_errors(values: np.ndarray) -> str:
    """A run's m_k as one campaign-table cell (space-separated)."""
    return " ".join(f"{v:.6g}" for v in np.asarray(values, dtype=float))


def parse_errors(cell) -> np.ndarray:
    """The m_k of a campaign-table cell (empty: an empty array)."""
    if cell is None or (isinstance(cell, float) and math.isnan(cell)) or str(cell).strip() == "":
        return np.zeros(0)
    return np.array([float(v) for v in str(cell).split()])


def run_scores(maxima: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Per run, r = max_k m_k / s_k (NaN entries, past the log's end, are skipped;
    a run with no finite entry scores inf)."""
    maxima = np.atleast_2d(np.asarray(maxima, dtype=float))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = maxima / np.asarray(scale, dtype=float)[None, :]
    ratio = np.where(np.isfinite(ratio), ratio, -np.inf)
    score = ratio.max(axis=1)
    return np.where(score == -np.inf, np.inf, score)


@dataclass(frozen=True)
class CalibratedTube:
    """A split-conformal tube of the plan's position error (see the module's docstring).

    Fields:
        margins: (N+1,) e_k [m] for k = 0..N (k = 0: the error to the flown plan); with
            ``normalisation == "covariance"``, per unit of sigma_F [m/N].
        time_step: the plans' dt [s].
        delta: the miscoverage the tube was calibrated for [-].
        n: calibration runs [-]; quantile: q, the conformal quantile of their scores [-].
        scale: (N+1,) the normalisation s_k from the shape runs [m].
        normalisation: "none" or "covariance".
        score: "flown" (the shipped kind): the score is the run's largest flown-path
            error (:func:`flown_path_errors`: the true position against the path of the
            plan whose constrained knots guard each instant, plus that path's sag) and
            every knot is inflated by the one margin q [m]; "horizon": the tube claims
            every k (the score is the largest normalised e_k over k = 0..N); "within":
            it claims only the error to the flown plan (k = 0, the score is m_0, which
            at knot 0 is the sensor noise) with one margin.
        metadata: the calibration's conditions (spec, seeds, version, wall time, ...).
    """

    margins: np.ndarray
    time_step: float
    delta: float
    n: int
    quantile: float
    scale: np.ndarray
    normalisation: str = "none"
    metadata: dict = field(default_factory=dict)
    force_basis: Optional[np.ndarray] = None
    score: str = "horizon"

    def __post_init__(self):
        m = np.asarray(self.margins, dtype=float)
        if m.ndim != 1 or len(m) < 2 or not np.all(np.isfinite(m)) or np.any(m < 0):
            raise ValueError(f"margins must be (N+1,) finite and non-negative, got {m!r}")
        if self.normalisation not in ("none", "covariance"):
            raise ValueError(f"normalisation must be 'none' or 'covariance', "
                             f"got {self.normalisation!r}")
        if self.score not in SCORES:
            raise ValueError(f"score must be one of {SCORES}, got {self.score!r}")
        if self.score == "flown" and self.normalisation != "none":
            raise ValueError(f"a 'flown' tube is in metres: normalisation must be 'none', "
                             f"got {self.normalisation!r}")
        if not self.time_step > 0:
            raise ValueError(f"time_step must be positive [s], got {self.time_step!r}")

    @property
    def horizon(self) -> int:
        return len(self.margins) - 1

    def with_basis(self, phi_hover: np.ndarray) -> "CalibratedTube":
        """The tube with phi at hover (3 x h) for sigma_F (covariance normalisation)."""
        from dataclasses import replace
        return replace(self, force_basis=np.asarray(phi_hover, dtype=float))

    def force_std(self, P: np.ndarray) -> float:
        """sigma_F = sqrt(lambda_max(phi P phi^T)) [N] (needs :meth:`with_basis`)."""
        if self.force_basis is None:
            raise ValueError("a covariance-normalised tube needs phi at hover: with_basis()")
        return force_std(self.force_basis, P)

    def __call__(self, offsets, a_hat=None, P=None) -> np.ndarray:
        """The margins at ``offsets`` [s] after the plan's solve, interpolated between
        knots (the planner's interface: (offsets, a_hat, P) -> e_bar)."""
        knots = self.time_step * np.arange(len(self.margins))
        out = np.interp(np.asarray(offsets, dtype=float), knots, self.margins)
        if self.normalisation == "covariance":
            out = out * self.force_std(P)
        return out

    def save(self, path: str) -> None:
        """Writes the npz (margins, scale and the metadata as JSON inside) atomically, and
        the same metadata as a readable JSON sidecar (same name, .json)."""
        from .npzfile import save_npz
        folder = os.path.dirname(os.path.abspath(path))
        os.makedirs(folder, exist_ok=True)
        meta = dict(self.metadata, format_version=FORMAT, delta=self.delta, n=self.n,
                    quantile=self.quantile, time_step=self.time_step,
                    normalisation=self.normalisation, score=self.score,
                    margins_m=[round(float(v), 6) for v in self.margins],
                    scale_m=[round(float(v), 6) for v in self.scale])
        save_npz(path, {"margins": np.asarray(self.margins, dtype=float),
                        "scale": np.asarray(self.scale, dtype=float)}, meta)
        from .outputs import write_text
        write_text(sidecar(path), json.dumps(meta, indent=1, sort_keys=True) + "\n")


def sidecar(path: str) -> str:
    """The JSON metadata file of a tube file."""
    root, _ = os.path.splitext(path)
    return root + ".json"


def load_tube(path: Optional[str] = None) -> CalibratedTube:
    """Reads a tube file written by :meth:`CalibratedTube.save` (None: the shipped one)."""
    from .npzfile import load_npz
    path = SHIPPED_TUBE if path is None else path
    arrays, meta = load_npz(path, TubeFileError, "tube", FORMAT)
    try:
        return CalibratedTube(
            arrays["margins"], float(meta["time_step"]), float(meta["delta"]), int(meta["n"]),
            float(meta["quantile"]), arrays["scale"], str(meta.get("normalisation", "none")),
            {k: v for k, v in meta.items() if k not in ("margins_m", "scale_m")},
            score=str(meta.get("score", "horizon")))
    except (KeyError, TypeError, ValueError) as err:
        raise TubeFileError(f"{path}: not a tube file ({err!r})") from err


def calibrate(shape_maxima: Optional[np.ndarray], maxima: np.ndarray, delta: float,
              time_step: float, normalisation: str = "none",
              metadata: Optional[Mapping] = None, score: str = "horizon",
              scale: Optional[np.ndarray] = None,
              horizon: Optional[int] = None) -> CalibratedTube:
    """The tube from the shape runs' and the calibration runs' m_k ((runs, N+1) each):
    s_k = the shape runs' mean m_k, q = the conformal quantile of the calibration scores,
    e_k = q s_k. With ``score="within"`` only m_0 is scored and every knot gets q s_0.
    ``scale``: a given s_k instead of the shape runs' (e.g. an earlier tube's, to
    recalibrate on flights flown with that tube; ``shape_maxima`` is then None).

    With ``score="flown"`` ``maxima`` is each run's flown-path score (runs,) [m], no shape
    runs are needed (None), and the tube is q at every knot 0..``horizon``."""
    if score == "flown":
        if horizon is None or horizon < 1:
            raise ValueError(f"a 'flown' tube needs the plan's horizon N >= 1, got {horizon!r}")
        scores = np.asarray(maxima, dtype=float).ravel()
        q = conformal_quantile(np.where(np.isfinite(scores), scores, np.inf), delta)
        if not math.isfinite(q):
            raise ValueError(f"the conformal quantile is infinite: more than a fraction "
                             f"{delta:g} of the calibration runs crashed or logged no plan")
        ones = np.ones(int(horizon) + 1)
        return CalibratedTube(q * ones, float(time_step), float(delta), int(len(scores)), q,
                              ones, normalisation, dict(metadata or {}), score=score)
    maxima = np.atleast_2d(np.asarray(maxima, dtype=float))
    if scale is None:
        shape_maxima = np.atleast_2d(np.asarray(shape_maxima, dtype=float))
        if shape_maxima.shape[1] != maxima.shape[1]:
            raise ValueError(f"shape runs have {shape_maxima.shape[1]} knots, calibration "
                             f"runs {maxima.shape[1]}")
        with np.errstate(invalid="ignore"):
            scale = np.nanmean(np.where(np.isfinite(shape_maxima), shape_maxima, np.nan),
                               axis=0)
    scale = np.asarray(scale, dtype=float)
    if len(scale) != maxima.shape[1]:
        raise ValueError(f"the normalisation has {len(scale)} knots, the runs {maxima.shape[1]}")
    if not np.all(np.isfinite(scale) & (scale > 0)):
        raise ValueError(f"the shape runs give no positive normalisation at every knot: {scale}")
    if score == "within":
        scale = np.full_like(scale, scale[0])
        maxima = maxima[:, :1]
    q = conformal_quantile(run_scores(maxima, scale[:maxima.shape[1]]), delta)
    if not math.isfinite(q):
        raise ValueError(f"the conformal quantile is infinite: more than a fraction {delta:g} "
                         f"of the calibration runs crashed or logged no plan")
    return CalibratedTube(q * scale, float(time_step), float(delta), int(len(maxima)), q,
                          scale, normalisation, dict(metadata or {}), score=score)


def exceeded(tube: CalibratedTube, maxima: np.ndarray) -> np.ndarray:
    """Per run, whether any m_k left the tube (0/1); NaN m_k (past the log) are skipped,
    a run with none finite counts as exceeded. ``maxima``: (runs, N+1) m_k, of which a
    "within" tube reads m_0 only; for a "flown" tube the runs' flown-path scores (runs,)."""
    maxima = np.atleast_2d(np.asarray(maxima, dtype=float))
    if tube.score == "flown":
        maxima = maxima.reshape(-1, 1)
    if tube.score in ("within", "flown"):
        maxima = maxima[:, :1]
    return (run_scores(maxima, tube.margins[:maxima.shape[1]]) > 1.0).astype(int)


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


# -- from a campaign's table ------------------------------------------------------------------

def _column(rows: Sequence[Mapping], normalisation: str, score: str = "horizon") -> np.ndarray:
    if score == "flown":  # one number per run; a crashed run (or none logged) scores inf
        out = []
        for row in rows:
            value = row.get("flown_error")
            ok = value not in (None, "") and not int(row.get("crashed", 0) or 0)
            out.append(float(value) if ok else np.inf)
        if not any(np.isfinite(out)):
            raise ValueError("no run of the table logged 'flown_error' (an ML-MPC campaign "
                             "with obstacles?)")
        return np.where(np.isnan(out), np.inf, out)
    key = "plan_errors_cov" if normalisation == "covariance" else "plan_errors"
    out = []
    for row in rows:
        values = parse_errors(row.get(key)) if not int(row.get("crashed", 0) or 0) else None
        out.append(values)
    width = max((len(v) for v in out if v is not None and len(v)), default=0)
    if width == 0:
        raise ValueError(f"no run of the table logged '{key}' (is it an ML-MPC campaign?)")
    # A crashed run, or one without plans, has no finite error: it scores inf.
    return np.array([v if v is not None and len(v) == width else np.full(width, np.nan)
                     for v in out])


def split_rows(rows: Sequence[Mapping], seeds: Sequence[int], shape_runs: int):
    """(shape rows, calibration rows): the runs of the first ``shape_runs`` of the spec's
    ``seeds`` fix the normalisation, the rest are calibration scores."""
    seeds = list(seeds)
    if not 1 <= shape_runs < len(seeds):
        raise ValueError(f"shape_runs must lie in [1, {len(seeds) - 1}] for {len(seeds)} "
                         f"seeds, got {shape_runs!r}")
    shape_seeds = set(seeds[:shape_runs])
    shape = [r for r in rows if int(r["seed"]) in shape_seeds]
    rest = [r for r in rows if int(r["seed"]) not in shape_seeds]
    return shape, rest


def calibrate_rows(rows: Sequence[Mapping], seeds: Sequence[int], delta: float,
                   time_step: float, shape_runs: int, normalisation: str = "none",
                   metadata: Optional[Mapping] = None, score: str = "horizon",
                   scale: Optional[np.ndarray] = None,
                   horizon: Optional[int] = None) -> CalibratedTube:
    """:func:`calibrate` on a campaign's rows (one configuration, one back end); with a
    given ``scale``, or ``score="flown"``, every row is a calibration score
    (``shape_runs`` is ignored)."""
    for key in ("configuration", "backend"):
        values = sorted({str(r[key]) for r in rows})
        if len(values) != 1:
            raise ValueError(f"a tube is calibrated for one {key}; the table holds {values}")
    whole = scale is not None or score == "flown"
    shape, rest = ([], list(rows)) if whole else split_rows(rows, seeds, shape_runs)
    meta = dict(metadata or {}, configuration=str(rows[0]["configuration"]),
                backend=str(rows[0]["backend"]), warmup_s=WARMUP,
                shape_runs=len(shape), crashed_runs=int(sum(int(r.get("crashed", 0) or 0)
                                                           for r in rows)))
    return calibrate(None if whole else _column(shape, normalisation),
                     _column(rest, normalisation, score), delta, time_step, normalisation, meta,
                     score, scale, horizon)


def coverage_lines(rows: Sequence[Mapping], tubes: Mapping[str, CalibratedTube]) -> list:
    """A table of each tube's miscoverage on ``rows`` (the fraction of runs with any error
    outside the tube, with its Clopper-Pearson 95 % interval and the Binomial(n, delta)
    range a valid tube's fraction lies in: Beta-Binomial for a tube that knows its n,
    :func:`beta_binomial_interval`) and the heuristic tube's on the same runs."""
    n = len(rows)
    lines = [f"{'tube':<28}{'delta':>7}{'runs':>6}{'left it':>9}{'fraction [95% CI]':>24}"
             f"{'valid range':>16}{'width 0 / 1 s / 2 s [m]':>26}"]
    for name, tube in tubes.items():
        out = exceeded(tube, _column(rows, tube.normalisation, tube.score))
        k = int(out.sum())
        lo, hi = proportion_ci(k, n)
        blo, bhi = (beta_binomial_interval(n, tube.n, tube.delta) if tube.n >= 1
                    else binomial_interval(n, tube.delta))
        m = tube.margins
        mid = m[min(len(m) - 1, int(round(1.0 / tube.time_step)))]
        width = (f"{m[0]:.3f} / {mid:.3f} / {m[-1]:.3f}" if tube.normalisation == "none"
                 else "x sigma_F")
        label = os.path.basename(name)[:27]  # a file's name, not its folder
        lines.append(f"{label:<28}{tube.delta:>7g}{n:>6d}{k:>9d}"
                     f"{f'{k / n:.3f} [{lo:.3f},{hi:.3f}]':>24}{f'[{blo:.3f},{bhi:.3f}]':>16}"
                     f"{width:>26}")
    h = [r.get("heuristic_tube_exceeded") for r in rows]
    h = np.array([float(v) if v not in (None, "") else np.nan for v in h], dtype=float)
    if np.any(np.isfinite(h)):
        ok = np.isfinite(h)
        k = int(np.nansum(h))
        lo, hi = proportion_ci(k, int(ok.sum()))
        w = np.array([float(r.get("heuristic_tube_width") or np.nan) for r in rows])
        lines.append(f"{'heuristic (flown P)':<28}{'0.05':>7}{int(ok.sum()):>6d}{k:>9d}"
                     f"{f'{k / ok.sum():.3f} [{lo:.3f},{hi:.3f}]':>24}{'-':>16}"
                     f"{f'- / - / {np.nanmean(w):.3f}':>26}")
    return lines
