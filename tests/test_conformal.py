"""The calibrated tube: the conformal quantile rule on synthetic exchangeable data (coverage
within its finite-sample bounds, an off-by-one caught), the plan's k-step errors against
hand values, the tube file, and how a configuration picks its tube."""

from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.tube.calibrated import (CalibratedTube, TubeFileError, calibrate, exceeded,
                                         load_tube)
from drake_mlmpc.tube.intervals import (binomial_interval, conformal_quantile, conformal_rank,
                                        proportion_ci)
from drake_mlmpc.tube.scores import plan_errors, run_plan_errors, run_scores


def test_conformal_rank():
    assert conformal_rank(19, 0.1) == 18
    assert conformal_rank(400, 0.05) == 381  # ceil(401 * 0.95) = ceil(380.95)
    assert conformal_rank(399, 0.05) == 380  # (n + 1)(1 - delta) = 380 exactly
    with pytest.raises(ValueError, match="5 calibration scores cannot give"):
        conformal_rank(5, 0.05)
    with pytest.raises(ValueError, match="delta"):
        conformal_rank(10, 1.5)


def _coverage(n, delta, trials, rng, dist=lambda rng, size: rng.exponential(size=size)):
    cal = dist(rng, (trials, n))
    test = dist(rng, trials)
    q = np.array([conformal_quantile(c, delta) for c in cal])
    return float(np.mean(test <= q))


def test_quantile_rule_covers_within_its_finite_sample_bounds():
    """For continuous exchangeable scores the rank-k quantile covers a new score with
    probability exactly k / (n + 1): 18/20 = 0.90 for n = 19, delta = 0.1. Taking the
    (k - 1)-th or (k + 1)-th score gives 0.85 or 0.95: 10 standard errors away."""
    rng = np.random.default_rng(1)
    trials = 20000
    cov = _coverage(19, 0.1, trials, rng)
    se = np.sqrt(0.9 * 0.1 / trials)
    assert abs(cov - 18 / 20) < 4 * se
    # n = 400, delta = 0.05: 1 - delta <= coverage <= 1 - delta + 1/(n + 1), any distribution.
    cov = _coverage(400, 0.05, 4000, rng, lambda rng, size: rng.lognormal(0.0, 1.0, size))
    se = np.sqrt(0.05 * 0.95 / 4000)
    assert 0.95 - 4 * se <= cov <= 0.95 + 1 / 401 + 4 * se


def test_quantile_counts_a_crashed_run_as_the_largest_score():
    scores = np.array([1.0, 2.0, np.nan] + [0.5] * 16)
    assert conformal_quantile(scores, 0.1) == 2.0  # the 18th of 19 with nan as +inf
    assert conformal_quantile(scores, 0.05) == np.inf


def test_calibrated_margins_cover_held_out_runs():
    """Runs whose per-knot maxima are a shape s_k times a random size: the tube from 60
    shape runs and 400 scores leaves a held-out set of 4000 runs at a rate ~ delta."""
    rng = np.random.default_rng(2)
    shape = np.linspace(0.01, 0.5, 21)

    def runs(n):
        size = rng.lognormal(0.0, 0.4, (n, 1))
        wiggle = rng.uniform(0.8, 1.2, (n, 21))
        return size * wiggle * shape

    tube = calibrate(runs(60), runs(400), 0.1, 0.1)
    assert tube.n == 400 and tube.margins.shape == (21,)
    assert tube.margins == pytest.approx(tube.quantile * tube.scale)
    miss = exceeded(tube, runs(4000)).mean()
    assert 0.08 <= miss <= 0.1 + 1 / 401 + 0.015
    # The score is the run's largest normalised error.
    row = np.array([[1.0, 4.0, np.nan]])
    assert run_scores(row, np.array([1.0, 2.0, 1.0]))[0] == 2.0


def test_plan_errors_against_hand_values():
    """A vehicle at constant velocity 1 m/s along x; each plan predicts 0.8 m/s from where
    the vehicle was: e_k = 0.2 k dt (NaN past the log's end)."""
    dt = 0.1
    times = np.arange(0.0, 3.0 + 1e-9, 0.01)
    positions = np.stack([times, np.zeros_like(times), np.ones_like(times)], axis=1)
    plans = []
    for t0 in np.arange(0.0, 2.0, 0.02):
        for _ in range(2):  # a kept plan appears again: counted once
            knots = np.array([[t0 + 0.8 * k * dt, 0.0, 1.0] for k in range(21)])
            plans.append(np.concatenate([[t0], knots.ravel()]))
    starts, E = plan_errors(times, positions, np.array(plans), dt)
    assert len(starts) == 100
    assert np.allclose(E[0], 0.2 * dt * np.arange(21))
    assert np.isnan(E[-1, -1])  # 1.98 + 2.0 > 3.0 s
    desired = positions.copy()
    desired[:, 1] = 0.003  # the flown plan 3 mm beside the vehicle
    m = run_plan_errors(times, positions, np.hstack([desired, np.zeros((len(times), 6))]),
                        np.array(plans), dt, warmup=0.5)
    assert m[0] == pytest.approx(0.003)
    assert m[1:] == pytest.approx(0.2 * dt * np.arange(1, 21))


def test_binomial_and_clopper_pearson_intervals():
    lo, hi = binomial_interval(400, 0.1)
    assert 0.06 < lo < 0.075 and 0.125 < hi < 0.135
    lo, hi = proportion_ci(0, 50)
    assert lo == 0.0 and 0.06 < hi < 0.08


def test_tube_file_round_trip_and_errors(tmp_path):
    tube = CalibratedTube(np.linspace(0.01, 0.4, 21), 0.1, 0.05, 400, 1.7,
                          np.linspace(0.005, 0.2, 21), metadata={"configuration": "ml-mpc",
                                                                 "backend": "rti"})
    path = str(tmp_path / "tube.npz")
    tube.save(path)
    back = load_tube(path)
    assert np.allclose(back.margins, tube.margins) and back.n == 400 and back.delta == 0.05
    assert back.metadata["configuration"] == "ml-mpc"
    assert (tmp_path / "tube.json").exists()
    # The planner's interface: margins at offsets, interpolated between knots.
    assert back(np.array([0.0, 0.1, 0.15]), None, None) == pytest.approx(
        [tube.margins[0], tube.margins[1], 0.5 * (tube.margins[1] + tube.margins[2])])
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(TubeFileError, match="bad.npz"):
        load_tube(str(bad))
    with pytest.raises(ValueError, match="margins"):
        CalibratedTube(np.array([0.1, -1.0]), 0.1, 0.05, 10, 1.0, np.ones(2))


def test_a_configuration_flies_the_tube_it_is_asked_for(tmp_path, basis, metric):
    from drake_mlmpc.tube.scope import planner_tubes
    from drake_mlmpc.scenario.scenario import obstacle_course
    tube = CalibratedTube(np.full(21, 0.2), 0.1, 0.05, 400, 1.0, np.full(21, 0.1),
                          metadata={"configuration": "ml-mpc", "backend": "rti"})
    path = str(tmp_path / "tube.npz")
    tube.save(path)
    sc = obstacle_course(12.0)
    rti = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02, tube_file=path))
    # "auto" with a file that records no scope: the heuristic tube, and the note says why.
    flown, tubes, note = planner_tubes(rti, basis, metric)
    assert not isinstance(flown, CalibratedTube) and set(tubes) == {"heuristic", "calibrated"}
    assert "records no scope" in note
    flown, _, _ = planner_tubes(replace(rti, mpc=replace(rti.mpc, tube="calibrated")), basis,
                                metric)
    assert isinstance(flown, CalibratedTube)
    # "auto" on another back end: the heuristic tube (the file's claim is for RTI only).
    ipopt = replace(rti, mpc=replace(rti.mpc, backend="ipopt"))
    flown, _, _ = planner_tubes(ipopt, basis, metric)
    assert flown is not None and not isinstance(flown, CalibratedTube)
    assert hasattr(flown, "position_factor")  # planning_tube's
    with pytest.raises(ValueError, match="calibrated for configuration 'ml-mpc' on back end "
                                         "'rti', not 'ml-mpc' on 'ipopt'"):
        planner_tubes(replace(ipopt, mpc=replace(ipopt.mpc, tube="calibrated")), basis, metric)
    with pytest.raises(ValueError, match="not 'offset-free'"):
        planner_tubes(replace(rti, mpc=replace(rti.mpc, tube="calibrated")), basis, metric,
                      "offset-free")
    flown, _, _ = planner_tubes(replace(rti, mpc=replace(rti.mpc, tube="none")), basis, metric)
    assert flown is None


def test_the_within_score_claims_only_the_error_to_the_flown_plan(tmp_path):
    rng = np.random.default_rng(3)
    shape = np.linspace(0.02, 0.6, 21)
    runs = lambda n: rng.lognormal(0.0, 0.3, (n, 1)) * shape * rng.uniform(0.9, 1.1, (n, 21))
    tube = calibrate(runs(40), runs(100), 0.1, 0.1, score="within")
    assert tube.score == "within"
    assert np.allclose(tube.margins, tube.margins[0])  # one margin for every knot
    # k >= 1 errors far beyond it do not count: only m_0 is claimed.
    row = np.concatenate([[0.5 * tube.margins[0]], np.full(20, 10.0)])[None, :]
    assert exceeded(tube, row)[0] == 0
    row[0, 0] = 1.01 * tube.margins[0]
    assert exceeded(tube, row)[0] == 1
    tube.save(str(tmp_path / "w.npz"))
    assert load_tube(str(tmp_path / "w.npz")).score == "within"
