"""Truths the learned model never saw: the shifted aerodynamic law against hand values, Dryden
turbulence against the standard's parameters and its shaping filters' spectra, and both
through the built-in disturbance source and scenario files."""

import math

import numpy as np
import pytest
from scipy import signal

from drake_mlmpc.scenario.files import ScenarioFileError, scenario_from_dict
from drake_mlmpc.model.forces import (crosswind_drag_force, ground_effect_force, rotor_drag_force,
                                      translational_lift_force)
from drake_mlmpc.model.dynamics import rotation
from drake_mlmpc.model.params import QuadrotorParams, TruthModel
from drake_mlmpc.scenario.scenario import figure8
from drake_mlmpc.scenario.truths import make_source
from drake_mlmpc.model.turbulence import (DrydenGusts, dryden_low_altitude, dryden_psd,
                                          dryden_transfer_functions)

PARAMS = QuadrotorParams()
D = (0.167, 0.167, 0.05)


# -- aero-shift ---------------------------------------------------------------------------

def test_rotor_drag_is_linear_in_the_body_frame_airspeed():
    # Level, at rest, in a 12 m/s wind along +y: v_a = (0, -12, 0), f = -D v_a.
    np.testing.assert_allclose(rotor_drag_force(np.zeros(3), np.zeros(3), [0, 12, 0], D),
                               [0.0, 0.167 * 12, 0.0], atol=1e-12)
    # Rolled by 30 deg: body y = (0, cos, sin), body z = (0, -sin, cos) in inertial axes.
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    v_a = np.array([0.0, -12.0, 0.0])
    body = np.array([v_a[0], c * v_a[1], -s * v_a[1]])  # R^T v_a by hand
    expected = -(np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ (np.array(D) * body))
    np.testing.assert_allclose(rotor_drag_force(np.zeros(3), [math.radians(30), 0, 0],
                                                [0, 12, 0], D), expected, atol=1e-12)
    # Linear: doubling the airspeed doubles the force (the in-class parasitic term does not).
    eta = np.array([0.2, -0.1, 0.7])
    f1 = rotor_drag_force([1.0, 2.0, 0.5], eta, [0, 0, 0], D)
    np.testing.assert_allclose(rotor_drag_force([2.0, 4.0, 1.0], eta, [0, 0, 0], D), 2 * f1)
    g1 = crosswind_drag_force(np.array([1.0, 2.0, 0.5]), eta, np.zeros(3), _aero())
    g2 = crosswind_drag_force(np.array([2.0, 4.0, 1.0]), eta, np.zeros(3), _aero())
    assert np.linalg.norm(g2 - 2 * g1) > 0.01


def _aero():
    from drake_mlmpc.model.params import AeroParams
    return AeroParams()


def test_translational_lift_grows_with_the_in_plane_airspeed_only():
    f = translational_lift_force(np.zeros(3), np.zeros(3), [0, 12, 0], 9.81, 0.004)
    np.testing.assert_allclose(f, [0.0, 0.0, 0.004 * 12 * 9.81], atol=1e-12)  # 0.47 N up
    # Airspeed along the thrust axis gives none; the force follows the tilted thrust axis.
    assert np.allclose(translational_lift_force(np.zeros(3), np.zeros(3), [0, 0, 5], 9.81, 0.004), 0)
    eta = np.array([0.3, 0.0, 0.0])
    f = translational_lift_force(np.zeros(3), eta, [3, 0, 0], 10.0, 0.004)
    np.testing.assert_allclose(f, 0.004 * 3 * 10.0 * rotation(eta)[:, 2], atol=1e-12)


def test_the_source_simulates_the_shifted_law_and_the_same_ground_effect():
    sc = figure8(12.0, truth=TruthModel(kind="aero-shift"))
    source = make_source(sc)
    ctx = source.CreateDefaultContext()
    x = np.zeros(12)
    x[2], x[3:6], x[6:9] = 0.1, [1.0, 0.5, -0.2], [0.1, -0.05, 0.3]
    source.GetInputPort("state").FixValue(ctx, x)
    source.GetInputPort("thrust_torque").FixValue(ctx, [10.0, 0, 0, 0])
    w = np.array([0.0, 12.0, 0.0])
    expected = (rotor_drag_force(x[3:6], x[6:9], w, D)
                + translational_lift_force(x[3:6], x[6:9], w, 10.0, 0.004)
                + ground_effect_force(x[0:3], x[6:9], 10.0, np.zeros(3), PARAMS, sc.ground_effect))
    np.testing.assert_allclose(source.GetOutputPort("disturbance_force").Eval(ctx), expected,
                               atol=1e-12)
    # About the in-class 2 N of a steady 12 m/s crosswind on the level vehicle, 2.0 N.
    level = np.zeros(12)
    level[2] = 1.0
    source.GetInputPort("state").FixValue(ctx, level)
    lateral = source.GetOutputPort("disturbance_force").Eval(ctx)[1]
    assert lateral == pytest.approx(2.004, abs=1e-3)


# -- Dryden -------------------------------------------------------------------------------

def test_dryden_parameters_are_the_standards_low_altitude_values():
    # At h = 10 ft: 0.177 + 0.000823 h = 0.18523; light: W20 = 15 kt, sigma_w = 1.5 kt.
    p = dryden_low_altitude(3.048, "light")
    c = 0.18523
    assert p.sigma_w == pytest.approx(1.5 * 0.514444)
    assert p.sigma_u == pytest.approx(1.5 * 0.514444 / c ** 0.4) == p.sigma_v
    assert p.length_u == pytest.approx(10 / c ** 1.2 * 0.3048, rel=1e-6) == p.length_v
    assert p.length_w == pytest.approx(3.048)
    assert dryden_low_altitude(0.5, "light") == p  # below 10 ft: 10 ft
    assert dryden_low_altitude(3.048, "moderate").sigma_w == pytest.approx(2 * p.sigma_w)
    # At 100 ft the scale lengths and the along-wind intensity ratio shrink as the formulas say.
    q = dryden_low_altitude(30.48, "light")
    assert q.length_u == pytest.approx(100 / 0.2593 ** 1.2 * 0.3048, rel=1e-6)
    assert q.sigma_u / q.sigma_w == pytest.approx(1 / 0.2593 ** 0.4, rel=1e-9)
    with pytest.raises(ValueError, match="intensity"):
        dryden_low_altitude(3.0, "gale")


def test_the_shaping_filters_psds_integrate_to_the_variances():
    p = dryden_low_altitude(3.048, "moderate")
    omega = np.logspace(-4, 4, 200_001)
    psd = dryden_psd(p, 12.0, omega)
    variance = np.trapezoid(psd, omega, axis=0)
    np.testing.assert_allclose(variance, [p.sigma_u ** 2, p.sigma_v ** 2, p.sigma_w ** 2],
                               rtol=2e-3)
    (num_u, den_u), _, _ = dryden_transfer_functions(p, 12.0)
    assert den_u == [p.length_u / 12.0, 1.0]  # time constant L_u / V


@pytest.fixture(scope="module")
def long_realisation():
    return DrydenGusts([0.0, 12.0, 0.0], 1500.0, "moderate", seed=11)


def test_a_realisation_has_the_filters_spectra_and_intensities(long_realisation):
    g = long_realisation
    p = g.parameters
    np.testing.assert_allclose(g.components.std(axis=0), [p.sigma_u, p.sigma_v, p.sigma_w],
                               rtol=0.06)
    f, S = signal.welch(g.components, fs=100.0, nperseg=4096, axis=0)
    measured = S / (2 * math.pi)  # per Hz -> per rad/s, one-sided
    expected = dryden_psd(p, g.airspeed, 2 * math.pi * f)
    for lo, hi in ((0.05, 0.5), (0.5, 2.0), (2.0, 10.0)):
        band = (f > lo) & (f < hi)
        np.testing.assert_allclose(measured[band].mean(axis=0) / expected[band].mean(axis=0),
                                   1.0, atol=0.12)


def test_a_realisation_is_seeded_held_and_along_the_mean_wind(long_realisation):
    g = long_realisation
    again = DrydenGusts([0.0, 12.0, 0.0], 1500.0, "moderate", seed=11)
    np.testing.assert_array_equal(again.samples, g.samples)
    other = DrydenGusts([0.0, 12.0, 0.0], 1500.0, "moderate", seed=12)
    assert not np.allclose(other.samples[:100], g.samples[:100])
    # u along the mean wind (+y), v across it (-x), w up; grid points are exact.
    np.testing.assert_allclose(g.samples[:, 1], g.components[:, 0])
    np.testing.assert_allclose(g.samples[:, 0], -g.components[:, 1])
    np.testing.assert_allclose(g.samples[:, 2], g.components[:, 2])
    np.testing.assert_allclose(g.velocity(g.times[7]), g.samples[7])
    mid = g.velocity(0.5 * (g.times[7] + g.times[8]))
    np.testing.assert_allclose(mid, 0.5 * (g.samples[7] + g.samples[8]))


def test_the_dryden_truth_adds_the_gusts_to_the_wind(long_realisation):
    sc = figure8(12.0, duration=3.0, truth=TruthModel(kind="dryden", turbulence="moderate",
                                                      turbulence_seed=11))
    source = make_source(sc)
    ctx = source.CreateDefaultContext()
    gusts = DrydenGusts([0.0, 12.0, 0.0], 4.0, "moderate", seed=11)
    for t in (0.0, 1.234, 2.9):
        ctx.SetTime(t)
        np.testing.assert_allclose(source.GetOutputPort("wind_velocity").Eval(ctx),
                                   [0.0, 12.0, 0.0] + gusts.velocity(t), atol=1e-12)


def test_truth_in_scenario_files_and_bad_values():
    s = scenario_from_dict({"preset": "figure8", "truth": {"kind": "dryden",
                                                            "turbulence": "severe"}})
    assert s.truth.kind == "dryden" and s.truth.turbulence == "severe"
    with pytest.raises(ScenarioFileError, match=r"scenario.truth.kind: unknown truth kind "
                                                r"'hurricane'; choose from \['in-class'"):
        scenario_from_dict({"truth": {"kind": "hurricane"}})
    with pytest.raises(ScenarioFileError, match="turbulence must be one of"):
        scenario_from_dict({"truth": {"turbulence": "gale"}})
    with pytest.raises(ValueError, match="rotor_drag"):
        TruthModel(rotor_drag=(0.1, -0.1, 0.0))
