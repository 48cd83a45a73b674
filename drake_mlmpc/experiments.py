"""The paper's experiments: named lists of scenarios, flown by every requested configuration.

``drake-mlmpc run figure8|landing|obstacles`` is :func:`run_experiment`: each scenario of
the experiment (or of a scenario file) with the planner back end applied, flown by each
configuration with the same learned model and metric, as in the paper; the results as
:class:`~drake_mlmpc.runner.Run` s, and optionally PNG plots and one Meshcat replay.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Dict, List, Optional, Sequence, Tuple

from .artefacts import load_artefacts
from .backends import check as check_backend
from .backends import replan_period
from .configurations import colour_of
from .configurations import get as get_configuration
from .configurations import names as configuration_names
from .diagrams import Viewer
from .runner import Run, fly
from .scenarios import Scenario, preset

#: The experiments: name -> the presets (:data:`~drake_mlmpc.scenarios.PRESETS`) it flies.
EXPERIMENTS: Dict[str, Tuple[str, ...]] = {
    "figure8": ("figure8",),                                # Fig. 3: the 16 s figure-8, 12 m/s
    "landing": ("landing_ground", "landing_platform"),      # Fig. 4: the soft landings
    "obstacles": ("obstacles",),                            # the transit past two obstacles
    "binding": ("pillar", "passage"),                       # where the tube binds: a pillar, a passage
}


def experiment_scenarios(name: str, backend: str = "ipopt",
                         duration: Optional[float] = None) -> List[Scenario]:
    """The scenarios of experiment ``name``, with the planner back end set."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; choose from {list(EXPERIMENTS)}")
    return [with_backend(preset(p), backend, duration) for p in EXPERIMENTS[name]]


def with_backend(scenario: Scenario, backend: str, duration: Optional[float] = None) -> Scenario:
    """``scenario`` with the planner back end set, re-planning at the back end's period
    (:func:`~drake_mlmpc.backends.replan_period`: RTI at 50 Hz) and, if given, the flight
    time [s]."""
    check_backend(backend)
    mpc = replace(scenario.mpc, backend=backend,
                  period=replan_period(backend, scenario.mpc.period))
    return replace(scenario, mpc=mpc, duration=duration or scenario.duration)


def choose_scenarios(name: str, scenario_file: Optional[str] = None,
                     backend: Optional[str] = None,
                     truth: Optional[str] = None) -> Tuple[Optional[List[Scenario]], str]:
    """(scenarios, back end) of a ``drake-mlmpc run``: the scenario file's scenarios (None:
    the experiment's own), each with the truth ``truth`` (a name of
    :mod:`drake_mlmpc.truths` or a factory's import path; None: its own), and the back end
    ``backend`` (None: the file's, else "ipopt"). A file whose scenarios use several back
    ends needs ``backend``."""
    from . import truths
    if truth is not None:
        truths.check(truth, "--truth")
    scenarios = None
    if scenario_file is not None:
        from .scenario_files import load_scenarios
        scenarios = load_scenarios(scenario_file)
        own = sorted({s.mpc.backend for s in scenarios})
        if backend is None and len(own) > 1:
            raise ValueError(f"{scenario_file}: its scenarios use the back ends {own}; choose "
                             f"one with --backend")
    backend = backend or (scenarios[0].mpc.backend if scenarios else "ipopt")
    if truth is not None:
        scenarios = [replace(s, truth=replace(s.truth, kind=truth))
                     for s in (scenarios or experiment_scenarios(name, backend))]
    return scenarios, backend


def run_experiment(name: str, configurations: Optional[Sequence[str]] = None,
                   backend: str = "ipopt", html: Optional[str] = None,
                   plots: Optional[str] = None, progress: bool = True,
                   duration: Optional[float] = None,
                   scenarios: Optional[Sequence[Scenario]] = None, basis=None, metric=None,
                   disturbance=None) -> List[Run]:
    """Flies every scenario of ``name`` with every configuration (default: all registered),
    with the same learned model and metric throughout, as in the paper (``basis``,
    ``metric``; None: the shipped ones). ``html``: write the replay of the first scenario
    there (:func:`~drake_mlmpc.replay.write_replay`: every configuration's vehicle in its
    colour, with a legend and the time); ``plots``: a folder for the PNGs
    (:func:`~drake_mlmpc.plots.write_plots`). ``scenarios``: fly these (e.g. from a
    scenario file) instead of the experiment's, with ``backend`` applied;
    ``disturbance``: as in :func:`~drake_mlmpc.runner.build`."""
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
