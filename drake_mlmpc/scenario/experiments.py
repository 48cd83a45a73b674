"""The paper's experiments as data: named lists of presets, and the scenarios a
``drake-mlmpc run`` flies (an experiment's, or a scenario file's, with a back end and a
truth applied). Flying them with every configuration, with plots and a replay, is
:func:`~drake_mlmpc.report.comparison.run_experiment`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Dict, List, Optional, Tuple

from ..planner.backends import with_backend
from .scenario import Scenario, preset

#: The experiments: name -> the presets (:data:`~drake_mlmpc.scenario.scenario.PRESETS`) it flies.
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


def choose_scenarios(name: str, scenario_file: Optional[str] = None,
                     backend: Optional[str] = None,
                     truth: Optional[str] = None,
                     vehicle: Optional[str] = None) -> Tuple[Optional[List[Scenario]], str]:
    """(scenarios, back end) of a ``drake-mlmpc run``: the scenario file's scenarios (None:
    the experiment's own), each with the truth ``truth`` (a name of
    :mod:`drake_mlmpc.scenario.truths` or a factory's import path; None: its own) and the
    vehicle model ``vehicle`` (a kind of :data:`~drake_mlmpc.model.params.VEHICLE_KINDS`;
    None: its own), and the back end ``backend`` (None: the file's, else "ipopt"). A file
    whose scenarios use several back ends needs ``backend``."""
    from . import truths
    if truth is not None:
        truths.check(truth, "--truth")
    scenarios = None
    if scenario_file is not None:
        from .files import load_scenarios
        scenarios = load_scenarios(scenario_file)
        own = sorted({s.mpc.backend for s in scenarios})
        if backend is None and len(own) > 1:
            raise ValueError(f"{scenario_file}: its scenarios use the back ends {own}; choose "
                             f"one with --backend")
    backend = backend or (scenarios[0].mpc.backend if scenarios else "ipopt")
    if truth is not None:
        scenarios = [replace(s, truth=replace(s.truth, kind=truth))
                     for s in (scenarios or experiment_scenarios(name, backend))]
    if vehicle is not None:  # VehicleModel refuses a kind it does not know
        scenarios = [replace(s, vehicle=replace(s.vehicle, kind=vehicle))
                     for s in (scenarios or experiment_scenarios(name, backend))]
    return scenarios, backend


