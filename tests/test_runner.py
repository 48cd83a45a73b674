"""The user-facing run: its JSON layout is stable, and the command writes what it says."""

import json
import math
import os
from dataclasses import replace

import numpy as np
import pytest

from drake_mlmpc.cli import main
from drake_mlmpc.flight.metrics import run_metrics
from drake_mlmpc.scenario.experiments import experiment_scenarios
from drake_mlmpc.report.comparison import run_experiment
from drake_mlmpc.scenario.files import scenario_from_dict
from drake_mlmpc.report.tables import JSON_SCHEMA, RUN_KEYS, results_json


def test_json_schema_is_stable(tmp_path, capsys):
    path = tmp_path / "landing.json"
    assert main(["run", "landing", "--config", "nominal", "--duration", "0.6",
                 "--json", str(path), "--plots", str(tmp_path / "plots")]) == 0
    data = json.loads(path.read_text())
    # The layout of drake-mlmpc/run/6: changing it must change JSON_SCHEMA.
    assert JSON_SCHEMA == "drake-mlmpc/run/6"
    assert set(data) == {"schema", "version", "experiment", "backend", "runs"}
    from drake_mlmpc import __version__
    assert data["version"] == __version__
    assert data["schema"] == JSON_SCHEMA and data["experiment"] == "landing"
    assert data["backend"] == "ipopt"
    assert [r["scenario"] for r in data["runs"]] == ["landing_ground", "landing_platform"]
    flown_scenarios = experiment_scenarios("landing", "ipopt", 0.6)
    for run, scenario in zip(data["runs"], flown_scenarios):
        # What was saved comes back: the scenario as flown, ground effect's inf radius too.
        assert scenario_from_dict(run["scenario_data"]) == scenario
        assert set(run) == set(RUN_KEYS) | {"final_height_error", "touchdown_vertical_speed",
                                            "wall_time_s", "scenario_data"}
        assert run["wall_time_s"] > 0
        flown = run["scenario_data"]  # the whole scenario, as data
        assert flown["name"] == run["scenario"] and flown["duration"] == 0.6
        assert flown["mpc"]["backend"] == "ipopt" and flown["quadrotor"]["mass"] == 1.0
        assert flown["mpc"]["terminal_position_tolerance"] == 0.05
        assert run["configuration"] == "nominal"
        assert isinstance(run["fallbacks"], int) and run["fallbacks"] == 0
        assert run["overruns"] == 0 and isinstance(run["saturated_samples"], int)
        assert run["rmse"] >= 0 and run["solve_time_p90_ms"] >= run["solve_time_median_ms"] > 0
    for scenario in ("landing_ground", "landing_platform"):
        for kind in ("path", "error", "force"):
            assert os.path.getsize(tmp_path / "plots" / f"{scenario}_{kind}.png") > 10_000
    out = capsys.readouterr().out
    assert "landing_ground" in out and "wrote" in out


def test_obstacle_runs_report_clearances():
    runs = run_experiment("obstacles", ("nominal",), duration=0.4, progress=False)
    data = results_json(runs, "obstacles", "ipopt")
    run = data["runs"][0]
    assert {"min_clearance_0", "min_clearance_1"} <= set(run)
    assert all(np.isfinite(run[k]) for k in ("min_clearance_0", "min_clearance_1"))


def test_the_startup_error_is_the_largest_error_of_the_first_two_seconds():
    run = run_experiment("figure8", ("nominal",), duration=2.5, progress=False)[0]
    r, m = run.result, run.metrics
    err = np.linalg.norm(r.states[:, 0:3] - r.references[:, 0:3], axis=1)
    assert m["startup_error"] == pytest.approx(err[r.times < 2.0].max(), rel=1e-12)
    assert err[r.times >= 2.0].max() > 0 and m["startup_error"] <= m["max_error"]


def test_the_force_error_is_the_estimates_miss_from_two_seconds_on():
    run = run_experiment("figure8", ("ml-mpc",), duration=2.5, progress=False)[0]
    r, m = run.result, run.metrics
    late = r.times >= 2.0
    miss = np.linalg.norm(r.true_force[late] - r.estimate[late], axis=1)
    assert m["force_error"] == pytest.approx(np.sqrt(np.mean(miss ** 2)), rel=1e-12)
    assert 0 < m["force_error"] < np.sqrt(np.mean(np.sum(r.true_force[late] ** 2, axis=1)))


def test_the_settled_error_is_the_mean_error_after_ten_seconds():
    run = run_experiment("figure8", ("nominal",), duration=2.5, progress=False)[0]
    assert math.isnan(run.metrics["settled_error"])  # a flight of 10 s or less has none
    # The same samples 9 s later: those past 10 s are the ones averaged.
    late = replace(run.result, times=run.result.times + 9.0)
    m = run_metrics(late, run.scenario)
    err = np.linalg.norm(late.states[:, 0:3] - late.references[:, 0:3], axis=1)
    after = late.times > 10.0
    assert 0 < after.sum() < len(after)
    assert m["settled_error"] == pytest.approx(err[after].mean(), rel=1e-12)


def test_unknown_configuration_is_rejected():
    with pytest.raises(ValueError, match="ml-magic"):
        run_experiment("figure8", ("ml-magic",), duration=0.2)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["ipopt", "rti"])
def test_full_method_clears_the_obstacles_and_stays_in_its_tube(backend):
    # The ideal vehicle: the one the shipped tube was calibrated on.
    from drake_mlmpc.model.params import IDEAL_VEHICLE
    scenarios = [replace(s, vehicle=IDEAL_VEHICLE)
                 for s in experiment_scenarios("obstacles", backend)]
    runs = run_experiment("obstacles", ("ml-mpc",), backend, progress=False,
                          scenarios=scenarios)
    m = runs[0].metrics
    assert m["min_clearance_0"] > 0.1 and m["min_clearance_1"] > 0.1
    assert m["tube_violation_fraction"] <= 0.05  # delta = 0.05
    assert m["final_error"] < 0.05  # it reached the goal
    assert m["fallbacks"] <= 0.1 * m["solves"]


def test_run_flies_a_scenario_file(tmp_path, capsys):
    path = tmp_path / "short.yaml"
    path.write_text("preset: figure8\nname: short_noisy\nduration: 0.4\n"
                    "mpc: {backend: rti}\nfaults: {position_noise: 0.01, fail_every: 4}\n")
    out = tmp_path / "short.json"
    assert main(["run", "figure8", "--scenario", str(path), "--config", "nominal",
                 "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["backend"] == "rti"  # the file's
    run, = data["runs"]
    assert run["scenario"] == "short_noisy"
    assert run["fallbacks"] == run["solves"] // 4 > 0
    assert "short_noisy" in capsys.readouterr().out
    path.write_text("preset: figure8\nwnid: {speed: 3}\n")
    assert main(["run", "figure8", "--scenario", str(path)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "unknown key 'wnid'" in err and "\n" not in err
    with pytest.raises(ValueError, match="unknown key 'wnid'"):
        main(["--debug", "run", "figure8", "--scenario", str(path)])


def test_run_tables_fit_100_columns():
    from types import SimpleNamespace
    from drake_mlmpc.report.tables import TABLE_WIDTH, format_table
    metrics = {k: 0 for k in ("fallbacks", "overruns", "skipped_estimator_updates", "solves")}
    metrics["saturated_samples"] = 3
    metrics.update(rmse=0.0152, max_error=0.083, final_error=0.0043, solve_time_median_ms=93.5,
                   solve_time_p90_ms=110.5, realtime_factor=1.73, min_clearance_0=0.13,
                   calibrated_tube_exceeded=0.0, a_rather_long_metric_name_from_a_user=1.0)
    runs = [SimpleNamespace(configuration=name, scenario=SimpleNamespace(name="obstacles_wind12"),
                            metrics=metrics) for name in ("ml-cbac-diff", "offset-free")]
    text = format_table(runs)
    assert max(len(line) for line in text.splitlines()) <= TABLE_WIDTH
    assert "min_clearance_0" in text and "saturated_samples" in text  # the second table
    assert "skipped_estimator_updates" not in text  # a zero counter is left out
    assert text.splitlines()[1].startswith("ml-cbac-diff")


def test_run_tables_mark_collisions_and_numbers_that_are_not(capsys):
    from types import SimpleNamespace
    from drake_mlmpc.report.tables import format_table
    metrics = dict(rmse=0.2, max_error=0.3, final_error=0.1, solve_time_median_ms=float("nan"),
                   solve_time_p90_ms=float("nan"), fallbacks=0, overruns=0, solves=0,
                   realtime_factor=2.0, min_clearance_0=-0.014, min_clearance_1=0.5,
                   time_to_goal=float("nan"))
    runs = [SimpleNamespace(configuration="nominal", scenario=SimpleNamespace(name="obstacles"),
                            metrics=metrics)]
    lines = format_table(runs).splitlines()
    assert lines[1].split()[5:7] == ["n/a", "n/a"]  # no solve: no solve time
    assert next(line for line in lines if "min_clearance_0" in line).endswith("-0.0140  COLLISION")
    assert next(line for line in lines if "min_clearance_1" in line).endswith("0.5000")
    assert next(line for line in lines if "time_to_goal" in line).endswith("n/a")
    assert lines[-1] == "collision: nominal on obstacles: its body entered obstacle 0 (0.014 m deep)"
    metrics["tube_note"] = "flew the heuristic tube: t.npz is out of scope (...)"
    lines = format_table(runs).splitlines()
    assert lines[-1] == ("tube: nominal on obstacles: flew the heuristic tube: t.npz is out of "
                         "scope (...)")
    assert "nan" not in "\n".join(lines) and max(len(line) for line in lines) <= 100


def test_the_run_table_says_when_the_true_vehicle_is_not_the_believed_one():
    import dataclasses
    from types import SimpleNamespace
    from drake_mlmpc.report.tables import TABLE_WIDTH, format_table
    from drake_mlmpc.scenario.scenario import figure8
    metrics = dict(rmse=0.2, max_error=0.3, final_error=0.1, solve_time_median_ms=5.0,
                   solve_time_p90_ms=6.0, fallbacks=0, overruns=0, solves=10,
                   realtime_factor=2.0)
    base = figure8(12.0)
    heavy = dataclasses.replace(base, true_quadrotor=dataclasses.replace(base.quadrotor,
                                                                         mass=1.2))
    runs = [SimpleNamespace(configuration=c, scenario=s, metrics=metrics)
            for s in (base, heavy) for c in ("nominal", "ml-mpc")]
    assert heavy.name == base.name == "figure8_wind12"  # the name does not say it
    lines = format_table(runs).splitlines()
    note = "true vehicle: scenario figure8_wind12 flies a vehicle of mass 1.2 kg (believed 1 kg)"
    assert lines.count(note) == 1 and lines[-1] == note  # once for the two runs of it
    # The rows themselves are as without a true vehicle.
    plain = format_table([r for r in runs if r.scenario is base]).splitlines()
    assert lines[1:3] == plain[1:3] == lines[3:5]
    # A true vehicle equal to the believed one, or none at all, is not a note.
    same = dataclasses.replace(base, true_quadrotor=base.quadrotor)
    assert "true vehicle" not in format_table(
        [SimpleNamespace(configuration="nominal", scenario=same, metrics=metrics)])
    # Every parameter that differs is named, within the table's width.
    odd = dataclasses.replace(base, name="odd", true_quadrotor=dataclasses.replace(
        base.quadrotor, mass=1.3, inertia=(0.01, 0.01, 0.02), max_thrust=30.0))
    text = format_table([SimpleNamespace(configuration="nominal", scenario=odd,
                                         metrics=metrics)])
    assert "mass 1.3 kg (believed 1 kg)" in text and "max_thrust 30 N (believed 25 N)" in text
    assert "inertia (0.01, 0.01, 0.02) kg m^2 (believed (0.0082, 0.0082, 0.0149) kg m^2)" in \
        text.replace("\n  ", " ")
    assert max(len(line) for line in text.splitlines()) <= TABLE_WIDTH


def test_run_flies_the_vehicle_it_is_told(tmp_path, capsys):
    import yaml
    saved = tmp_path / "flown.yaml"
    assert main(["run", "figure8", "--config", "nominal", "--backend", "rti", "--duration",
                 "0.2", "--vehicle", "ideal", "--save-scenario", str(saved)]) == 0
    flown = yaml.safe_load(saved.read_text())
    flown = flown if isinstance(flown, list) else [flown]
    assert {s["vehicle"]["kind"] for s in flown} == {"ideal"}
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:  # a usage error, as a bad --backend is
        main(["run", "figure8", "--config", "nominal", "--vehicle", "heavy"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--vehicle" in err and "'heavy'" in err
    assert "realistic" in err
