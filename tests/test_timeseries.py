"""The exported time series: every logged signal with its time base and units, one group per
configuration and scenario, the same values read back from npz and from CSV."""

import numpy as np
import pytest

from drake_mlmpc.report.comparison import run_experiment
from drake_mlmpc.scenario.scenario import obstacle_course
from drake_mlmpc.report.timeseries import read_timeseries, write_timeseries


@pytest.fixture(scope="module")
def runs():
    return run_experiment("obstacles", ("nominal", "ml-mpc"), "rti", progress=False,
                          scenarios=[obstacle_course(12.0, duration=0.6)])


def test_every_signal_is_written_with_its_time_base_and_units(runs, tmp_path):
    path = tmp_path / "ts.npz"
    write_timeseries(runs, str(path))
    series = read_timeseries(str(path))
    assert sorted(series) == ["ml-mpc/obstacles_wind12", "nominal/obstacles_wind12"]
    full = series["ml-mpc/obstacles_wind12"]
    run = runs[1]
    assert set(full) == {"state", "reference", "true_force", "estimate", "desired_state",
                         "adaptation", "covariance", "control", "plan_positions", "plan_velocities",
                         "tube_margins", "solver_stats"}
    np.testing.assert_array_equal(full["state"].values, run.result.states)
    np.testing.assert_array_equal(full["state"].times, run.result.times)
    assert full["state"].units == ("m",) * 3 + ("m/s",) * 3 + ("rad",) * 3 + ("rad/s",) * 3
    assert full["true_force"].columns == ("fx", "fy", "fz") and full["true_force"].units[0] == "N"
    # The planner's signals at its own 50 Hz, one row per period: a row holds the plan flown
    # up to that instant (its solve time t0 a period earlier; the re-plan there follows).
    plans = full["plan_positions"]
    assert len(plans.times) == len(run.result.solve_log_times) == 31
    np.testing.assert_allclose(plans.values[1:, 0], plans.times[:-1], atol=1e-12)
    assert plans.columns[:4] == ("t0", "p0_x", "p0_y", "p0_z")
    assert full["tube_margins"].values.shape == (31, 20) and np.all(full["tube_margins"].values > 0)
    assert full["covariance"].columns[:2] == ("P1_1", "P1_2")
    assert "tube_margins" not in series["nominal/obstacles_wind12"]


def test_the_csv_holds_the_same_values(runs, tmp_path):
    write_timeseries(runs, str(tmp_path / "ts.npz"))
    write_timeseries(runs, str(tmp_path / "ts.csv"))
    npz, csv = read_timeseries(str(tmp_path / "ts.npz")), read_timeseries(str(tmp_path / "ts.csv"))
    assert sorted(npz) == sorted(csv)
    for group in npz:
        assert sorted(npz[group]) == sorted(csv[group])
        for name, signal in npz[group].items():
            np.testing.assert_array_equal(csv[group][name].values, signal.values)
            np.testing.assert_allclose(csv[group][name].times, signal.times, atol=1e-6)
            assert csv[group][name].units == signal.units
    header = (tmp_path / "ts.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["configuration", "scenario", "time [s]", "state.x [m]"]
