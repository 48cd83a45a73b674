"""What a tube is scored on: a run's errors against its plans (the flown path, the k-step
errors, the error to the flown plan), the force's standard deviation the covariance
normalisation divides by, and a run's plan-error metrics against each tube.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

#: Plans solved before this [s] are not scored: the estimator starts from the model's
#: prior a_init, and the first plans predict with it (k-step errors of metres at 2 s in a
#: 12 m/s wind) until its first updates arrive. The tube is claimed from then on.
WARMUP = 0.5


#: The scores a tube may be calibrated on (see :class:`CalibratedTube`).
SCORES = ("flown", "horizon", "within")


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
    (:func:`~drake_mlmpc.model.trajectories.hermite_position`, the path x_d(t) the controller is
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
        obstacles: the scenario's :class:`~drake_mlmpc.model.obstacles.Obstacle` s.
        margins: the logged ``tube_margins`` rows (S, N), e_bar_k at knots 1..N, on the
            plans' rows; None: no tube (zero).
    """
    from ..model.trajectories import hermite_position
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


def force_std(phi: np.ndarray, P: np.ndarray) -> float:
    """sigma_F = sqrt(lambda_max(phi P phi^T)) [N]: the largest standard deviation of the
    estimated force phi a_hat when a_hat has covariance P (phi 3 x h)."""
    P = 0.5 * (np.asarray(P, dtype=float) + np.asarray(P, dtype=float).T)
    return math.sqrt(max(float(np.linalg.eigvalsh(phi @ P @ phi.T)[-1]), 0.0))


