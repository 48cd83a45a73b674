"""The command's parser imports nothing heavy, so that every --help answers at once; the
names its help writes out stay those of the registries, which are checked when a
subcommand runs."""

import subprocess
import sys

import pytest

from drake_mlmpc.cli import COMMANDS, SIMULATED_LOG_LAG, SIMULATED_LOG_NOISE, help_pages, main

#: What building the parser must not import (each costs a second or more).
HEAVY = ("pydrake", "torch", "cvxpy", "scipy.stats", "matplotlib", "dask")

HELP_CALLS = """
import contextlib, io, sys
from drake_mlmpc.cli import COMMANDS, build_parser, help_pages, main
build_parser()
help_pages()
calls = ([[]] + [[c.name] for c in COMMANDS]
         + [["run", "figure8"], ["figure8"], ["run", "nowhere"], ["dataset", "ulog"]])
for argv in calls:
    with contextlib.redirect_stdout(io.StringIO()) as out:
        try:
            main(argv + ["--help"])
        except SystemExit as exit_:
            assert exit_.code == 0 and "usage: drake-mlmpc" in out.getvalue(), argv
        else:
            raise AssertionError(f"{argv} --help did not exit")
print(" ".join(m for m in %r if m in sys.modules))
""" % (HEAVY,)


def test_building_the_parser_and_every_help_page_import_nothing_heavy():
    done = subprocess.run([sys.executable, "-c", HELP_CALLS], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "", f"--help imported {done.stdout.strip()}"


def test_the_command_itself_answers_help_without_drake_or_torch():
    """``python -m drake_mlmpc.cli ... --help`` as run: -X importtime names every module
    it imported."""
    for argv in (["--help"], ["run", "figure8", "--help"], ["dataset", "--help"]):
        done = subprocess.run([sys.executable, "-X", "importtime", "-m", "drake_mlmpc.cli"]
                              + argv, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0 and "usage: drake-mlmpc" in done.stdout, done.stderr
        imported = {line.split("|")[-1].strip() for line in done.stderr.splitlines()
                    if line.startswith("import time:")}
        assert "drake_mlmpc.report.glossary" in imported, done.stderr[-2000:]
        assert not {m for m in imported if m.split(".")[0] in ("pydrake", "torch", "cvxpy",
                                                               "matplotlib", "dask")}
        assert "scipy.stats" not in imported, argv


def test_the_help_names_every_registered_name_it_writes_out():
    from drake_mlmpc.flight.datagen import ESTIMATOR_LAG, LOG_NOISE
    from drake_mlmpc.flightlogs import formats
    from drake_mlmpc.planner.backends import names as backend_names
    from drake_mlmpc.scenario.experiments import EXPERIMENTS
    pages = {name: " ".join(page.split()) for name, page in help_pages().items()}
    for name in EXPERIMENTS:
        assert name in pages["run"].split("experiment the experiment:")[1][:80], name
    for name in backend_names():
        assert name in pages["run"].split("--backend NAME planner back end:")[1][:40], name
    assert "'--config list' prints them" in pages["run"]
    assert SIMULATED_LOG_NOISE == tuple(sorted(LOG_NOISE))
    assert SIMULATED_LOG_LAG == ESTIMATOR_LAG
    assert f"(default {ESTIMATOR_LAG:g} s)" in pages["dataset"]
    unwrapped = "".join(pages["dataset"].split())  # argparse wraps at hyphens too
    for kind in formats.names():
        assert "".join(f"{kind}: {formats.get(kind).description}".split()) in unwrapped, kind
    assert "{" + ",".join(list(formats.names()) + ["simulate"]) + "}" in pages["dataset"]


@pytest.mark.parametrize("argv, argument, value", [
    (["run", "nowhere"], "experiment", "nowhere"),
    (["figure8", "--backend", "snopt"], "--backend", "snopt"),
    (["run", "landing", "--config", "list", "--backend", "snopt"], "--backend", "snopt"),
])
def test_a_name_no_registry_holds_is_a_usage_error_naming_the_choices(argv, argument, value,
                                                                       capsys):
    from drake_mlmpc.planner.backends import names as backend_names
    from drake_mlmpc.scenario.experiments import EXPERIMENTS
    choices = list(EXPERIMENTS) if argument == "experiment" else list(backend_names())
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.startswith("usage: drake-mlmpc run"), err
    assert err.splitlines()[-1] == (f"drake-mlmpc run: error: argument {argument}: invalid "
                                    f"choice: {value!r} (choose from "
                                    f"{', '.join(map(repr, choices))})")


def test_every_subcommand_has_its_help_page():
    assert list(help_pages()) == [""] + [c.name for c in COMMANDS]


def test_dataset_simulate_flies_with_the_simulators_lag_unless_told(tmp_path, monkeypatch,
                                                                     capsys):
    import drake_mlmpc.flight.datagen as datagen
    flown = []
    monkeypatch.setattr(datagen, "write_flight_logs",
                        lambda folder, config, params, noise, lag: flown.append((noise, lag))
                        or [])
    for extra in ([], ["--lag", "0.05", "--noise", "none"]):
        assert main(["dataset", "simulate", "--output", str(tmp_path / "logs")] + extra) == 0
    capsys.readouterr()
    assert flown == [("dataset", datagen.ESTIMATOR_LAG), ("none", 0.05)]
