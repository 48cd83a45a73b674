"""The names that moved, kept importable from their old places with a DeprecationWarning.

0.10 put the package's flat modules into wings (docs/architecture.md); earlier releases
had moved a few names between modules too. Every such name still imports from where a
script written against 0.4 or later found it: the old module is an alias whose
attributes warn (``DeprecationWarning``, naming the new place) and hand over the new
object. The aliases stay for at least one minor version after the move (0.10's go in
0.12 at the earliest); the CHANGELOG's "Moved" list is this module's tables.

- :data:`MODULES`: a module moved whole (every name of the old module is the new one's).
- :data:`NAMES`: a name whose new place is not its old module's new home.
- :data:`REPLACED`: a name replaced by a different object, with an adapter that keeps the
  old call working.
- :data:`REMOVED`: names removed without a replacement; their error says what to use.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings
from typing import Callable, Dict, Tuple

PACKAGE = "drake_mlmpc"

#: old module -> its new module (0.10 unless said), both without the package's name.
MODULES: Dict[str, str] = {
    "registry": "core.registry", "outputs": "core.files", "npzfile": "core.files",
    "progress": "core.progress",
    "params": "model.params", "dynamics": "model.dynamics", "adaptation": "model.adaptation",
    "disturbances": "model.forces", "references": "model.trajectories",
    "turbulence": "model.turbulence", "obstacles": "model.obstacles",
    "planning": "planner.problem", "sqp": "planner.sqp", "backends": "planner.backends",
    "scenarios": "scenario.scenario", "scenario_files": "scenario.files",
    "config": "scenario.files",  # 0.4's name of the scenario files (0.5: scenario_files)
    "truths": "scenario.truths", "experiments": "scenario.experiments",
    "ccm.tube": "tube.heuristic", "conformal": "tube.calibrated",
    "artefacts": "flight.artefacts", "configurations": "flight.configurations",
    "simulation": "flight.simulation", "metrics": "flight.metrics", "runner": "flight.runner",
    "datagen": "flight.datagen",
    "reports": "report.tables", "timeseries": "report.timeseries", "plots": "report.plots",
    "replay": "report.replay", "glossary": "report.glossary", "benchmarking": "report.timing",
    "tubes": "campaign.tube",
}

_INTERVALS = ("conformal_rank", "conformal_quantile", "binomial_interval",
              "beta_binomial_interval", "proportion_ci")
_SCORES = ("WARMUP", "SCORES", "plan_errors", "ScoredErrors", "scored_errors", "FlownErrors",
           "flown_path_errors", "run_plan_errors", "format_errors", "parse_errors",
           "run_scores", "force_std")
_SCOPE = ("scenario_scope", "out_of_scope", "shipped_tube", "planner_tubes")

#: old dotted name -> new dotted name (without the package's name).
NAMES: Dict[str, str] = {
    **{f"conformal.{n}": f"tube.intervals.{n}" for n in _INTERVALS},
    **{f"conformal.{n}": f"tube.scores.{n}" for n in _SCORES},
    **{f"configurations.{n}": f"tube.scope.{n}" for n in _SCOPE},
    "ccm.bounds.force_std": "tube.scores.force_std",
    "ccm.tube.force_std": "tube.scores.force_std",
    "metrics.plan_error_metrics": "tube.calibrated.plan_error_metrics",
    "experiments.run_experiment": "report.comparison.run_experiment",
    "experiments.with_backend": "planner.backends.with_backend",
    # moved in 0.5 (from the runner and the 0.4 modules)
    "runner.with_backend": "planner.backends.with_backend",
    "runner.experiment_scenarios": "scenario.experiments.experiment_scenarios",
    "runner.EXPERIMENTS": "scenario.experiments.EXPERIMENTS",
    "runner.run_metrics": "flight.metrics.run_metrics",
    "runner.plan_error_metrics": "tube.calibrated.plan_error_metrics",
    "runner.run_experiment": "report.comparison.run_experiment",
    "runner.load_artefacts": "flight.artefacts.load_artefacts",
    "runner.JSON_SCHEMA": "report.tables.JSON_SCHEMA",
    "runner.RUN_KEYS": "report.tables.RUN_KEYS",
    "runner.format_table": "report.tables.format_table",
    "runner.results_json": "report.tables.results_json",
    "runner.write_json": "report.tables.write_json",
    "runner.write_plots": "report.plots.write_plots",
    "config.PRESETS": "scenario.scenario.PRESETS",
    "planning.Obstacle": "model.obstacles.Obstacle",
    "campaign.NOISE_KEYS": "campaign.spec.NOISE_KEYS",
    "cli.flight_line": "campaign.tube.flight_line",
}


def _landing(landing_on):
    def landing(wind_speed: float = 0.0, duration: float = 8.0, **kwargs):
        """0.4's landing: the descent onto the moving platform."""
        return landing_on("platform", wind_speed, duration, **kwargs)
    return landing


def _body_clearance(_clearance):
    def body_clearance(obstacle, positions, body_radius: float):
        """0.7's body clearance: the obstacle's own method."""
        return obstacle.clearance(positions, body_radius)
    return body_clearance


def _same(obj):
    return obj


#: old dotted name -> (the dotted name that replaced it, what the old name gives made from
#: the new object). The tables name places as text and resolve them when an old name is
#: used, so that this module imports no wing.
REPLACED: Dict[str, Tuple[str, Callable[[object], object]]] = {
    "campaign.BACKENDS": ("planner.backends.names", lambda names: tuple(names())),
    "params.TRUTH_KINDS": ("scenario.truths.names", lambda names: tuple(names())),
    "flightlogs.KINDS": ("flightlogs.formats.names", lambda names: tuple(names())),
    "diagrams.wind_ground_effect": ("scenario.truths.make_source", _same),
    "diagrams.wiring.wind_ground_effect": ("scenario.truths.make_source", _same),
    "runner.colour": ("flight.configurations.colour_of", _same),
    "scenarios.landing": ("scenario.scenario.landing_on", _landing),
    "metrics.body_clearance": ("model.obstacles.Obstacle.clearance", _body_clearance),
}

#: old dotted name -> why it is gone and what to use.
REMOVED: Dict[str, str] = {
    "ccm.tube.TubeCheck": "removed in 0.5: score a run with tube.calibrated.plan_error_metrics",
    "ccm.tube.tube_along_flight": "removed in 0.5: tube.heuristic.planning_tube gives the "
                                  "tube; tube.calibrated.plan_error_metrics scores a run",
    "conformal.SHIPPED_HORIZON_TUBE": "removed in 0.5: tube.calibrated.SHIPPED_TUBES holds "
                                      "the shipped tubes",
}


def _full(name: str) -> str:
    return f"{PACKAGE}.{name}"


def _resolve(dotted: str):
    """The object at ``dotted`` (a module's attribute, or an attribute of one)."""
    module, _, attr = dotted.rpartition(".")
    try:
        owner = importlib.import_module(module)
    except ImportError:  # a class's attribute: the class's module first
        owner = _resolve(module)
    return getattr(owner, attr)


def lookup(old_module: str, name: str):
    """(what the warning says of the new place, the object) of ``name`` in ``old_module``
    (both without the package's name), or None when no table holds it."""
    key = f"{old_module}.{name}"
    if key in NAMES:
        return f"moved to {_full(NAMES[key])}", _resolve(_full(NAMES[key]))
    if key in REPLACED:
        place, make = REPLACED[key]
        return f"was replaced by {_full(place)}", make(_resolve(_full(place)))
    if key in REMOVED:
        raise AttributeError(f"{_full(key)} was {REMOVED[key]}")
    if old_module in MODULES:
        new = importlib.import_module(_full(MODULES[old_module]))
        if hasattr(new, name):
            return f"moved to {new.__name__}.{name}", getattr(new, name)
    return None


def _warn(old: str, where: str) -> None:
    warnings.warn(f"{old} {where}; the old name will be removed in a later release",
                  DeprecationWarning, stacklevel=3)


class _Alias(types.ModuleType):
    """An old module: each attribute warns and gives the new place's object."""

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        old = self.__name__[len(PACKAGE) + 1:]
        found = lookup(old, name)
        if found is None:
            raise AttributeError(f"module {self.__name__!r} (moved to "
                                 f"{_full(MODULES[old])}) has no attribute {name!r}")
        _warn(f"{self.__name__}.{name}", found[0])
        return found[1]

    def __dir__(self):
        return sorted(set(dir(importlib.import_module(_full(MODULES[self.__name__[
            len(PACKAGE) + 1:]])))))


class _Loader(importlib.abc.Loader):
    def create_module(self, spec):
        return _Alias(spec.name, f"moved to {_full(MODULES[spec.name[len(PACKAGE) + 1:]])}")

    def exec_module(self, module):
        module.__path__ = []  # a package, so that an old sub-module (ccm.tube) resolves


class _Finder(importlib.abc.MetaPathFinder):
    """Finds an old module that no file holds any more; the real modules come first."""

    def find_spec(self, fullname, path=None, target=None):
        if not fullname.startswith(PACKAGE + ".") or fullname[len(PACKAGE) + 1:] not in MODULES:
            return None
        return importlib.util.spec_from_loader(fullname, _Loader(), is_package=True)


def install() -> None:
    """Makes the old modules importable (once; the package's ``__init__`` calls it)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())


def module_getattr(module: str) -> Callable[[str], object]:
    """A module-level ``__getattr__`` for a module that still exists but lost names:
    ``__getattr__ = module_getattr(__name__)``."""
    old = module[len(PACKAGE) + 1:]

    def __getattr__(name: str):
        found = lookup(old, name)
        if found is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        _warn(f"{module}.{name}", found[0])
        return found[1]
    return __getattr__
