"""Meshcat: the recording is written as a standalone HTML file, and the plot as a PNG."""

import base64
import os
import re

import numpy as np

from drake_mlmpc.flight.configurations import names
from drake_mlmpc.diagrams import build_nominal_mpc
from drake_mlmpc.report.comparison import run_experiment
from drake_mlmpc.scenario.scenario import figure8, landing_on


def embedded_commands(html: str) -> bytes:
    """The msgpack scene commands that StaticHtml embeds as base64 data URLs."""
    payloads = re.findall(r"base64,([A-Za-z0-9+/=]+)", html)
    return b"".join(base64.b64decode(p) for p in payloads)


def test_a_run_writes_its_html_recording_and_plots(tmp_path):
    html_path = tmp_path / "figure8.html"
    runs = run_experiment("figure8", scenarios=[figure8(0.0, duration=0.6)],
                          html=str(html_path), plots=str(tmp_path / "plots"), progress=False)
    assert [r.configuration for r in runs] == list(names())
    html = html_path.read_text()
    assert len(html) > 100_000
    assert "<html" in html.lower()
    # The recording (of the last configuration) holds the vehicle, the reference line, the
    # plan's knots and an animation.
    commands = embedded_commands(html)
    for name in (b"quadrotor", b"rotor0", b"reference", b"plan_knots", b"set_animation"):
        assert name in commands, name
    # Every configuration's vehicle is in the one replay, each under its own path, with its
    # reference, and its plan where it has a planner (indi and l1 fly the reference itself).
    planned = {r.configuration for r in runs if r.metrics["solves"] > 0}
    assert planned == set(names()) - {"indi", "l1"}
    for config in names():
        assert f"visualizer/{config}".encode() in commands, config
        assert f"mlmpc/{config}/reference".encode() in commands, config
        if config in planned:
            assert f"mlmpc/{config}/plan_knots".encode() in commands, config
    # The legend on the page: each configuration in its registry colour, and the clock.
    from drake_mlmpc.flight.configurations import colour_of
    from drake_mlmpc.report.replay import CLOCK_ID, LEGEND_ID
    legend = html[html.index(f'id="{LEGEND_ID}"'):]
    assert f'id="{CLOCK_ID}"' in legend and "viewer.animator" in legend
    for config in names():
        assert f"background:{colour_of(config)}\"></span>{config}</div>" in legend, config
    scenario = runs[0].scenario.name
    for kind in ("path", "error", "force"):  # one of each per scenario, all configurations
        with open(tmp_path / "plots" / f"{scenario}_{kind}.png", "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        assert os.path.getsize(tmp_path / "plots" / f"{scenario}_{kind}.png") > 10_000
    assert all(r.result.rmse < 0.05 for r in runs)


def test_diagram_has_named_systems():
    built = build_nominal_mpc(figure8(0.0, duration=1.0))
    for name in ("plant", "disturbance", "reference", "planner", "tracking", "attitude",
                 "state_logger", "force_logger"):
        assert built.system(name).get_name() == name


def test_landing_scenario_builds_with_a_moving_platform():
    from pydrake.geometry import Meshcat
    built = build_nominal_mpc(landing_on("platform", duration=1.0), meshcat=Meshcat())
    ref = built.system("reference")
    ctx = ref.CreateDefaultContext()
    ctx.SetTime(2.0)
    surface = ref.GetOutputPort("surface_state").Eval(ctx)
    np.testing.assert_allclose(surface[0], 0.6)  # moved 0.3 m/s x 2 s


def test_the_planner_draws_the_tube_it_flies(basis):
    """MlMpc's tube_margins: the margins that inflate the obstacles, from the present a_hat
    and P (what PlanVisualizer scales its spheres to); zero without obstacles."""
    from drake_mlmpc.flight.runner import build
    from drake_mlmpc.scenario.scenario import obstacle_course
    for scenario, inflated in ((obstacle_course(12.0, duration=1.0), True),
                               (figure8(12.0, duration=1.0), False)):
        built = build("ml-mpc", scenario, basis=basis)
        planner = built.system("planner")
        context = planner.CreateDefaultContext()
        h = basis.h
        planner.GetInputPort("adaptation").FixValue(context, basis.a_init)
        planner.GetInputPort("covariance").FixValue(context, basis.p_init.ravel())
        margins = planner.GetOutputPort("tube_margins").Eval(context)
        assert margins.shape == (scenario.mpc.horizon,)
        if inflated:
            expected = built.tube(scenario.mpc.time_step * np.arange(1, scenario.mpc.horizon + 1),
                                  basis.a_init, basis.p_init.reshape(h, h))
            np.testing.assert_allclose(margins, np.maximum(expected, 0.0))
            assert np.all(margins > 0)
        else:
            assert not np.any(margins)


def test_the_error_plot_draws_every_configuration_and_the_tube_it_names(tmp_path, basis, metric):
    """The plan-error panel: on a log scale, a line per configuration with a plan (the
    nominal ones too), the dashed tube where the planner inflated obstacles by one, and the
    configurations without a logged plan named; the subtitles name the disturbance."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from drake_mlmpc.report.plots import _plot_error, disturbance_line
    from drake_mlmpc.flight.runner import fly
    from drake_mlmpc.scenario.scenario import obstacle_course
    scenario = obstacle_course(12.0, duration=1.0)
    runs = [fly(c, scenario, basis, metric) for c in ("nominal", "ml-mpc")]
    assert disturbance_line(runs) == "constant wind 12 m/s towards +y, in-class drag, ground effect"
    saved = []
    original = plt.Figure.savefig
    try:
        plt.Figure.savefig = lambda fig, *a, **k: (saved.append(fig), original(fig, *a, **k))
        _plot_error(plt, runs, str(tmp_path), "t")
    finally:
        plt.Figure.savefig = original
    lower = saved[0].axes[1]
    assert lower.get_yscale() == "log"
    labels = [line.get_label() for line in lower.get_lines()]
    assert "nominal" in labels and "ml-mpc" in labels
    assert any(label.startswith("ml-mpc: tube e_1") for label in labels)
    assert "dashed: the tube e_1" in lower.get_title()
    # A run without a logged plan is named, not silently left out.
    from dataclasses import replace
    bare = replace(runs[0], result=replace(runs[0].result, signals={}))
    saved.clear()
    try:
        plt.Figure.savefig = lambda fig, *a, **k: (saved.append(fig), original(fig, *a, **k))
        _plot_error(plt, [bare, runs[1]], str(tmp_path), "t")
    finally:
        plt.Figure.savefig = original
    texts = [t.get_text() for t in saved[0].axes[1].texts]
    assert texts == ["not shown (no plan logged): nominal"]
