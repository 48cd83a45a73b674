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
from typing import Dict, Mapping, Optional, Sequence

import numpy as np

from ..core.files import load_npz, save_npz, shipped, shipped_or, write_text
from .intervals import beta_binomial_interval, binomial_interval, conformal_quantile, proportion_ci
from .scores import (SCORES, WARMUP, flown_path_errors, force_std, format_errors, parse_errors,
                     run_scores, scored_errors)

#: The shipped tube, ``tube: calibrated``'s default file on RTI: the flown-path tube
#: (score "flown") of the full method on RTI at 50 Hz over the binding courses (its
#: scope and conditions in its JSON).
SHIPPED_NAME = "tube_obstacles.npz"
SHIPPED_TUBE = shipped(SHIPPED_NAME)

#: The shipped tube of each back end that has one (Ipopt: re-planning at 5 Hz).
SHIPPED_TUBES = {"rti": SHIPPED_TUBE,
                 "ipopt": shipped("tube_obstacles_ipopt.npz")}


#: The file format's version.
FORMAT = 1


class TubeFileError(ValueError):
    """A tube file that cannot be read; the message names the file."""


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
        folder = os.path.dirname(os.path.abspath(path))
        os.makedirs(folder, exist_ok=True)
        meta = dict(self.metadata, format_version=FORMAT, delta=self.delta, n=self.n,
                    quantile=self.quantile, time_step=self.time_step,
                    normalisation=self.normalisation, score=self.score,
                    margins_m=[round(float(v), 6) for v in self.margins],
                    scale_m=[round(float(v), 6) for v in self.scale])
        save_npz(path, {"margins": np.asarray(self.margins, dtype=float),
                        "scale": np.asarray(self.scale, dtype=float)}, meta)
        write_text(sidecar(path), json.dumps(meta, indent=1, sort_keys=True) + "\n")


def sidecar(path: str) -> str:
    """The JSON metadata file of a tube file."""
    root, _ = os.path.splitext(path)
    return root + ".json"


def load_tube(path: Optional[str] = None) -> CalibratedTube:
    """Reads a tube file written by :meth:`CalibratedTube.save` (None: the shipped one)."""
    path = shipped_or(path, SHIPPED_NAME)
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


def plan_error_metrics(result, scenario, tubes: Dict[str, object]) -> Dict[str, object]:
    """The tube metrics of :func:`run_metrics`: ``plan_errors`` (and ``plan_errors_cov``),
    with logged plan velocities ``flown_error`` (the run's flown-path score,
    :func:`~drake_mlmpc.tube.scores.flown_path_errors`) and ``flown_sag`` (its sag part), on
    obstacles ``tube_clearance`` (the least body clearance minus the margin flown at that
    instant: near 0 where the inflated constraint binds), and each tube's
    ``{name}_tube_exceeded`` and ``{name}_tube_width``. ``result``: a
    :class:`~drake_mlmpc.flight.simulation.RunResult`; ``scenario``: its
    :class:`~drake_mlmpc.scenario.scenario.Scenario`."""
    sig = result.signals
    dt, period = scenario.mpc.time_step, scenario.mpc.period
    scored = scored_errors(result.times, result.states[:, 0:3], sig["desired_state"],
                           sig["plan_positions"], dt)
    maxima = scored.largest()
    out: Dict[str, object] = {"plan_errors": format_errors(maxima)}
    body = scenario.simulated_quadrotor.body_radius
    margins = sig.get("tube_margins")
    flown = None
    if "plan_velocities" in sig:
        flown = flown_path_errors(result.times, result.states[:, 0:3], sig["plan_positions"],
                                  sig["plan_velocities"], dt, scenario.obstacles, body,
                                  margins)
        out["flown_error"] = flown.largest()
        out["flown_sag"] = float(np.max(flown.sag)) if len(flown.sag) else float("nan")
    late = result.times >= WARMUP - 1e-9
    if scenario.obstacles:
        # The margin flown at each instant: the last re-plan's knot-1 margin.
        at = result.signal_times.get("tube_margins", result.solve_log_times)
        row = np.searchsorted(at, result.times, side="right") - 1
        e = (np.zeros(len(result.times)) if margins is None
             else np.where(row >= 0, margins[np.maximum(row, 0), 0], 0.0))
        clear = np.min([o.clearance(result.states[:, 0:3], body) for o in scenario.obstacles],
                       axis=0)
        out["tube_clearance"] = float(np.min((clear - e)[late]))
    if "covariance" not in sig or "adaptation" not in sig:
        return out
    h = int(round(np.sqrt(sig["covariance"].shape[1])))
    Ps, a_hats = sig["covariance"][late].reshape(-1, h, h), sig["adaptation"][late]
    phi = next((t.phi_hover for t in tubes.values()
                if getattr(t, "phi_hover", None) is not None), None)
    if phi is not None:
        sigma = np.array([force_std(phi, P) for P in Ps])
        out["plan_errors_cov"] = format_errors(scored.largest(sigma))
    at_start = np.clip(np.searchsorted(scored.times, scored.starts - 1e-9), 0,
                       len(scored.times) - 1)
    offsets = dt * np.arange(scored.errors.shape[1])
    tau = np.mod(scored.times, period)
    errors = scored.errors[:, 1:]
    for name, t in tubes.items():
        radii = np.array([t(offsets, a_hats[i], Ps[i]) for i in at_start]
                         ).reshape(len(at_start), len(offsets))
        if isinstance(t, CalibratedTube):  # what its calibration scored, as it scored it
            if t.score == "flown":
                runs = np.array([flown.largest() if flown is not None else np.inf])
            elif t.normalisation == "covariance":
                runs = scored.largest(np.array([force_std(phi, P) for P in Ps]))
            else:
                runs = maxima
            beyond = bool(exceeded(t, runs)[0])
        else:  # the heuristic tube claims every knot and the error to the flown plan
            beyond = bool(np.any((errors > radii[:, 1:]) & np.isfinite(errors)))
            r0 = np.array([t(np.array([tt]), a, P)[0] for tt, a, P in zip(tau, a_hats, Ps)])
            beyond = beyond or bool(np.any(scored.within > r0))
        out[f"{name}_tube_exceeded"] = int(beyond)
        out[f"{name}_tube_width"] = float(np.mean(radii[:, -1])) if len(radii) else float("nan")
    return out
