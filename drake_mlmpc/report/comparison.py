"""The paper's comparison: every scenario of an experiment flown by every requested
configuration with the same learned model and metric, with its replay and plots
(``drake-mlmpc run``, ``make demo``).
"""

from __future__ import annotations

from typing import List, Optional, Sequence

from ..diagrams import Viewer
from ..flight.artefacts import load_artefacts
from ..flight.configurations import colour_of
from ..flight.configurations import get as get_configuration
from ..flight.configurations import names as configuration_names
from ..flight.runner import Run, fly
from ..planner.backends import with_backend
from ..scenario.experiments import experiment_scenarios
from ..scenario.scenario import Scenario


def run_experiment(name: str, configurations: Optional[Sequence[str]] = None,
                   backend: str = "ipopt", html: Optional[str] = None,
                   plots: Optional[str] = None, progress: bool = True,
                   duration: Optional[float] = None,
                   scenarios: Optional[Sequence[Scenario]] = None, basis=None, metric=None,
                   disturbance=None) -> List[Run]:
    """Flies every scenario of ``name`` with every configuration (default: all registered),
    with the same learned model and metric throughout, as in the paper (``basis``,
    ``metric``; None: the shipped ones). ``html``: write the replay of the first scenario
    there (:func:`~drake_mlmpc.report.replay.write_replay`: every configuration's vehicle in its
    colour, with a legend and the time); ``plots``: a folder for the PNGs
    (:func:`~drake_mlmpc.report.plots.write_plots`). ``scenarios``: fly these (e.g. from a
    scenario file) instead of the experiment's, with ``backend`` applied;
    ``disturbance``: as in :func:`~drake_mlmpc.flight.runner.build`."""
    configurations = configuration_names() if configurations is None else tuple(configurations)
    for c in configurations:
        get_configuration(c)  # an unknown name fails before any flight
    basis, metric = load_artefacts(basis=basis, metric=metric)
    if scenarios is None:
        scenarios = experiment_scenarios(name, backend, duration)
    else:
        scenarios = [with_backend(s, backend, duration) for s in scenarios]
    meshcat = None
    if html is not None:
        from pydrake.geometry import Meshcat
        meshcat = Meshcat()
    runs = []
    for si, scenario in enumerate(scenarios):
        record = meshcat is not None and si == 0
        for config in configurations:
            # Every configuration of the first scenario goes into the one replay, each vehicle
            # under its own path (visualizer/<configuration>) in its registry colour.
            viewer = Viewer(meshcat, config, colour_of(config)) if record else None
            runs.append(fly(config, scenario, basis, metric, viewer, disturbance, progress))
            if viewer is not None:
                meshcat.Delete(f"/drake/mlmpc/{config}/plan")  # the last plan's static line
        if record:
            from .replay import write_replay
            write_replay(meshcat, html, scenario,
                         [(c, colour_of(c)) for c in configurations])
    if plots is not None:
        from .plots import write_plots
        write_plots(runs, plots, name)
    return runs
