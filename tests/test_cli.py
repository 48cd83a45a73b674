"""The command line and the benchmark's library code run end to end on short inputs."""

import os

import numpy as np

from drake_mlmpc.benchmarking import planner_solve_times
from drake_mlmpc.cli import main
from drake_mlmpc.params import MpcParams


def test_figure8_subcommand_prints_a_table_and_writes_the_plot(tmp_path, capsys):
    assert main(["figure8", "--duration", "0.4", "--wind", "0", "--out", str(tmp_path),
                 "--no-record"]) == 0
    out = capsys.readouterr().out
    assert "figure8_wind0" in out and "RMSE" in out
    assert os.path.getsize(tmp_path / "figure8_comparison.png") > 0


def test_planner_solve_times_along_the_figure8():
    r = planner_solve_times(MpcParams(), duration=0.6)
    assert len(r["solve_time"]) == 3
    assert np.all(r["success"])
    assert np.all(r["defect"] < 1e-3)
    assert np.all(r["solve_time"] > 0)


def test_train_subcommand_writes_a_loadable_model(tmp_path, capsys):
    from drake_mlmpc.learning import DatasetConfig, DisturbanceBasis, generate_dataset
    data = str(tmp_path / "dmeta.npz")
    generate_dataset(DatasetConfig(train_speeds=(0.0, 8.0), test_speeds=(4.0,),
                                   ground_duration=1.5, platform_duration=1.0),
                     progress=False).save(data)
    model = str(tmp_path / "model.npz")
    assert main(["train", "--dataset", data, "--steps", "5", "--output", model]) == 0
    out = capsys.readouterr().out
    assert "held-out" in out and "wrote" in out
    basis = DisturbanceBasis.load(model)
    assert basis.lipschitz_bound() <= basis.gamma * (1 + 1e-9)
