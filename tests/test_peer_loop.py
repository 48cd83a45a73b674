"""The RotorPy peer of ``benchmarks/peer_loop.py`` flies what it is timed on, and the package
never imports RotorPy (the `bench` extra)."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rotorpy")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import peer_loop  # noqa: E402


def test_the_peer_loop_tracks_its_figure8():
    wall, rmse = peer_loop.rotorpy_loop(2.0, tracking=True)
    # SE3 control follows the 1 m Lissajous within 0.15 m (a vehicle that stayed put: ~1 m)
    assert wall > 0 and rmse < 0.15, rmse


def test_the_package_never_imports_rotorpy():
    code = ("import sys, drake_mlmpc.cli, drake_mlmpc.flight.runner, drake_mlmpc.campaign; "
            "print('rotorpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"
