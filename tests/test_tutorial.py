"""docs/tutorial.md runs as written: every code block, in order, in an empty folder.

A block whose first line is ``# file: NAME`` is written to that file; a ``python`` block is
executed (one namespace for the page, as a reader's session would be); a ``sh`` block's
commands are run with this interpreter's ``drake-mlmpc``.
"""

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```(\w+)\n(.*?)```", re.S)


def blocks():
    return BLOCK.findall((ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8"))


def test_the_tutorial_has_the_steps_it_promises():
    kinds = [kind for kind, _ in blocks()]
    assert kinds.count("python") >= 3 and kinds.count("sh") >= 2 and "yaml" in kinds


@pytest.mark.slow
def test_every_code_block_of_the_tutorial_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))  # "from my_wind import gust", as from its folder
    namespace = {"__name__": "tutorial"}
    for kind, text in blocks():
        first = text.splitlines()[0]
        if first.startswith("# file: "):
            (tmp_path / first[len("# file: "):].strip()).write_text(text, encoding="utf-8")
            continue
        if kind == "python":
            exec(compile(text, "docs/tutorial.md", "exec"), namespace)
        elif kind == "sh":
            for line in text.strip().splitlines():
                argv = shlex.split(line)
                assert argv[0] == "drake-mlmpc", line
                # The command as installed: its own sys.path, not this test's.
                env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
                done = subprocess.run([sys.executable, "-c",
                                       "import sys; from drake_mlmpc.cli import main; "
                                       "sys.exit(main())", "--quiet"] + argv[1:],
                                      capture_output=True, text=True, env=env)
                assert done.returncode == 0, (line, done.stdout, done.stderr)
                print(done.stdout)
    out = capsys.readouterr().out
    # Step 2: the table of both configurations, and the plots with the disturbance named.
    assert "nominal       figure8_wind0" in out and "ml-mpc        figure8_wind0" in out
    for kind in ("path", "error", "force"):
        assert (tmp_path / "out/tutorial" / f"figure8_wind0_{kind}.png").stat().st_size > 10_000
    # Step 3: the time series read back, with units, and the reader's own plot.
    assert "('x', 'y', 'z') ('m', 'm', 'm')" in out
    assert (tmp_path / "out/tutorial/gust_force.png").stat().st_size > 10_000
    series = namespace["series"]
    for run in namespace["runs"]:
        signals = series[f"{run.configuration}/{run.scenario.name}"]
        np.testing.assert_array_equal(signals["state"].values, run.result.states)
        np.testing.assert_array_equal(signals["state"].times, run.result.times)
    # The gust pushed, and the full method's estimate followed it.
    true = series["nominal/figure8_wind0"]["true_force"]
    assert true.values[:, 0].max() == pytest.approx(2.0, abs=0.01)
    estimate = series["ml-mpc/figure8_wind0"]["estimate"]
    assert estimate.values[np.argmin(np.abs(estimate.times - 2.0)), 0] > 1.0
    # Step 4: the CSV export, and the saved scenario flown again to the same RMSE.
    header = (tmp_path / "out/tutorial/gust.csv").read_text().splitlines()[0]
    assert header.startswith("configuration,scenario,time [s],state.x [m]")
    assert "true_force.fx [N]" in header
    again = json.loads((tmp_path / "out/tutorial/again.json").read_text())["runs"][0]
    table = [line for line in out.splitlines() if line.startswith("ml-mpc        figure8_wind12")
             and len(line.split()) == 10]
    assert len(table) == 2 and table[0].split()[2] == table[1].split()[2]  # the same RMSE
    assert f"{again['rmse']:.4f}" == table[0].split()[2]
    # The campaign: its table, and its two-run cells flagged.
    assert (tmp_path / "out/tutorial/gust-campaign.csv").exists()
    assert "* 2 of 2 cells hold fewer than 5 runs" in out
