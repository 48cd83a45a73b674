"""Faults survived in simulation: the loop keeps flying and the counters move."""

from dataclasses import replace
from functools import lru_cache

import numpy as np
import pytest

from drake_mlmpc.model.params import IDEAL_VEHICLE, FaultParams, QuadrotorParams, WindProfile
from drake_mlmpc.flight.metrics import run_metrics
from drake_mlmpc.flight.runner import build
from drake_mlmpc.scenario.scenario import figure8
from drake_mlmpc.flight.simulation import simulate
from drake_mlmpc.systems.faults import SampleCounter, StateSensor, sensor_noise

@pytest.fixture(scope="module")
def fly(basis, metric):
    @lru_cache(maxsize=None)  # the clean flights serve several tests
    def fly(duration=3.0, config="ml-mpc", **changes):
        """The full method (RTI at 50 Hz) on the figure-8 in the 12 m/s crosswind, with changes."""
        sc = replace(figure8(12.0, duration=duration), **changes)
        sc = replace(sc, mpc=replace(sc.mpc, backend="rti", period=0.02))
        result = simulate(build(config, sc, None, basis, metric))
        return result, run_metrics(result, sc)
    return fly


def survived(result, rmse_limit):
    assert np.all(np.isfinite(result.states)), "non-finite state"
    assert result.times[-1] == pytest.approx(result.times[0] + (len(result.times) - 1) * 0.01)
    assert result.rmse < rmse_limit, result.rmse


# -- the fault systems ------------------------------------------------------------------------

def test_sensor_noise_is_reproducible_held_and_has_the_requested_spread():
    faults = FaultParams(position_noise=0.01, velocity_noise=0.02, attitude_noise=0.003,
                         rate_noise=0.05, seed=5)
    from pydrake.systems.analysis import Simulator
    sensor = StateSensor(faults)
    sim = Simulator(sensor)
    ctx = sim.get_mutable_context()
    x = np.arange(12.0)
    sensor.GetInputPort("state").FixValue(ctx, x)
    port = sensor.GetOutputPort("measured_state")
    np.testing.assert_allclose(port.Eval(ctx) - x, sensor_noise(faults, 0))
    sim.AdvanceTo(0.0131)
    a = port.Eval(ctx).copy()
    sim.AdvanceTo(0.0199)  # same 10 ms sample: held
    np.testing.assert_array_equal(port.Eval(ctx), a)
    np.testing.assert_allclose(a - x, sensor_noise(faults, 1))
    sim.AdvanceTo(0.0201)
    assert not np.allclose(port.Eval(ctx), a)
    np.testing.assert_allclose(port.Eval(ctx) - x, sensor_noise(faults, 2))
    samples = np.array([sensor_noise(faults, k) for k in range(4000)])
    np.testing.assert_allclose(samples.std(axis=0), faults.noise_std(), rtol=0.05)
    assert np.all(np.abs(samples.mean(axis=0)) < 0.1 * faults.noise_std())
    other = FaultParams(position_noise=0.01, seed=6)
    assert not np.allclose(sensor_noise(other, 1)[:3], sensor_noise(faults, 1)[:3])


def test_sample_counter_counts_raised_samples_and_reads_unconnected_as_zero():
    from pydrake.systems.analysis import Simulator
    counter = SampleCounter(0.01)
    sim = Simulator(counter)
    sim.AdvanceTo(0.1)
    assert counter.GetOutputPort("count").Eval(sim.get_context())[0] == 0
    counter.GetInputPort("flag").FixValue(sim.get_mutable_context(), [1.0])
    sim.AdvanceTo(0.2)
    assert counter.GetOutputPort("count").Eval(sim.get_context())[0] == pytest.approx(10, abs=1)


def test_bad_fault_settings_are_rejected_by_name():
    for kwargs, name in ((dict(position_noise=-0.1), "position_noise"),
                         (dict(noise_period=0.0), "noise_period"),
                         (dict(planner_delay=float("nan")), "planner_delay"),
                         (dict(fail_every=-2), "fail_every"),
                         (dict(fail_every=1.5), "fail_every"),
                         (dict(seed=-1), "seed")):
        with pytest.raises(ValueError, match=name):
            FaultParams(**kwargs)


# -- faults in the closed loop ----------------------------------------------------------------

@pytest.mark.slow
def test_sensor_noise_is_flown_through(fly):
    faults = FaultParams(position_noise=0.01, velocity_noise=0.03, attitude_noise=0.005,
                         rate_noise=0.05, seed=2)
    result, m = fly(faults=faults)
    survived(result, 0.08)
    clean, _ = fly()
    assert result.rmse > clean.rmse  # the noise reached the controllers
    assert m["saturated_samples"] >= 0 and m["fallbacks"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("wind", [
    WindProfile(kind="step", speed=12.0, speed_before=0.0, start_time=1.0),
    WindProfile(kind="gust", speed=12.0, speed_before=2.0, start_time=1.0, duration=1.5),
    WindProfile(kind="constant", speed=18.0),  # stronger than any wind in D_meta (<= 14)
], ids=["step-0-12", "gust-2-12", "constant-18"])
def test_wind_faults_are_flown_through_and_adapted_to(fly, wind):
    result, m = fly(wind=wind)
    survived(result, 0.1)
    a = result.signals["adaptation"]
    assert np.max(np.abs(a[-1] - a[0])) > 0.05  # the estimator followed the wind
    assert m["fallbacks"] == 0


@pytest.mark.slow
def test_a_planner_slower_than_its_period_is_counted_and_flown_through(fly):
    # 0.1 s of computation against a 0.02 s period: four of every five instants are skipped.
    # The ideal vehicle: on the realistic one (the state 10 ms late besides) the full method
    # on 0.1 s old plans loses it (docs/open-points.md).
    result, m = fly(faults=FaultParams(planner_delay=0.1), vehicle=IDEAL_VEHICLE)
    survived(result, 0.15)
    assert m["overruns"] >= 0.7 * (m["solves"] + m["overruns"]), m
    assert m["solves"] >= 25


@pytest.mark.slow
def test_actuator_saturation_is_counted_and_flown_through(fly):
    # The ideal vehicle's torque clip: on the realistic one the rotors' own differences
    # limit the torque (benchmarks/tuning.py's WEAK says what each vehicle's weak flight is).
    weak = QuadrotorParams(max_thrust=12.0, max_torque=(0.05, 0.05, 0.05))
    result, m = fly(quadrotor=weak, vehicle=IDEAL_VEHICLE)
    survived(result, 0.15)
    assert m["saturated_samples"] > 10, m
    _, strong = fly(vehicle=IDEAL_VEHICLE)
    assert strong["saturated_samples"] < m["saturated_samples"]


@pytest.mark.slow
@pytest.mark.parametrize("config", ["nominal", "ml-mpc"])
def test_injected_solver_failures_fall_back_and_are_counted(fly, config):
    result, m = fly(config=config, faults=FaultParams(fail_every=3))
    clean, _ = fly(config=config)
    # Flying every third period on the shifted previous plan costs little accuracy.
    survived(result, 1.5 * clean.rmse + 0.01)
    assert m["fallbacks"] == m["solves"] // 3, m
