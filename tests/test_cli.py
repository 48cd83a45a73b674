"""The command line and the benchmark's library code run end to end on short inputs."""

import os

import numpy as np
import pytest

from drake_mlmpc.report.timing import planner_solve_times
from drake_mlmpc.cli import main
from drake_mlmpc.model.params import MpcParams


def test_figure8_is_short_for_run_figure8(tmp_path, capsys):
    assert main(["figure8", "--config", "nominal", "--duration", "0.4",
                 "--plots", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "nominal" in out and "figure8_wind12" in out and "RMSE" in out
    assert os.path.getsize(tmp_path / "figure8_wind12_error.png") > 0


def test_config_list_prints_every_registered_configuration(capsys):
    from drake_mlmpc.flight.configurations import get, names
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
    from drake_mlmpc.flight.datagen import generate_dataset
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
    from drake_mlmpc.tube.calibrated import load_tube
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
    import drake_mlmpc.report.comparison as comparison

    def no_flight(*args, **kwargs):
        raise AssertionError("flew before checking its options")
    monkeypatch.setattr(comparison, "run_experiment", no_flight)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    cases = [(["--duration", "0"], "--duration must be a positive flight time [s], got 0"),
             (["--duration", "-1"], "got -1"),
             (["--json", str(blocker / "x.json")],
              f"--json {blocker / 'x.json'}: cannot write there ({blocker} is a file, not a "
              f"folder)"),
             (["--save-scenario", str(blocker / "s.yaml")], "--save-scenario"),
             (["--timeseries", str(tmp_path)], "is a folder, expected a file name"),
             (["--truth", "hurricane"], "--truth: unknown truth kind 'hurricane'"),
             (["--truth", "no_such_module:f"], "cannot import 'no_such_module'"),
             (["--html", str(tmp_path)], "is a folder, expected a file name"),
             (["--plots", str(blocker)], f"--plots {blocker}: cannot write")]
    for extra, expected in cases:
        assert main(["run", "figure8", "--config", "nominal"] + extra) == 1, extra
        err = capsys.readouterr().err
        assert expected in err and "Traceback" not in err, (extra, err)


def test_ctrl_c_says_how_to_resume_and_exits_130(monkeypatch, capsys):
    import drake_mlmpc.campaign as campaign

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(campaign, "read_results", interrupted)
    assert main(["summary", "whatever.csv"]) == 130
    assert "interrupted: rerun the same command to resume" in capsys.readouterr().err


def test_outputs_are_written_atomically(tmp_path):
    from drake_mlmpc.core.files import atomic_path, write_text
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


def test_progress_is_a_bar_on_a_terminal_and_plain_lines_elsewhere(monkeypatch):
    import io
    import sys
    from drake_mlmpc.core.progress import Progress, set_quiet

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    for stream, drawn in ((Terminal(), True), (io.StringIO(), False)):
        monkeypatch.setattr(sys, "stderr", stream)
        with Progress(4, "campaign", "run") as bar:
            assert bar.shown
            for _ in range(4):
                bar.update(1, crashed=0)
        text = stream.getvalue()
        assert "campaign" in text and "4/4" in text and "crashed=0" in text, text
        assert ("\r" in text) == drawn, text  # a bar redraws itself; lines never do
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    for quiet, enabled in ((True, True), (False, False)):
        set_quiet(quiet)
        try:
            with Progress(4, "campaign", "run", enabled=enabled) as bar:
                assert not bar.shown
                bar.update(4)
        finally:
            set_quiet(False)
    assert sys.stderr.getvalue() == ""
    monkeypatch.setattr(sys, "stderr", Terminal())
    with Progress(16.0, "figure8", "s simulated", fractional=True) as bar:
        bar.set(8.0)
        bar.set(16.0)
    assert "16.0/16 s simulated" in sys.stderr.getvalue()


def test_progress_lines_off_a_terminal_come_first_every_30_s_and_last(monkeypatch):
    import io
    import sys
    from drake_mlmpc.core.progress import LINE_INTERVAL, Progress
    assert LINE_INTERVAL == 30.0
    now = [100.0]
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with Progress(40, "campaign", "run", clock=lambda: now[0]) as bar:
        for i in range(40):  # 40 runs of 7 s: 280 s, one line at least 30 s after another
            now[0] += 7.0
            bar.update(1, crashed=i // 20)
    lines = sys.stderr.getvalue().splitlines()
    assert lines[0] == "campaign: 0/40 run (0%), 0:00 elapsed, ? left"
    assert lines[1] == "campaign: 5/40 run (12%), 0:35 elapsed, 4:05 left, crashed=0"
    assert lines[-1] == "campaign: 40/40 run (100%), 4:40 elapsed, 0:00 left, crashed=1"
    assert len(lines) == 9  # the first, then one every 35 s (5 runs), the last among them
    assert "\r" not in sys.stderr.getvalue()
    # Simulated seconds, set by a monitor each step: the last line is the end, once.
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with Progress(16.0, "figure8", "s simulated", fractional=True, clock=lambda: now[0]) as bar:
        for k in range(1, 1601):
            now[0] += 0.1
            bar.set(round(0.01 * k, 2))
        bar.close()
    lines = sys.stderr.getvalue().splitlines()
    assert lines == ["figure8: 0.0/16 s simulated (0%), 0:00 elapsed, ? left",
                     "figure8: 3.0/16 s simulated (19%), 0:30 elapsed, 2:10 left",
                     "figure8: 6.0/16 s simulated (38%), 1:00 elapsed, 1:40 left",
                     "figure8: 9.0/16 s simulated (56%), 1:30 elapsed, 1:10 left",
                     "figure8: 12.0/16 s simulated (75%), 2:00 elapsed, 0:40 left",
                     "figure8: 15.0/16 s simulated (94%), 2:30 elapsed, 0:10 left",
                     "figure8: 16.0/16 s simulated (100%), 2:40 elapsed, 0:00 left"]
    # An hour and more reads h:mm:ss; nothing to do writes nothing.
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with Progress(2, "DAIML", "step", clock=lambda: now[0]) as bar:
        now[0] += 3725.0
        bar.update(1)
        now[0] += 3725.0
        bar.update(1)
    assert sys.stderr.getvalue().splitlines()[1:] == [
        "DAIML: 1/2 step (50%), 1:02:05 elapsed, 1:02:05 left",
        "DAIML: 2/2 step (100%), 2:04:10 elapsed, 0:00 left"]
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with Progress(0, "campaign", "run", clock=lambda: now[0]):
        pass
    assert sys.stderr.getvalue() == ""


@pytest.mark.parametrize("command", [[], ["run"], ["campaign"], ["tube"], ["summary"],
                                     ["train"], ["dataset"], ["export"], ["ccm"],
                                     ["benchmark"]])
def test_every_help_page_prints(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(command + ["--help"])
    assert exit_.value.code == 0 and "usage: drake-mlmpc" in capsys.readouterr().out


def test_global_flags_go_before_or_after_the_subcommand(capsys):
    for argv in (["--quiet", "run", "figure8", "--config", "list"],
                 ["run", "figure8", "--config", "list", "--quiet"],
                 ["run", "figure8", "--debug", "--config", "list"]):
        assert main(argv) == 0, argv
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main(["run", "figure8", "--quiet", "--verbose"])
    assert exit_.value.code == 2 and "exclude each other" in capsys.readouterr().err


def test_a_usage_error_exits_2_and_bad_input_exits_1(tmp_path, capsys):
    for argv in (["run", "nowhere"], ["run", "figure8", "--bogus"], ["campaign"],
                 ["run", "figure8", "--backend", "snopt"]):
        with pytest.raises(SystemExit) as exit_:
            main(argv)
        assert exit_.value.code == 2, argv
        assert "usage: drake-mlmpc" in capsys.readouterr().err
    assert main(["run", "figure8", "--config", "ml-magic"]) == 1
    assert capsys.readouterr().err.startswith("error: unknown configuration 'ml-magic'")


def write_results(path, rows):
    """A results table of the campaign's columns holding ``rows`` (dicts of some columns)."""
    import csv
    from drake_mlmpc.campaign import COLUMNS
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({c: row.get(c, "") for c in COLUMNS})


def results_row(config, seed, rmse, **extra):
    row = {"run_id": f"figure8|in-class|{config}|rti|wind0|seed{seed}", "scenario": "figure8",
           "truth": "in-class", "configuration": config, "backend": "rti", "wind_index": 0,
           "seed": seed, "crashed": 0, "obstacle_contacts": 0, "rmse": rmse,
           "max_error": 2 * rmse, "fallbacks": 0, "saturated_samples": 0}
    row.update(extra)
    return row


def test_summary_refuses_what_is_not_a_results_table(tmp_path, capsys):
    junk = tmp_path / "junk.csv"
    junk.write_text("a,b,c\n1,2,3\n")
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    for path, expected in ((junk, "junk.csv: not a results table of 'drake-mlmpc campaign' "
                                  "(its first line is a, b, c"),
                           (binary, "binary.csv: not a results table"),
                           (tmp_path / "none.csv", "none.csv: no such results table")):
        assert main(["summary", str(path)]) == 1
        err = capsys.readouterr().err
        assert err.startswith("error: ") and expected in err and err.count("\n") == 1, err
    table = tmp_path / "t.csv"
    write_results(table, [results_row("nominal", s, 0.1) for s in range(6)])
    assert main(["summary", str(table), "--reference", "foo"]) == 1
    assert "--reference 'foo': the table holds no such configuration; it holds ['nominal']" \
        in capsys.readouterr().err


def test_summary_flags_small_cells_an_incomplete_grid_crashes_and_contacts(tmp_path, capsys):
    rows = ([results_row("ml-mpc", s, 0.01 + 0.001 * s) for s in range(6)]
            + [results_row("nominal", s, 0.02) for s in range(3)]
            + [results_row("nominal", 3, float("nan"), crashed=1, error="ValueError: boom"),
               results_row("nominal", 4, 0.03, obstacle_contacts=1)])
    table = tmp_path / "t.csv"
    write_results(table, rows)
    assert main(["summary", str(table)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    nominal = next(line for line in lines if line.startswith("figure8") and "nominal" in line)
    assert nominal.split()[3] == "5*"  # five runs, but four pairs (one crashed): flagged
    assert "* 1 of 2 cells hold fewer than 5 runs or pairs" in out
    assert "the grid is incomplete: cells hold 5 to 6 runs" in out
    words = " ".join(out.split())  # the notes wrap within 100 columns
    assert "crashed (an exception or a non-finite state; see the table's error column): 1 runs " \
           "(nominal on figure8/in-class seed 3)" in words
    assert "obstacle contacts (the vehicle's centre entered an obstacle): 1 runs (nominal on " \
           "figure8/in-class seed 4)" in words
    worst = [line for line in lines if line.startswith("figure8") and line.endswith("      -")]
    assert len(worst) == 2  # no tube claimed: coverage "-", not "nan"
    assert "nan" not in out
    assert max(len(line) for line in lines) <= 100
    # --pivot: the pivots in place of the summary's tables, then the same notes.
    notes = lines[lines.index(next(line for line in lines if line.startswith("* "))):]
    assert main(["summary", str(table), "--pivot", "ratio", "rmse"]) == 0
    pivot = capsys.readouterr().out
    assert "RMSE mean [95% CI]" not in pivot and "max err mean" not in pivot
    ratio, rmse = pivot.split("\n\nfigure8: rmse mean [95% CI]\n")
    assert ratio.startswith("figure8: ratio mean [95% CI]\nconfiguration ")
    assert rmse.startswith("configuration ") and "ml-mpc" in rmse and "nominal" in rmse
    assert pivot.splitlines()[-len(notes):] == notes


def test_every_column_a_user_sees_is_explained():
    from drake_mlmpc.report import glossary
    from drake_mlmpc.campaign import COLUMNS
    from drake_mlmpc.cli import help_pages
    pages = help_pages()
    for name in glossary.RUN_TABLE:
        assert name in pages["run"], name
    for name in list(glossary.SUMMARY_ACCURACY) + list(glossary.SUMMARY_FAULTS):
        assert name in pages["summary"] and name in pages["campaign"], name
    for name in glossary.TUBE_TABLE:
        assert name in pages["tube"], name
    for name in glossary.DATASET_TABLE:
        assert name in pages["dataset"], name
    explained = {c.strip() for key in glossary.CAMPAIGN_COLUMNS for c in key.split(",")}
    for column in COLUMNS:
        base = column.replace("heuristic_", "<tube>_").replace("calibrated_", "<tube>_")
        base = base.replace("wind_direction_x", "wind_direction_x/y/z")
        assert column in explained or base in explained or column.startswith(
            "wind_direction_"), column
    for page in pages.values():
        assert "exit codes: 0 done; 1 bad input" in " ".join(page.split())
