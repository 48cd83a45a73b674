"""The one runner: build a configuration of the registry for a scenario, fly it, score it.

:func:`fly` builds a configuration (:mod:`drake_mlmpc.flight.configurations`) for a scenario,
simulates it (:func:`~drake_mlmpc.flight.simulation.simulate`) and scores it
(:func:`~drake_mlmpc.flight.metrics.run_metrics`); :func:`build` gives the diagram itself. The
paper's comparison (:func:`~drake_mlmpc.report.comparison.run_experiment`), campaigns, tubes
and benchmarks all fly through it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Mapping, Optional

from .configurations import get as get_configuration
from .metrics import run_metrics
from ..scenario.scenario import Scenario
from .simulation import RunResult, simulate


@dataclass(frozen=True)
class Run:
    """One flight: the configuration's name, the scenario, what the simulation produced
    and the numbers :func:`~drake_mlmpc.flight.metrics.run_metrics` scored it with."""

    configuration: str
    scenario: Scenario
    result: RunResult
    metrics: Dict[str, float]


def build(configuration: str, scenario: Scenario, meshcat=None, basis=None, metric=None,
          disturbance=None, params: Optional[Mapping] = None):
    """The diagram of the registered ``configuration`` (e.g. "nominal", "ml-cbac",
    "ml-mpc", or an import path ``module:function``) for ``scenario``; ``meshcat``: a
    Meshcat, or a :class:`~drake_mlmpc.diagrams.Viewer` (the label and colour to draw it
    with); ``disturbance``: a callable scenario -> LeafSystem in place of the scenario's
    truth; ``params``: changes to the configuration's own parameters (field: value)."""
    return get_configuration(configuration).build(scenario, meshcat=meshcat, basis=basis,
                                                  metric=metric, disturbance=disturbance,
                                                  params=params)


def fly(configuration: str, scenario: Scenario, basis=None, metric=None, meshcat=None,
        disturbance=None, progress: bool = False, params: Optional[Mapping] = None) -> Run:
    """Builds ``configuration`` for ``scenario`` (its parameters changed by ``params``),
    simulates it (recording into ``meshcat`` if given) and scores it
    (:func:`~drake_mlmpc.flight.metrics.run_metrics`, with the planner's tube)."""
    built = build(configuration, scenario, meshcat, basis, metric, disturbance, params)
    result = simulate(built, meshcat=meshcat, progress=progress,
                      label=f"{configuration} {scenario.name}")
    metrics = run_metrics(result, scenario, built.tube, getattr(built, "tubes", None))
    if getattr(built, "tube_note", ""):
        metrics["tube_note"] = built.tube_note
    return Run(configuration, scenario, result, metrics)
