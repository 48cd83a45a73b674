"""Tests of the wind and ground-effect disturbance models and their LeafSystem."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drake_mlmpc.model.dynamics import thrust_direction
from drake_mlmpc.model.forces import ground_effect_ratio, wind_velocity
from drake_mlmpc.model.params import AeroParams, GroundEffectParams, QuadrotorParams, WindProfile
from drake_mlmpc.systems.disturbance import WindGroundEffectSource

PARAMS = QuadrotorParams()
R = PARAMS.rotor_radius  # 0.12 m
E3 = np.array([0.0, 0.0, 1.0])


def _cheeseman_bennett(h, r):
    return 1.0 / (1.0 - (r / (4.0 * h)) ** 2)


def _level_state(position, velocity=(0.0, 0.0, 0.0)):
    x = np.zeros(12)
    x[0:3] = position
    x[3:6] = velocity
    return x


def _force(source, x, thrust, surface=None, time=0.0):
    context = source.CreateDefaultContext()
    context.SetTime(time)
    source.GetInputPort("state").FixValue(context, np.asarray(x, dtype=float))
    source.GetInputPort("thrust_torque").FixValue(context, np.array([thrust, 0.0, 0.0, 0.0]))
    if surface is not None:
        source.GetInputPort("surface_state").FixValue(context, np.asarray(surface, dtype=float))
    return source.GetOutputPort("disturbance_force").Eval(context).copy()


# --------------------------------------------------------------------------- ground-effect ratio


@pytest.mark.parametrize("h", [0.08, 0.12, 0.2, 0.5, 1.0])
def test_ground_effect_ratio_formula(h):
    assert_allclose(ground_effect_ratio(h, R, 0.06), _cheeseman_bennett(h, R), rtol=1e-14)


def test_ground_effect_ratio_known_values():
    # At h = r the ratio is 1/(1 - 1/16) = 16/15; at min_height = r/2 it is 4/3.
    assert_allclose(ground_effect_ratio(R, R, 0.06), 16.0 / 15.0, rtol=1e-14)
    assert_allclose(ground_effect_ratio(0.06, R, 0.06), 4.0 / 3.0, rtol=1e-14)


def test_ground_effect_ratio_is_clipped_below_min_height():
    at_min = ground_effect_ratio(0.06, R, 0.06)
    for h in (0.059, 0.04, 0.031, 0.01, 1e-6):
        assert ground_effect_ratio(h, R, 0.06) == pytest.approx(at_min, rel=1e-14)
    for h in (0.0, -0.01, -1.0):
        assert ground_effect_ratio(h, R, 0.06) == 1.0


def test_ground_effect_ratio_decreases_to_one():
    heights = np.linspace(0.06, 5.0, 200)
    ratios = np.array([ground_effect_ratio(h, R, 0.06) for h in heights])
    assert np.all(np.diff(ratios) < 0)
    assert np.all(ratios > 1.0)
    assert ratios[-1] == pytest.approx(1.0, abs=1e-3)
    # Far above the surface the effect is tiny but not exactly zero.
    assert 0.0 < ground_effect_ratio(50.0, R, 0.06) - 1.0 < 1e-6


# --------------------------------------------------------------------------- ground effect system


@pytest.mark.parametrize("h", [0.08, 0.15, 0.4])
def test_system_ground_effect_over_ground_plane(h):
    source = WindGroundEffectSource(PARAMS)
    thrust = 9.5
    force = _force(source, _level_state([0.3, -0.2, h]), thrust)
    assert_allclose(force, (_cheeseman_bennett(h, R) - 1.0) * thrust * E3, rtol=1e-12, atol=1e-14)
    assert force[2] > 0


def test_system_ground_effect_over_platform():
    source = WindGroundEffectSource(PARAMS, ground_effect=GroundEffectParams(surface_radius=0.5))
    h, thrust = 0.1, 11.0
    surface = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0]
    expected = (_cheeseman_bennett(h, R) - 1.0) * thrust * E3
    assert_allclose(_force(source, _level_state([0.0, 0.0, 0.3 + h]), thrust, surface), expected,
                    rtol=1e-12, atol=1e-14)
    # Horizontally offset but still above the platform: same force.
    assert_allclose(_force(source, _level_state([0.3, 0.3, 0.3 + h]), thrust, surface), expected,
                    rtol=1e-12, atol=1e-14)
    # Unconnected surface: the ground plane z = 0, 0.4 m below.
    assert_allclose(_force(source, _level_state([0.0, 0.0, 0.3 + h]), thrust),
                    (_cheeseman_bennett(0.3 + h, R) - 1.0) * thrust * E3, rtol=1e-12)


def test_system_no_ground_effect_outside_surface_radius():
    source = WindGroundEffectSource(PARAMS, ground_effect=GroundEffectParams(surface_radius=0.5))
    surface = [1.0, 0.0, 0.3, 0.0, 0.0, 0.0]
    x = _level_state([1.0 + 0.4, 0.4, 0.4])  # 0.566 m from the centre
    assert_allclose(_force(source, x, 10.0, surface), np.zeros(3), atol=0)
    x_inside = _level_state([1.0 + 0.3, 0.3, 0.4])  # 0.424 m from the centre
    assert _force(source, x_inside, 10.0, surface)[2] > 0.1


def test_system_ground_effect_disabled():
    source = WindGroundEffectSource(PARAMS, ground_effect=GroundEffectParams(enabled=False))
    assert_allclose(_force(source, _level_state([0.0, 0.0, 0.08]), 10.0), np.zeros(3), atol=0)


def test_system_ground_effect_follows_tilted_thrust_axis():
    source = WindGroundEffectSource(PARAMS)
    x = _level_state([0.0, 0.0, 0.1])
    x[6:9] = [0.2, -0.1, 0.3]
    thrust = 10.0
    expected = (_cheeseman_bennett(0.1, R) - 1.0) * thrust * thrust_direction(x[6:9])
    assert_allclose(_force(source, x, thrust), expected, rtol=1e-12)


def test_source_rejects_min_height_at_or_below_quarter_radius():
    for min_height in (R / 4, 0.02):
        with pytest.raises(ValueError, match="min_height"):
            WindGroundEffectSource(PARAMS, ground_effect=GroundEffectParams(min_height=min_height))
    WindGroundEffectSource(PARAMS, ground_effect=GroundEffectParams(min_height=R / 4 + 1e-3))


# --------------------------------------------------------------------------- crosswind


def _wind(speed, direction=(0.0, 1.0, 0.0)):
    return WindProfile(kind="constant", speed=speed, direction=direction)


#: The ground plane has infinite radius, so even 50 m up the Cheeseman-Bennett
#: term is ~4e-6 N; the pure-crosswind tests switch it off.
NO_GROUND = GroundEffectParams(enabled=False)


def _wind_source(wind=None):
    return WindGroundEffectSource(PARAMS, wind=wind if wind is not None else WindProfile(),
                                  ground_effect=NO_GROUND)


def test_crosswind_force_along_relative_wind_and_increasing():
    high = _level_state([0.0, 0.0, 50.0])
    magnitudes = []
    for speed in (3.0, 6.0, 9.0, 12.0):
        source = _wind_source(_wind(speed))
        force = _force(source, high, PARAMS.hover_thrust)
        w = np.array([0.0, speed, 0.0])
        cosine = force @ w / (np.linalg.norm(force) * np.linalg.norm(w))
        assert cosine > 0.999
        magnitudes.append(np.linalg.norm(force))
    assert np.all(np.diff(magnitudes) > 0)
    assert 1.0 < magnitudes[-1] < 3.0
    # Quadratic parasitic plus linear rotor drag for a level vehicle.
    aero = AeroParams()
    assert_allclose(magnitudes[-1], aero.parasitic_drag * 144.0 + aero.rotor_drag * 12.0,
                    rtol=1e-12)


def test_no_drag_when_moving_with_the_wind():
    source = _wind_source(_wind(8.0, direction=(1.0, 1.0, 0.0)))
    w = 8.0 * np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    x = _level_state([0.0, 0.0, 50.0], velocity=w)
    assert_allclose(_force(source, x, PARAMS.hover_thrust), np.zeros(3), atol=1e-12)


def test_crosswind_with_moving_vehicle_along_relative_wind():
    source = _wind_source(_wind(6.0))
    v = np.array([1.5, -0.5, 0.0])
    x = _level_state([0.0, 0.0, 50.0], velocity=v)
    force = _force(source, x, PARAMS.hover_thrust)
    rel = np.array([0.0, 6.0, 0.0]) - v
    cosine = force @ rel / (np.linalg.norm(force) * np.linalg.norm(rel))
    assert cosine > 0.999
    # Calm air: the drag opposes the vehicle's own velocity.
    calm = _wind_source()
    f_calm = _force(calm, x, PARAMS.hover_thrust)
    assert f_calm @ (-v) / (np.linalg.norm(f_calm) * np.linalg.norm(v)) > 0.999


def test_crosswind_and_ground_effect_add_up():
    h, thrust = 0.1, 10.0
    x = _level_state([0.0, 0.0, h])
    both = _force(WindGroundEffectSource(PARAMS, wind=_wind(5.0)), x, thrust)
    ge_only = _force(WindGroundEffectSource(PARAMS), x, thrust)
    wind_only = _force(WindGroundEffectSource(
        PARAMS, wind=_wind(5.0), ground_effect=GroundEffectParams(enabled=False)), x, thrust)
    assert_allclose(both, ge_only + wind_only, rtol=1e-12, atol=1e-14)
    assert abs(ge_only[2]) > 0.1 and abs(wind_only[1]) > 0.1


# --------------------------------------------------------------------------- wind profiles


def test_wind_constant():
    p = WindProfile(kind="constant", speed=4.0, direction=(0.0, 3.0, 0.0))
    for t in (0.0, 1.0, 100.0):
        assert_allclose(wind_velocity(p, t), [0.0, 4.0, 0.0], atol=1e-15)
    p = WindProfile(kind="constant", speed=2.0, direction=(1.0, 1.0, 0.0))
    assert_allclose(wind_velocity(p, 0.0), [math.sqrt(2.0), math.sqrt(2.0), 0.0], rtol=1e-14)


def test_wind_step():
    p = WindProfile(kind="step", speed=7.0, speed_before=2.0, start_time=3.0,
                    direction=(1.0, 0.0, 0.0))
    assert_allclose(wind_velocity(p, 0.0), [2.0, 0.0, 0.0])
    assert_allclose(wind_velocity(p, 2.999), [2.0, 0.0, 0.0])
    assert_allclose(wind_velocity(p, 3.0), [7.0, 0.0, 0.0])
    assert_allclose(wind_velocity(p, 10.0), [7.0, 0.0, 0.0])


def test_wind_gust():
    p = WindProfile(kind="gust", speed=9.0, speed_before=1.0, start_time=2.0, duration=1.0)
    for t in (0.0, 1.99, 3.01, 10.0):
        assert_allclose(wind_velocity(p, t), [0.0, 1.0, 0.0], atol=1e-12)
    assert_allclose(wind_velocity(p, 2.5), [0.0, 9.0, 0.0], rtol=1e-12)
    # (1 - cos) shape: a quarter of the way in, half of the rise.
    assert_allclose(wind_velocity(p, 2.25), [0.0, 5.0, 0.0], rtol=1e-12)
    speeds = [wind_velocity(p, t)[1] for t in np.linspace(2.0, 3.0, 41)]
    assert max(speeds) == pytest.approx(9.0)
    assert min(speeds) >= 1.0 - 1e-12


def test_wind_sinusoid():
    p = WindProfile(kind="sinusoid", speed=5.0, amplitude=2.0, frequency=0.5,
                    direction=(0.0, 0.0, -2.0))
    for t in (0.0, 0.3, 0.5, 1.0, 1.7):
        s = 5.0 + 2.0 * math.sin(2.0 * math.pi * 0.5 * t)
        assert_allclose(wind_velocity(p, t), [0.0, 0.0, -s], rtol=1e-14, atol=1e-14)
    assert_allclose(wind_velocity(p, 0.5), [0.0, 0.0, -7.0], rtol=1e-14)


@pytest.mark.parametrize("profile", [
    WindProfile(kind="step", speed=6.0, speed_before=1.0, start_time=1.0),
    WindProfile(kind="gust", speed=10.0, speed_before=2.0, start_time=0.5, duration=2.0,
                direction=(1.0, -1.0, 0.0)),
    WindProfile(kind="sinusoid", speed=3.0, amplitude=1.0, frequency=0.25),
])
def test_wind_velocity_output_port_follows_time(profile):
    source = WindGroundEffectSource(PARAMS, wind=profile)
    context = source.CreateDefaultContext()
    port = source.GetOutputPort("wind_velocity")
    values = []
    for t in (0.0, 0.7, 1.5, 2.2, 4.0):
        context.SetTime(t)
        value = port.Eval(context).copy()
        assert_allclose(value, wind_velocity(profile, t), rtol=1e-14, atol=1e-14)
        values.append(value)
    assert not np.allclose(values[0], values[2])  # the profile actually changed


def test_disturbance_force_follows_time_varying_wind():
    profile = WindProfile(kind="step", speed=10.0, speed_before=0.0, start_time=1.0)
    source = _wind_source(profile)
    x = _level_state([0.0, 0.0, 50.0])
    assert_allclose(_force(source, x, 9.81, time=0.5), np.zeros(3), atol=1e-15)
    assert _force(source, x, 9.81, time=1.5)[1] > 1.0
