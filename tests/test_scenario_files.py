"""Scenario files and bad input: every entry point names the offending field."""

import math

import numpy as np
import pytest

from drake_mlmpc.ccm.bounds import chi2_radius
from drake_mlmpc.tube.heuristic import planning_tube
from drake_mlmpc.scenario.files import ScenarioFileError, load_scenario, scenario_from_dict
from drake_mlmpc.model.params import MAX_WIND_SPEED, MpcParams, QuadrotorParams, WindProfile
from drake_mlmpc.model.trajectories import PlatformMotion


def test_a_scenario_file_overrides_its_preset_at_any_depth(tmp_path):
    path = tmp_path / "gusty.yaml"
    path.write_text("""
preset: obstacles
name: gusty
duration: 6.0
wind: {kind: gust, speed: 12.0, speed_before: 2.0, start_time: 1.0, duration: 2.0}
mpc: {backend: rti, period: 0.02}
faults: {position_noise: 0.01, seed: 4, planner_delay: 0.05}
obstacles:
  - {centre: [0.0, 0.35, 1.0], radius: 0.2, kind: cylinder}
quadrotor: {mass: 1.2}
""")
    s = load_scenario(str(path))
    assert s.name == "gusty" and s.duration == 6.0
    assert s.wind.kind == "gust" and s.wind.speed_before == 2.0
    assert s.wind.direction == (0.0, 1.0, 0.0)  # the preset's, untouched
    assert s.mpc.backend == "rti" and s.mpc.period == 0.02 and s.mpc.horizon == 20
    assert s.faults.position_noise == 0.01 and s.faults.seed == 4
    assert len(s.obstacles) == 1 and s.obstacles[0].centre == (0.0, 0.35, 1.0)
    assert s.quadrotor.mass == 1.2 and s.quadrotor.hover_thrust == pytest.approx(1.2 * 9.81)


def test_a_reference_kind_replaces_the_reference():
    s = scenario_from_dict({"reference": {"kind": "platform", "descent_rate": 0.3}})
    assert isinstance(s.reference, PlatformMotion) and s.reference.descent_rate == 0.3
    assert s.is_landing
    s2 = scenario_from_dict({"preset": "landing_platform", "reference": {"descent_rate": 0.2}})
    assert s2.reference.descent_rate == 0.2 and s2.reference.velocity == (0.3, 0.0, 0.0)


def test_a_true_vehicle_is_the_believed_one_with_fields_changed(tmp_path):
    path = tmp_path / "heavy.yaml"
    path.write_text("preset: figure8\nquadrotor: {max_thrust: 30.0}\n"
                    "true_quadrotor: {mass: 1.1}\n")
    s = load_scenario(str(path))
    assert s.quadrotor.mass == 1.0 and s.quadrotor.max_thrust == 30.0
    assert s.true_quadrotor.mass == 1.1 and s.true_quadrotor.max_thrust == 30.0
    assert s.simulated_quadrotor is s.true_quadrotor
    assert scenario_from_dict({"preset": "figure8", "true_quadrotor": None}).true_quadrotor is None
    with pytest.raises(ScenarioFileError, match=r"scenario.true_quadrotor: unknown key 'mas'"):
        scenario_from_dict({"preset": "figure8", "true_quadrotor": {"mas": 1.1}})
    with pytest.raises(ScenarioFileError, match=r"scenario.true_quadrotor: mass must be positive"):
        scenario_from_dict({"true_quadrotor": {"mass": -1.0}})


@pytest.mark.parametrize("data, where, what", [
    ({"wind": {"sped": 3.0}}, "scenario.wind", "unknown key 'sped'"),
    ({"colour": "red"}, "scenario", "unknown key 'colour'"),
    ({"preset": "mars"}, "scenario.preset", "unknown preset 'mars'"),
    ({"reference": {"kind": "circle"}}, "scenario.reference.kind", "'circle'"),
    ({"obstacles": [{"centre": [0, 0], "radius": 1}]}, r"scenario.obstacles\[0\]", "centre"),
    ({"obstacles": [{"centre": [0, 0, 1], "radius": 0.2, "height": 2}]},
     r"scenario.obstacles\[0\]", "unknown key 'height'"),
    ({"duration": {"seconds": 1}}, "scenario.duration", "expected a value"),
    ({"duration": 0.0}, "scenario", "duration must be positive"),
    ({"quadrotor": {"mass": -1.0}}, "scenario.quadrotor", "mass must be positive"),
    ({"quadrotor": {"inertia": [0.01, -0.01, 0.02]}}, "scenario.quadrotor",
     "inertia must be positive definite"),
    ({"quadrotor": {"inertia": [0.01, 0.01]}}, "scenario.quadrotor", "inertia"),
    ({"mpc": {"horizon": 0}}, "scenario.mpc", "horizon must be a positive integer"),
    ({"mpc": {"period": 0.0}}, "scenario.mpc", "period must be positive"),
    ({"mpc": {"time_step": -0.1}}, "scenario.mpc", "time_step must be positive"),
    ({"mpc": {"backend": "snopt"}}, "scenario.mpc", "backend"),
    ({"estimator": {"period": 0.0}}, "scenario.estimator", "period must be positive"),
    ({"cbac": {"period": -1.0}}, "scenario.cbac", "period must be positive"),
    ({"wind": {"speed": 40.0}}, "scenario.wind", "speed must lie in"),
    ({"wind": {"speed": -3.0}}, "scenario.wind", "speed must lie in"),
    ({"wind": {"kind": "sinusoid", "speed": 28.0, "amplitude": 5.0}}, "scenario.wind",
     "amplitude"),
    ({"wind": {"direction": [0, 0, 0]}}, "scenario.wind", "direction must be non-zero"),
    ({"wind": {"speed": float("nan")}}, "scenario.wind", "speed must be finite"),
    ({"faults": {"fail_every": -1}}, "scenario.faults", "fail_every"),
    ({"initial_state": [0.0] * 11}, "scenario", "initial_state"),
])
def test_bad_scenario_data_names_the_key(data, where, what):
    with pytest.raises(ScenarioFileError, match=where) as err:
        scenario_from_dict(data)
    assert err.match(what)


def test_unreadable_and_malformed_files_name_the_file(tmp_path):
    with pytest.raises(ScenarioFileError, match="nowhere.yaml"):
        load_scenario(str(tmp_path / "nowhere.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("wind: {speed: [1, 2\n")
    with pytest.raises(ScenarioFileError, match="bad.yaml.*not valid YAML"):
        load_scenario(str(bad))
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioFileError, match=r"list.yaml\[0\]: expected a mapping"):
        load_scenario(str(listed))


def test_constructors_reject_bad_values_by_name():
    with pytest.raises(ValueError, match="mass"):
        QuadrotorParams(mass=0.0)
    with pytest.raises(ValueError, match="positive definite"):
        QuadrotorParams(inertia=((1.0, 2.0, 0.0), (2.0, 1.0, 0.0), (0.0, 0.0, 1.0)))
    with pytest.raises(ValueError, match="horizon"):
        MpcParams(horizon=-3)
    with pytest.raises(ValueError, match="period"):
        MpcParams(period=float("inf") * 0)
    with pytest.raises(ValueError, match=f"{MAX_WIND_SPEED:g}"):
        WindProfile(speed=MAX_WIND_SPEED + 1)


@pytest.mark.parametrize("delta", [0.0, 1.0, -0.1, 1.5, float("nan")])
def test_confidence_levels_outside_zero_one_are_rejected(delta, basis, metric):
    with pytest.raises(ValueError, match="delta"):
        planning_tube(metric, basis, delta=delta)
    with pytest.raises(ValueError, match="delta"):
        chi2_radius(np.eye(3), delta)


def test_tube_rejects_a_negative_margin_or_mass(basis, metric):
    with pytest.raises(ValueError, match="d_bar"):
        planning_tube(metric, basis, d_bar=-0.1)
    with pytest.raises(ValueError, match="mass"):
        planning_tube(metric, basis, mass=0.0)
    assert math.isfinite(planning_tube(metric, basis)(np.array([0.5]), basis.a_init,
                                                      basis.p_init)[0])


def test_a_scenario_saved_as_flown_flies_again_to_the_same_numbers(tmp_path, capsys):
    """run --save-scenario, then run --scenario on that file: the same scenarios (both
    landings, RTI's period, the shortened flight) and the same RMSE to 1e-9."""
    import json
    from drake_mlmpc.cli import main
    from drake_mlmpc.scenario.experiments import experiment_scenarios
    from drake_mlmpc.scenario.files import load_scenarios
    saved = tmp_path / "landing.yaml"
    assert main(["run", "landing", "--config", "ml-mpc", "--backend", "rti", "--duration", "0.5",
                 "--save-scenario", str(saved), "--json", str(tmp_path / "a.json")]) == 0
    assert load_scenarios(str(saved)) == experiment_scenarios("landing", "rti", 0.5)
    assert main(["run", "landing", "--config", "ml-mpc", "--scenario", str(saved),
                 "--json", str(tmp_path / "b.json")]) == 0
    first, again = (json.loads((tmp_path / f"{n}.json").read_text())["runs"] for n in "ab")
    assert [r["scenario"] for r in again] == ["landing_ground", "landing_platform"]
    for a, b in zip(first, again):
        assert abs(a["rmse"] - b["rmse"]) <= 1e-9 and b["rmse"] > 0
    assert f"wrote {saved}" in capsys.readouterr().out
