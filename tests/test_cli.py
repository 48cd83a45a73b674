"""The command line and the benchmark's library code run end to end on short inputs."""

import os

import numpy as np
import pytest

from drake_mlmpc.benchmarking import planner_solve_times
from drake_mlmpc.cli import main
from drake_mlmpc.params import MpcParams


def test_figure8_is_short_for_run_figure8(tmp_path, capsys):
    assert main(["figure8", "--config", "nominal", "--duration", "0.4",
                 "--plots", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "nominal" in out and "figure8_wind12" in out and "RMSE" in out
    assert os.path.getsize(tmp_path / "figure8_wind12_error.png") > 0


def test_config_list_prints_every_registered_configuration(capsys):
    from drake_mlmpc.configurations import get, names
    assert main(["run", "figure8", "--config", "list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(names()) >= 3
    for line, name in zip(out, names()):
        assert line.split()[0] == name and get(name).description in line


def test_planner_solve_times_along_the_figure8():
    r = planner_solve_times(MpcParams(), duration=0.6)
    assert len(r["solve_time"]) == 3
    assert np.all(r["success"])
    assert np.all(r["defect"] < 1e-3)
    assert np.all(r["solve_time"] > 0)


def test_train_subcommand_writes_a_loadable_model(tmp_path, capsys):
    from drake_mlmpc.datagen import generate_dataset
    from drake_mlmpc.learning import DatasetConfig, DisturbanceBasis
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


def test_run_flies_a_model_and_a_metric_of_ones_own(tmp_path, capsys, basis, metric):
    import dataclasses
    import json
    # phi = [0 | I]: the network's output zeroed, so only the constant force is adapted.
    flat = dataclasses.replace(basis, weights=basis.weights[:-1] + (0 * basis.weights[-1],),
                               biases=basis.biases[:-1] + (0 * basis.biases[-1],))
    model, metric_file = tmp_path / "model.npz", tmp_path / "metric.npz"
    flat.save(str(model))
    metric.save(str(metric_file))
    rmse = {}
    for name, extra in (("shipped", []), ("own", ["--model", str(model), "--metric",
                                                  str(metric_file)])):
        path = tmp_path / f"{name}.json"
        assert main(["run", "figure8", "--config", "ml-mpc", "--duration", "0.6",
                     "--json", str(path)] + extra) == 0
        rmse[name] = json.loads(path.read_text())["runs"][0]["rmse"]
    assert rmse["own"] != rmse["shipped"]  # the planner and the CBAC flew the file's phi
    capsys.readouterr()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(model.read_bytes()[:1000])
    for option in ("--model", "--metric"):
        assert main(["run", "figure8", "--config", "ml-mpc", option, str(truncated)]) == 1
        err = capsys.readouterr().err
        assert err.startswith("error: ") and "truncated.npz" in err and err.count("\n") == 1


@pytest.mark.slow
def test_tube_calibrate_then_test_end_to_end(tmp_path, capsys):
    """11 short flights (1 shape run, 10 scores) give a delta = 0.1 tube (the 10th of 10
    scores); `tube test` scores it on the same table and reports each group."""
    import yaml
    from drake_mlmpc.conformal import load_tube
    spec = {"name": "t", "output": str(tmp_path / "t.csv"), "configurations": ["ml-mpc"],
            "backend": "rti", "seeds": {"start": 0, "count": 11},
            "scenarios": [{"preset": "obstacles", "name": "o", "duration": 2.7,
                           "mpc": {"tube": "heuristic"}}],
            "tube": {"delta": 0.1, "shape_runs": 1, "output": str(tmp_path / "t.npz")}}
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["tube", "calibrate", str(path), "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "n = 10 calibration runs (+ 1 shape runs), delta = 0.1" in out
    tube = load_tube(str(tmp_path / "t.npz"))
    assert tube.n == 10 and tube.metadata["configuration"] == "ml-mpc"
    assert tube.metadata["backend"] == "rti" and len(tube.margins) == 21
    # The largest of the 10 scores: no calibration run leaves the tube.
    assert " 0     0.000 [" in out
    assert main(["tube", "test", str(path), "--tube", str(tmp_path / "t.npz"),
                 "--workers", "1"]) == 0
    out = capsys.readouterr().out
    assert "o / in-class: 11 runs, flown tube heuristic" in out


@pytest.mark.parametrize("content, expected", [
    ("preset: figure8\nduration: [1, 2\n", "not valid YAML at line 3, column 1: expected ','"),
    ('preset: figure8\nduration: "ten"\n', "s.yaml.duration: expected a number, got 'ten' (str)"),
    ("preset: figure8\nquadrotor: {mass: -1}\n", "s.yaml.quadrotor: mass must be positive"),
    ("preset: figure8\nwind: {speed: 100}\n", "wind speed must lie in [0, 30] m/s, got 100"),
    ("preset: figure8\nfaults: {fail_every: 1.5}\n", "faults.fail_every: expected an integer"),
    ("preset: figure8\nbogus: 1\n", "unknown key 'bogus' for Scenario"),
])
def test_a_bad_scenario_file_is_one_line_naming_the_field(tmp_path, capsys, content, expected):
    path = tmp_path / "s.yaml"
    path.write_text(content)
    assert main(["run", "figure8", "--config", "nominal", "--scenario", str(path)]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and expected in err, err
    assert "Traceback" not in err and len(err.splitlines()) == 1


def test_bad_options_and_outputs_fail_before_anything_is_flown(tmp_path, capsys, monkeypatch):
    import drake_mlmpc.runner as runner

    def no_flight(*args, **kwargs):
        raise AssertionError("flew before checking its options")
    monkeypatch.setattr(runner, "run_experiment", no_flight)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    cases = [(["--duration", "0"], "--duration must be a positive flight time [s], got 0"),
             (["--duration", "-1"], "got -1"),
             (["--json", str(blocker / "x.json")], f"--json {blocker / 'x.json'}: cannot write"),
             (["--html", str(tmp_path)], "is a folder, expected a file name"),
             (["--plots", str(blocker)], f"--plots {blocker}: cannot write")]
    for extra, expected in cases:
        assert main(["run", "figure8", "--config", "nominal"] + extra) == 1, extra
        err = capsys.readouterr().err
        assert expected in err and "Traceback" not in err, (extra, err)


def test_ctrl_c_says_how_to_resume_and_exits_130(monkeypatch, capsys):
    import drake_mlmpc.cli as cli

    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "_run", interrupted)
    assert main(["summary", "whatever.csv"]) == 130
    assert "interrupted: rerun the same command to resume" in capsys.readouterr().err


def test_outputs_are_written_atomically(tmp_path):
    from drake_mlmpc.outputs import atomic_path, write_text
    path = tmp_path / "r.json"
    write_text(str(path), "old")
    with pytest.raises(RuntimeError):
        with atomic_path(str(path)) as tmp:
            with open(tmp, "w") as f:
                f.write("half")
            raise RuntimeError("the writer failed")
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's private 0600


def test_progress_is_drawn_on_a_terminal_only(monkeypatch):
    import io
    import sys
    from drake_mlmpc.progress import Progress

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for stream, drawn in ((Terminal(), True), (io.StringIO(), False)):
        monkeypatch.setattr(sys, "stderr", stream)
        with Progress(4, "campaign", "run") as bar:
            assert bar.shown == drawn
            for _ in range(4):
                bar.update(1, crashed=0)
        text = stream.getvalue()
        assert ("campaign" in text and "4/4" in text and "crashed=0" in text) == drawn, text
        assert (text == "") != drawn
    monkeypatch.setattr(sys, "stderr", Terminal())
    with Progress(16.0, "figure8", "s simulated", fractional=True) as bar:
        bar.set(8.0)
        bar.set(16.0)
    assert "16.0/16 s simulated" in sys.stderr.getvalue()


@pytest.mark.parametrize("command", [[], ["run"], ["campaign"], ["tube"], ["summary"],
                                     ["train"], ["ccm"], ["benchmark"]])
def test_every_help_page_prints(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(command + ["--help"])
    assert exit_.value.code == 0 and "usage: drake-mlmpc" in capsys.readouterr().out
