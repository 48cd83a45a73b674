"""The tube that keeps a body clear: the body's collision radius, the flown-path score
against hand values and its clearance implication on random plans, the Beta-Binomial range
by simulation, the per-run flag scored as the tube was calibrated, the fixed-point
calibration and the calibrated tube's scope."""

from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.tube.calibrated import CalibratedTube, calibrate, exceeded
from drake_mlmpc.tube.intervals import (beta_binomial_interval, binomial_interval,
                                        conformal_quantile)
from drake_mlmpc.tube.scores import flown_path_errors
from drake_mlmpc.model.obstacles import Obstacle
from drake_mlmpc.model.params import QuadrotorParams
from drake_mlmpc.model.trajectories import hermite_position

DT = 0.1
N = 20


# -- the body ----------------------------------------------------------------------------------

def test_the_body_radius_is_arm_plus_rotor_unless_given():
    assert QuadrotorParams().body_radius == pytest.approx(0.17 + 0.12)
    assert QuadrotorParams(arm_length=0.2, rotor_radius=0.1).body_radius == pytest.approx(0.3)
    assert QuadrotorParams(collision_radius=0.0).body_radius == 0.0  # a point
    with pytest.raises(ValueError, match="collision_radius.*-0.1"):
        QuadrotorParams(collision_radius=-0.1)


def test_the_planner_keeps_the_body_clear(basis):
    """Every knot 1..N of a plan past a pillar on the straight path keeps its centre
    r + R + e from the axis (Ipopt converged; RTI's tangent planes are conservative), and
    a point vehicle's plan (R = 0) passes R closer: the inflation is the body's."""
    from drake_mlmpc.learning import LearnedDisturbance
    from drake_mlmpc.model.params import MpcParams
    from drake_mlmpc.planner.problem import MpcProblem
    from drake_mlmpc.planner.sqp import SqpSolver
    pillar = Obstacle((0.0, 0.05, 1.0), 0.2, "cylinder")
    mpc = MpcParams(max_iterations=150)
    x0, goal = np.zeros(9), np.zeros(9)
    x0[0:3], goal[0:3] = (-1.0, 0.0, 1.0), (1.0, 0.0, 1.0)
    reference = np.tile(goal, (mpc.horizon + 1, 1))
    closest = {}
    for radius in (None, 0.0):
        params = QuadrotorParams(collision_radius=radius)
        problem = MpcProblem(params, mpc, LearnedDisturbance(basis, np.zeros(basis.h)),
                             [pillar])
        problem.set_obstacle_margins(np.full(mpc.horizon, 0.03))
        for name, solver in (("ipopt", problem), ("rti", SqpSolver(problem, rti=True))):
            X, _, info = solver.solve(x0, reference)
            clear = pillar.clearance(X[1:, 0:3], params.body_radius)
            assert clear.min() >= 0.03 - 1e-3, (name, radius, clear.min())
            closest[name, radius] = pillar.clearance(X[1:, 0:3]).min()
    assert closest["ipopt", None] == pytest.approx(0.29 + 0.03, abs=2e-3)
    assert closest["ipopt", 0.0] == pytest.approx(0.03, abs=2e-3)


# -- the flown-path score ----------------------------------------------------------------------

def _logged_plans(path, velocity, starts):
    """plan_positions and plan_velocities rows of plans that follow ``path(t)`` exactly."""
    rows_p, rows_v = [], []
    for t0 in starts:
        ts = t0 + DT * np.arange(N + 1)
        rows_p.append(np.concatenate([[t0], path(ts).ravel()]))
        rows_v.append(velocity(ts).ravel())
    return np.array(rows_p), np.array(rows_v)


def test_the_flown_score_against_hand_values():
    """Plans along x at 1 m/s re-solved at 50 Hz; the vehicle flies 4 mm beside them:
    every scored sample scores 4 mm, the guarding plan is the latest solved at or before
    t - dt, and nothing before the warm-up is scored."""
    path = lambda t: np.stack([t, np.zeros_like(t), np.ones_like(t)], axis=-1)
    velocity = lambda t: np.stack([np.ones_like(t), 0 * t, 0 * t], axis=-1)
    starts = np.arange(0.0, 3.0, 0.02)
    plans, vels = _logged_plans(path, velocity, starts)
    plans, vels = np.repeat(plans, 2, axis=0), np.repeat(vels, 2, axis=0)  # kept plans
    times = np.arange(0.0, 3.0, 0.01)
    positions = path(times) + np.array([0.0, 0.004, 0.0])
    out = flown_path_errors(times, positions, plans, vels, DT, warmup=0.5)
    assert out.times[0] == pytest.approx(0.5)
    assert np.allclose(out.distance, 0.004) and np.all(out.sag == 0.0)
    assert out.largest() == pytest.approx(0.004)
    lag = out.times - out.plan_times
    assert np.all(lag >= DT - 1e-9) and np.all(lag < DT + 0.02 + 1e-9)


def test_the_flown_score_is_not_the_noise_at_knot_0():
    """Each plan starts where the vehicle was measured, 2 cm off (knot 0, unconstrained),
    and converges onto the true path by knot 1: the error to the flown plan (the old
    "within" score) is the 2 cm of noise, the flown score, on the guarded part, is 0."""
    times = np.arange(0.0, 2.0, 0.01)
    true = lambda t: np.stack([t, 0 * t, 0 * t + 1.0], axis=-1)
    plans, vels = [], []
    for t0 in np.arange(0.0, 2.0, 0.02):
        ts = t0 + DT * np.arange(N + 1)
        knots = true(ts)
        knots[0, 1] += 0.02  # the measured start
        plans.append(np.concatenate([[t0], knots.ravel()]))
        vels.append(np.tile([1.0, 0.0, 0.0], N + 1))
    out = flown_path_errors(times, true(times), np.array(plans), np.array(vels), DT)
    assert out.largest() == pytest.approx(0.0, abs=1e-12)


def test_the_sag_between_knots_is_measured():
    """A straight plan along x at height y past a cylinder of radius 0.2 at the origin,
    the body 0.29, the knots inflated by 1 cm: at y = 0.52 the path keeps 3 cm of body
    clearance (no sag); at y = 0.49 it grazes the body's surface, 1 cm inside the
    inflated one, and the score adds that 1 cm to the (zero) distance."""
    cyl = Obstacle((0.0, 0.0, 1.0), 0.2, "cylinder")
    for y, expected in ((0.52, 0.0), (0.49, 0.01)):
        path = lambda t: np.stack([t - 1.0, 0 * t + y, 0 * t + 1.0], axis=-1)
        velocity = lambda t: np.stack([np.ones_like(t), 0 * t, 0 * t], axis=-1)
        plans, vels = _logged_plans(path, velocity, np.arange(0.0, 2.0, 0.02))
        times = np.arange(0.0, 2.0, 0.01)
        out = flown_path_errors(times, path(times), plans, vels, DT, [cyl], 0.29,
                                np.full((len(plans), N), 0.01))
        # At x = 0 the body clearance is y - 0.49.
        assert out.sag.max() == pytest.approx(expected, abs=1e-6)
        assert out.largest() == pytest.approx(expected, abs=1e-6)


def test_a_score_inside_the_margin_implies_no_contact():
    """The guarantee's implication on random flights: wherever score(t) <= e and the plan's
    knots were inflated by e, the body's clearance at the true position is >= e - score(t)
    >= 0. Random wiggling plans past random cylinders, random true positions near them;
    the inequality is checked sample by sample (it is 1-Lipschitz geometry, so it can only
    fail if the score measured the wrong path, the wrong plan or the wrong sag)."""
    rng = np.random.default_rng(7)
    body, e = 0.29, 0.03
    for trial in range(30):
        obstacles = [Obstacle((rng.uniform(-1, 1), rng.uniform(-1, 1), 1.0),
                              rng.uniform(0.1, 0.4), "cylinder") for _ in range(2)]
        freq = rng.uniform(0.5, 2.0, 3)
        path = lambda t: np.stack([np.sin(freq[0] * t), np.cos(freq[1] * t),
                                   1.0 + 0.1 * np.sin(freq[2] * t)], axis=-1)
        velocity = lambda t: np.stack([freq[0] * np.cos(freq[0] * t),
                                       -freq[1] * np.sin(freq[1] * t),
                                       0.1 * freq[2] * np.cos(freq[2] * t)], axis=-1)
        starts = np.arange(0.0, 4.0, 0.02)
        plans, vels = _logged_plans(path, velocity, starts)
        plans[:, 4:] += rng.normal(0, 0.01, plans[:, 4:].shape)  # each plan its own path
        times = np.arange(0.0, 4.0, 0.01)
        positions = path(times) + rng.normal(0, 0.02, (len(times), 3))
        out = flown_path_errors(times, positions, plans, vels, DT, obstacles, body,
                                np.full((len(plans), N), e))
        at = np.searchsorted(times, out.times)
        clear = np.min([o.clearance(positions[at], body) for o in obstacles], axis=0)
        assert np.all(clear >= e - out.score - 1e-9), trial


def test_hermite_is_the_plans_own_interpolation():
    from drake_mlmpc.planner.problem import Plan
    rng = np.random.default_rng(4)
    X = rng.normal(size=(N + 1, 9))
    plan = Plan(0.0, DT, X, np.zeros((N, 4)))
    for t in (0.0, 0.03, 0.1, 0.55, 1.99):
        k, s = int(t // DT), (t % DT) / DT
        p = hermite_position(X[k, 0:3], X[k, 3:6], X[k + 1, 0:3], X[k + 1, 3:6], DT, s)
        assert np.allclose(plan.state_at(t)[0:3], p)


# -- coverage ----------------------------------------------------------------------------------

def test_the_beta_binomial_range_is_the_one_a_valid_tube_lands_in():
    """400 calibration + 400 held-out continuous scores, 4000 times: the held-out
    miscoverage of the one tube each calibration gives lies inside the Beta-Binomial 95 %
    range in >= 95 % of the repetitions, and inside the (too narrow) Binomial(400, delta)
    range far less often."""
    rng = np.random.default_rng(11)
    lo, hi = beta_binomial_interval(400, 400, 0.05)
    assert (lo, hi) == pytest.approx((0.0225, 0.0825))
    assert beta_binomial_interval(400, 400, 0.1) == pytest.approx((0.0625, 0.145))
    blo, bhi = binomial_interval(400, 0.05)
    inside = inside_binomial = 0
    trials = 4000
    for _ in range(trials):
        q = conformal_quantile(rng.uniform(size=400), 0.05)
        miss = float(np.mean(rng.uniform(size=400) > q))
        inside += lo <= miss <= hi
        inside_binomial += blo <= miss <= bhi
    assert inside / trials >= 0.95 - 0.01
    assert inside_binomial / trials < 0.90


def test_a_flown_tube_is_one_margin_in_metres():
    scores = np.random.default_rng(2).uniform(0.01, 0.03, 400)
    tube = calibrate(None, scores, 0.05, DT, score="flown", horizon=N)
    assert tube.score == "flown" and tube.n == 400
    assert np.allclose(tube.margins, np.sort(scores)[380])  # rank 381
    assert exceeded(tube, np.array([tube.quantile * 0.99, tube.quantile * 1.01])).tolist() == [0, 1]
    with pytest.raises(ValueError, match="horizon"):
        calibrate(None, scores, 0.05, DT, score="flown")
    with pytest.raises(ValueError, match="normalisation must be 'none'"):
        CalibratedTube(np.ones(3), DT, 0.05, 10, 1.0, np.ones(3), "covariance", score="flown")


def test_the_run_flag_scores_a_within_tube_on_m0_only(basis):
    """A run whose flown-plan error (m_0) stays inside a one-margin "within" tube while
    its later knots' errors lie far outside: the tube claims m_0 only, so its flag is 0,
    as :func:`conformal.exceeded` says (the flag used to compare every k >= 1 error with
    the one margin and read 1)."""
    from drake_mlmpc.tube.calibrated import plan_error_metrics
    from drake_mlmpc.scenario.scenario import obstacle_course
    from drake_mlmpc.flight.simulation import RunResult
    times = np.arange(0.0, 3.0, 0.01)
    states = np.zeros((len(times), 12))
    states[:, 2] = 1.0
    plans = []
    for t0 in np.arange(0.0, 3.0, 0.02):
        knots = np.tile([0.0, 0.0, 1.0], (N + 1, 1))
        knots[1:, 0] = 0.1  # every k >= 1 knot 10 cm off
        plans.append(np.concatenate([[t0], knots.ravel()]))
    plans = np.repeat(np.array(plans), 1, axis=0)
    h = basis.h
    signals = {"desired_state": states[:, 0:9].copy(), "plan_positions": plans,
               "plan_velocities": np.zeros((len(plans), 3 * (N + 1))),
               "covariance": np.tile(np.eye(h).ravel(), (len(times), 1)),
               "adaptation": np.zeros((len(times), h))}
    result = RunResult("r", times, states, states[:, 0:9], 0.0, 0.0, 1, 0, np.zeros(1), 1.0,
                       1.0, signals=signals, solve_log_times=plans[:, 0])
    within = CalibratedTube(np.full(N + 1, 0.02), DT, 0.05, 400, 1.0, np.full(N + 1, 0.02),
                            score="within")
    horizon = replace(within, score="horizon")
    sc = replace(obstacle_course(12.0), obstacles=())
    m = plan_error_metrics(result, sc, {"w": within, "k": horizon})
    assert m["w_tube_exceeded"] == 0
    assert m["k_tube_exceeded"] == 1  # the k-step tube does claim the later knots
    assert exceeded(within, np.array([[0.0] + [0.1] * N]))[0] == 0


# -- calibration on flights that fly the tube, and its scope ----------------------------------

def test_the_fixed_point_iterates_to_the_margin_its_flights_give(tmp_path, monkeypatch):
    """With flights whose scores grow with the margin they fly (q_next = 0.01 + q / 2 up to
    noise), the iteration reports each step, stops once successive quantiles agree, and
    flies all seeds on its last step."""
    from drake_mlmpc.campaign import tube as tubes
    flown = []

    def fake_fly(spec, output, workers=None, scheduler=None):
        margin = float(tubes.load_tube(spec["scenarios"][0]["mpc"]["tube_file"]).quantile)
        seeds = spec["seeds"]["count"]
        flown.append((margin, seeds))
        rng = np.random.default_rng(seeds)
        return [{"configuration": "ml-mpc", "backend": "rti", "seed": s, "crashed": 0,
                 "wall_time": 1.0, "flown_error": (0.01 + margin / 2) * rng.uniform(0.9, 1.0),
                 "heuristic_tube_exceeded": ""} for s in range(seeds)]

    monkeypatch.setattr(tubes, "_fly", fake_fly)
    spec = {"name": "fp", "output": str(tmp_path / "fp.csv"), "configurations": ["ml-mpc"],
            "backend": "rti", "seeds": {"start": 0, "count": 60},
            "scenarios": [{"preset": "pillar", "name": "pillar", "duration": 1.0}],
            "tube": {"delta": 0.1, "score": "flown", "output": str(tmp_path / "t.npz"),
                     "fixed_point": {"start": 0.1, "step_seeds": 20, "tolerance": 0.003,
                                     "max_steps": 8}}}
    lines = tubes.calibrate_campaign(spec, "fp.yaml")
    tube = tubes.load_tube(str(tmp_path / "t.npz"))
    steps = tube.metadata["fixed_point"]
    assert [s["runs"] for s in steps][-1] == 60 and all(s["runs"] == 20 for s in steps[:-1])
    assert flown[0][0] == pytest.approx(0.1)
    for a, b in zip(steps, steps[1:]):  # each step flies the one before's quantile
        assert b["flown_margin_m"] == pytest.approx(a["quantile_m"], abs=1e-6)
    assert tube.metadata["converged"]
    assert abs(steps[-2]["quantile_m"] - steps[-2]["flown_margin_m"]) <= 0.003
    assert tube.quantile == pytest.approx(0.02, abs=0.002)  # the fixed point of 0.01 + q/2
    assert any(line.startswith("step 0: flew margin 0.1000 m") for line in lines)
    assert tube.metadata["scope"]["courses"] == [[[0.0, 0.05, 1.0, 0.2, "cylinder"]]]


def test_a_fixed_point_step_too_small_for_delta_fails_before_any_flight(tmp_path, monkeypatch):
    from drake_mlmpc.campaign import tube as tubes
    from drake_mlmpc.campaign import CampaignSpecError
    monkeypatch.setattr(tubes, "_fly", lambda *a, **k: pytest.fail("flew"))
    spec = {"name": "fp", "output": str(tmp_path / "fp.csv"), "configurations": ["ml-mpc"],
            "backend": "rti", "seeds": {"start": 0, "count": 40},
            "scenarios": [{"preset": "pillar", "name": "a"}, {"preset": "passage", "name": "b"}],
            "tube": {"delta": 0.05, "score": "flown", "output": str(tmp_path / "t.npz"),
                     "fixed_point": {"step_seeds": 5}}}
    with pytest.raises(CampaignSpecError, match="step_seeds = 5: 10 calibration scores"):
        tubes.calibrate_campaign(spec, "fp.yaml")


def test_auto_flies_a_calibrated_tube_only_inside_its_scope(tmp_path, basis, metric):
    from drake_mlmpc.tube.scope import planner_tubes, scenario_scope
    from drake_mlmpc.scenario.scenario import obstacle_passage, obstacle_pillar
    from drake_mlmpc.model.params import IDEAL_VEHICLE
    sc = replace(obstacle_pillar(8.0), vehicle=IDEAL_VEHICLE)
    rti = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
    one = scenario_scope(rti, "ml-mpc", basis.digest())
    assert one["qp"] == "condensed" and one["model"] == basis.digest()
    scope = dict(one, courses=[one["course"]], wind_kinds=["constant"], truths=["in-class"],
                 noise=[one["noise"]], wind_speed=[0.0, 12.0], vehicles=["ideal"])
    for key in ("course", "wind_kind", "truth", "vehicle"):
        scope.pop(key)
    tube = CalibratedTube(np.full(N + 1, 0.03), DT, 0.05, 400, 0.03, np.ones(N + 1),
                          metadata={"configuration": "ml-mpc", "backend": "rti",
                                    "scope": scope}, score="flown")
    path = str(tmp_path / "tube.npz")
    tube.save(path)
    inside = replace(rti, mpc=replace(rti.mpc, tube_file=path))
    flown, tubes, note = planner_tubes(inside, basis, metric)
    assert isinstance(flown, CalibratedTube) and note == ""
    outside = {
        "wind speed 14 m/s outside": replace(inside, wind=replace(inside.wind, speed=14.0)),
        "course was not among": replace(obstacle_passage(8.0), mpc=inside.mpc,
                                        vehicle=IDEAL_VEHICLE),
        "vehicle 'realistic+state_prediction' is not among": replace(inside, vehicle=replace(
            inside.vehicle, kind="realistic")),
        "backend 'ipopt'": replace(inside, mpc=replace(inside.mpc, backend="ipopt")),
        "truth 'dryden'": replace(inside, truth=replace(inside.truth, kind="dryden")),
        "sensor noise": replace(inside, faults=replace(inside.faults, position_noise=0.01)),
        "qp 'osqp' is not the calibration's 'condensed'": replace(
            inside, mpc=replace(inside.mpc, qp="osqp")),
    }
    other_phi = replace(basis, a_init=basis.a_init + 1e-9)
    flown, _, note = planner_tubes(inside, other_phi, metric)
    assert not isinstance(flown, CalibratedTube) and "the model phi" in note, note
    for why, scenario in outside.items():
        flown, _, note = planner_tubes(scenario, basis, metric)
        assert not isinstance(flown, CalibratedTube), why
        assert why in note and "flew the heuristic tube" in note, note
    # A scope written before it recorded the QP and phi: OSQP and the phi shipped up to 0.12.
    from drake_mlmpc.tube.scope import LEGACY_MODEL, LEGACY_QP, out_of_scope
    legacy = {k: v for k, v in scope.items() if k not in ("qp", "model")}
    run = scenario_scope(rti, "ml-mpc", basis.digest())
    assert "qp 'condensed' is not the calibration's 'osqp'" in out_of_scope(legacy, run)
    run = dict(run, qp=LEGACY_QP, model="f" * 16)
    assert f"not the one the calibration flew ({LEGACY_MODEL}" in out_of_scope(legacy, run)
    assert out_of_scope(legacy, dict(run, model=LEGACY_MODEL)) == ""
    # Asked for by name, the calibrated tube is flown outside its scope (a shift test).
    asked = outside["wind speed 14 m/s outside"]
    flown, _, _ = planner_tubes(replace(asked, mpc=replace(asked.mpc, tube="calibrated")),
                                basis, metric)
    assert isinstance(flown, CalibratedTube)


# -- a binding course, flown -------------------------------------------------------------------

@pytest.mark.slow
def test_the_pillar_binds_and_the_body_stays_clear(tmp_path, basis, metric):
    """The full method on RTI past the pillar with a 4 cm tube, noise-free: the body's
    closest approach lies within 2 cm of the inflated surface (the constraint binds), the
    body touches nothing, the goal is reached, and the flown score is a real prediction
    error (measured 0.011 m), not the 2e-5 m of knot 0's noise-free "within" error."""
    from drake_mlmpc.campaign.spec import with_backend
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.scenario import obstacle_pillar
    from drake_mlmpc.campaign.tube import constant_tube
    path = str(tmp_path / "t.npz")
    constant_tube(0.04, DT, N, 0.05, {"configuration": "ml-mpc", "backend": "rti"}).save(path)
    from drake_mlmpc.model.params import IDEAL_VEHICLE
    sc = with_backend(obstacle_pillar(8.0), "rti")
    # The ideal vehicle, the one the measurements in the docstring were made on.
    sc = replace(sc, mpc=replace(sc.mpc, tube="calibrated", tube_file=path),
                 vehicle=IDEAL_VEHICLE)
    m = fly("ml-mpc", sc, basis, metric).metrics
    assert m["tube_clearance"] <= 0.02 and m["min_clearance_0"] > 0.0, m
    assert m["min_clearance_0"] < 0.04 + 0.03  # the body passes close: the tube binds
    assert np.isfinite(m["time_to_goal"])
    assert 1e-3 < m["flown_error"] < 0.04, m["flown_error"]
    assert float(m["plan_errors"].split()[0]) < 1e-3  # m_0: the knot-0 error, noise-free


def test_every_shipped_tube_spec_reads():
    """Each spec of examples/tubes expands to its runs and its tube block is known (a typo
    in a key would fail here, not an hour into `make tube`)."""
    import glob
    import os
    from drake_mlmpc.campaign import expand_campaign
    from drake_mlmpc.campaign.spec import load_campaign
    from drake_mlmpc.campaign.tube import tube_block
    folder = os.path.join(os.path.dirname(__file__), "..", "examples", "tubes")
    specs = sorted(glob.glob(os.path.join(folder, "*.yaml")))
    assert len(specs) >= 8
    for path in specs:
        spec = load_campaign(path)
        assert expand_campaign(spec), path
        tube_block(spec, path)


def test_each_back_end_flies_its_own_shipped_tube_inside_its_scope(basis, metric):
    """The shipped files: 'flown' tubes for ml-mpc, each recording its back end and a
    converged fixed point, calibrated on the ideal vehicle with OSQP and the phi shipped up
    to 0.12 (their scopes predate the QP and model records). A pillar flight with the
    campaigns' noise on that QP and phi lies inside the scope of RTI's tube on RTI and of
    Ipopt's on Ipopt; the noise-free one, one on the realistic vehicle, and one with today's
    QP or phi lie outside, and the flight says so and flies the heuristic tube."""
    from drake_mlmpc.campaign.spec import with_backend
    from drake_mlmpc.tube.calibrated import SHIPPED_TUBES, load_tube
    from drake_mlmpc.tube.scope import (LEGACY_MODEL, planner_tubes, out_of_scope,
                                        scenario_scope)
    from drake_mlmpc.model.params import IDEAL_VEHICLE, FaultParams
    from drake_mlmpc.scenario.scenario import obstacle_pillar
    noise = FaultParams(position_noise=0.005, velocity_noise=0.02, attitude_noise=0.003,
                        rate_noise=0.02)
    for backend, path in SHIPPED_TUBES.items():
        tube = load_tube(path)
        assert tube.score == "flown" and tube.n >= 40 and tube.metadata["converged"]
        scope = tube.metadata["scope"]
        assert scope["backend"] == backend and "qp" not in scope and "model" not in scope
        assert tube.metadata["configuration"] == "ml-mpc"
        sc = replace(with_backend(obstacle_pillar(8.0), backend), faults=noise,
                     vehicle=IDEAL_VEHICLE)
        legacy = replace(sc, mpc=replace(sc.mpc, qp="osqp"))
        assert out_of_scope(scope, scenario_scope(legacy, "ml-mpc", LEGACY_MODEL)) == ""
        for why, run in (("sensor noise", replace(legacy, faults=FaultParams())),
                         ("vehicle 'realistic+state_prediction'", replace(legacy, vehicle=replace(
                             sc.vehicle, kind="realistic")))):
            assert why in out_of_scope(scope, scenario_scope(run, "ml-mpc", LEGACY_MODEL))
        flown, _, note = planner_tubes(sc, basis, metric)
        if backend != "ipopt" or basis.digest() != LEGACY_MODEL:
            assert not isinstance(flown, CalibratedTube) and "flew the heuristic tube" in note
        if backend != "ipopt":
            assert "qp 'condensed'" in note
        if basis.digest() != LEGACY_MODEL:
            assert "the model phi" in planner_tubes(legacy, basis, metric)[2]
        # Asked for by name, it is flown all the same, and is the shipped margin.
        asked = replace(sc, mpc=replace(sc.mpc, tube="calibrated"))
        assert planner_tubes(asked, basis, metric)[0].quantile == tube.quantile
