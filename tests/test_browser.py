"""The saved Meshcat replay renders in a real browser (headless Chromium).

Skipped, with the reason, where Chromium is not installed; .ci/run installs it.
"""

import os
import shutil
import subprocess

import numpy as np
import pytest

from drake_mlmpc.report.comparison import run_experiment

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_meshcat_replay_renders_in_headless_chromium(tmp_path):
    html = tmp_path / "replay.html"
    run_experiment("figure8", ("nominal",), html=str(html), duration=0.5, progress=False)
    shot = tmp_path / "shot.png"
    cmd = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
           "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-quic",
           "--no-first-run", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--window-size=800,600",
           "--timeout=15000", f"--screenshot={shot}", f"file://{html}"]
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    assert shot.exists() and os.path.getsize(shot) > 0, "Chromium wrote no screenshot"
    import matplotlib.image as mpimg
    img = mpimg.imread(str(shot))[:, :, :3]
    # A rendered scene: many distinct colours (sky gradient, ground, vehicle, lines), not a
    # blank page or an error page.
    colours = np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 200, f"only {len(colours)} colours: the scene did not render"
    assert img.std() > 0.05
    # The vehicle is in view (the oblique opening camera): its red front and blue rear
    # rotors, colours nothing else in a calm figure-8's scene has.
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    red = np.count_nonzero((r > 0.75) & (g < 0.55) & (b < 0.55))
    blue = np.count_nonzero((b > 0.75) & (r < 0.55) & (g < 0.75) & (b - r > 0.3))
    assert red > 100 and blue > 100, f"rotor pixels: {red} red, {blue} blue"


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_the_replay_shows_its_legend_and_its_clock_runs(tmp_path):
    """The page after 5 s of (virtual) time: the legend names each configuration, and the
    clock reads the animation's time, which has moved on from 0."""
    import re
    html = tmp_path / "replay.html"
    run_experiment("figure8", ("nominal", "ml-mpc"), "rti", html=str(html), duration=3.0,
                   progress=False)
    cmd = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
           "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-quic",
           "--no-first-run", "--disable-component-update", "--disable-sync",
           f"--user-data-dir={tmp_path / 'profile'}", "--window-size=800,600",
           "--virtual-time-budget=5000", "--dump-dom", f"file://{html}"]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    legend = dom[dom.index('id="mlmpc-legend"'):]
    assert "nominal</div>" in legend and "ml-mpc</div>" in legend
    clock = re.search(r'id="mlmpc-clock"[^>]*>t = ([0-9.]+) s<', legend)
    assert clock is not None and 0.0 < float(clock.group(1)) <= 3.0, legend[:600]
