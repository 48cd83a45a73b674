"""Campaign specs: the grid of scenarios x truths x winds x seeds x configurations, validated
before anything is flown, and each run's scenario drawn from its seed only.

The spec's format is in :mod:`drake_mlmpc.campaign`'s docstring.
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field, replace
from typing import List, Mapping, Optional

import numpy as np

from ..planner.backends import names as backend_names
from ..flight.configurations import get as get_configuration
from ..flight.configurations import names as configuration_names
from ..planner.backends import with_backend
from ..scenario.files import ScenarioFileError, read_yaml, scenario_from_dict

#: The sensor-noise keys of a spec's ``noise`` (fields of FaultParams).
NOISE_KEYS = ("position_noise", "velocity_noise", "attitude_noise", "rate_noise", "noise_period")


class CampaignSpecError(ValueError):
    """A campaign spec that cannot be run; the message names the offending key."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: plain data, so that it can be sent to any worker."""

    run_id: str
    scenario: dict
    scenario_name: str
    configuration: str
    backend: str
    wind_index: int
    wind: dict
    seed: int
    noise: dict
    model: Optional[str] = None
    metric: Optional[str] = None
    truth_name: str = "in-class"
    truth: dict = field(default_factory=dict)
    label: str = ""
    changes: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The name the results table gives the run's configuration: a variant's label, or
        the registered configuration's name."""
        return self.label or self.configuration


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise CampaignSpecError(message)


def expand_campaign(spec: Mapping) -> List[RunSpec]:
    """The runs of a campaign spec, validated (every scenario is built once here)."""
    _check(isinstance(spec, Mapping), f"campaign: expected a mapping, got {spec!r}")
    known = {"name", "configurations", "backend", "seeds", "scenarios", "winds", "noise",
             "output", "model", "metric", "truths", "reference", "tube", "vehicle", "period"}
    for key in spec:
        _check(key in known, f"campaign: unknown key {key!r}; expected one of {sorted(known)}")
    configs = spec.get("configurations", ["ml-mpc"])
    _check(isinstance(configs, (list, tuple)) and len(configs) > 0,
           f"campaign.configurations: expected a non-empty list, got {configs!r}")
    variants = [_variant(c, i) for i, c in enumerate(configs)]
    labels = [v[0] for v in variants]
    _check(len(set(labels)) == len(labels),
           f"campaign.configurations: names must differ, got {labels}")
    configs = labels
    files = {}
    for key in ("model", "metric"):
        value = spec.get(key)
        _check(value is None or (isinstance(value, str) and value != ""),
               f"campaign.{key}: expected a file path, got {value!r}")
        files[key] = value
    backend = spec.get("backend", "rti")
    _check(backend in backend_names(), f"campaign.backend: expected one of "
                                       f"{list(backend_names())}, got {backend!r}")
    seeds = spec.get("seeds", 1)
    if isinstance(seeds, Mapping):
        _check(set(seeds) == {"start", "count"} and
               all(isinstance(seeds[k], int) and not isinstance(seeds[k], bool)
                   for k in ("start", "count")) and seeds["start"] >= 0 and seeds["count"] >= 1,
               f"campaign.seeds: expected {{start: first seed >= 0, count: >= 1}}, got {seeds!r}")
        seeds = list(range(seeds["start"], seeds["start"] + seeds["count"]))
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        _check(seeds >= 1, f"campaign.seeds: expected a positive count, got {seeds!r}")
        seeds = list(range(seeds))
    _check(isinstance(seeds, (list, tuple)) and len(seeds) > 0 and
           all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds),
           f"campaign.seeds: expected a count or a list of non-negative integers, got {seeds!r}")
    scenarios = spec.get("scenarios")
    _check(isinstance(scenarios, (list, tuple)) and len(scenarios) > 0,
           f"campaign.scenarios: expected a non-empty list of scenarios, got {scenarios!r}")
    winds = _check_winds(spec.get("winds", [{}]), "campaign.winds")
    # The vehicle model of every scenario that names none: a kind, or a VehicleModel's fields.
    vehicle = spec.get("vehicle")
    _check(vehicle is None or isinstance(vehicle, (str, Mapping)),
           f"campaign.vehicle: expected a vehicle kind or a mapping of its fields, got "
           f"{vehicle!r}")
    if isinstance(vehicle, str):
        vehicle = {"kind": vehicle}
    # The re-planning period of every scenario that sets none (default: the back end's).
    period = spec.get("period")
    _check(period is None or (isinstance(period, (int, float)) and not isinstance(period, bool)
                              and period > 0),
           f"campaign.period: expected a positive re-planning period [s], got {period!r}")
    built, scenario_winds = [], []
    for i, sc in enumerate(scenarios):
        _check(isinstance(sc, Mapping), f"campaign.scenarios[{i}]: expected a mapping, got {sc!r}")
        sc = dict(sc)
        if vehicle is not None and "vehicle" not in sc:
            sc["vehicle"] = dict(vehicle)
        if period is not None and "period" not in (sc.get("mpc") or {}):
            sc["mpc"] = {**(sc.get("mpc") or {}), "period": float(period)}
        scenario_winds.append(_check_winds(sc.pop("winds"), f"campaign.scenarios[{i}].winds")
                              if "winds" in sc else winds)
        try:
            built.append((sc, scenario_from_dict(sc, f"campaign.scenarios[{i}]")))
        except ScenarioFileError as err:
            raise CampaignSpecError(str(err)) from err
    names = [b.name for _, b in built]
    _check(len(set(names)) == len(names),
           f"campaign.scenarios: scenario names must differ, got {names}; set 'name'")
    truths = spec.get("truths", [{"name": "in-class"}])
    _check(isinstance(truths, (list, tuple)) and len(truths) > 0 and
           all(isinstance(t, Mapping) and isinstance(t.get("name"), str) and t["name"]
               for t in truths),
           f"campaign.truths: expected a non-empty list of mappings with a 'name', got "
           f"{truths!r}")
    truth_names = [t["name"] for t in truths]
    _check(len(set(truth_names)) == len(truth_names),
           f"campaign.truths: truth names must differ, got {truth_names}")
    noise = dict(spec.get("noise", {}) or {})
    for key in noise:
        _check(key in NOISE_KEYS, f"campaign.noise: unknown key {key!r}; expected one of "
                                  f"{list(NOISE_KEYS)}")
    reference = spec.get("reference")
    _check(reference is None or reference in configs,
           f"campaign.reference: expected one of the campaign's configurations {list(configs)}, "
           f"got {reference!r}")
    runs = []
    for (sc, _), name, sc_winds in zip(built, names, scenario_winds):
        for truth in truths:
            overrides = {k: v for k, v in truth.items() if k != "name"}
            for wi, w in enumerate(sc_winds):
                for seed in seeds:
                    for label, config, changes, model, params in variants:
                        runs.append(RunSpec(
                            f"{name}|{truth['name']}|{label}|{backend}|wind{wi}|seed{seed}",
                            sc, name, config, backend, wi, dict(w), int(seed), noise,
                            truth_name=truth["name"], truth=overrides,
                            label=label if label != config else "", changes=changes,
                            params=params,
                            **{**files, **({"model": model} if model else {})}))
            # Every (scenario, truth, wind) combination must make a valid run for every value
            # its draws can take: each choice, both ends of each range (and the first seed's
            # wind and draws).
            for wi in range(len(sc_winds)):
                first = next(r for r in runs if r.scenario_name == name and r.wind_index == wi
                             and r.truth_name == truth["name"])
                where = f"campaign.truths[{truth_names.index(truth['name'])}] ({truth['name']!r})"
                for variant in [overrides] + _extremes(overrides, where):
                    try:
                        run_scenario(replace(first, truth=variant))
                    except (ScenarioFileError, ValueError, TypeError) as err:
                        raise CampaignSpecError(f"{where} on {name!r}: {err}") from err
    for i, (label, _, changes, _, _) in enumerate(variants):
        if changes:  # a variant's changes must make a valid scenario of every scenario
            for name in names:
                first = next(r for r in runs if r.scenario_name == name and r.name == label)
                try:
                    run_scenario(first)
                except (ScenarioFileError, ValueError, TypeError) as err:
                    raise CampaignSpecError(f"campaign.configurations[{i}] ({label!r}) on "
                                            f"{name!r}: {err}") from err
    return runs


def _importable(name) -> bool:
    """Whether ``name`` is a configuration's import path that imports."""
    if not (isinstance(name, str) and ":" in name):
        return False
    try:
        get_configuration(name)
    except ValueError as err:
        raise CampaignSpecError(f"campaign.configurations: {err}") from None
    return True


def _variant(entry, i: int) -> tuple:
    """(label, configuration, scenario changes, model file or None, parameter changes) of one
    ``configurations`` entry: a registered name (or an import path), or a variant ``{name:
    LABEL, configuration: NAME, changes: {...}, params: {...}, model: FILE}`` that flies NAME
    with the changes merged into every scenario (e.g. ``{cbac: {through: pseudoinverse}}``
    or ``{mpc: {position_weight: [50, 50, 50]}}``), its own parameters changed by ``params``
    (e.g. ``{k_integral: [12, 12, 12]}`` for nominal-pid: a controller's gains tuned from a
    campaign) and, if given, its own disturbance model instead of the campaign's (two
    models flown side by side on the same seeds)."""
    known = configuration_names()
    where = f"campaign.configurations[{i}]"
    if isinstance(entry, str):
        _check(entry in known or _importable(entry), f"campaign.configurations: unknown "
               f"configuration {entry!r}; expected one of {list(known)} or an import path "
               f"'package.module:function'")
        return entry, entry, {}, None, {}
    _check(isinstance(entry, Mapping), f"{where}: expected a configuration's name or a "
                                       f"variant mapping, got {entry!r}")
    extra = set(entry) - {"name", "configuration", "changes", "params", "model"}
    _check(not extra, f"{where}: unknown key(s) {sorted(extra)}; a variant has name, "
                      f"configuration, changes, params and model")
    label, config = entry.get("name"), entry.get("configuration")
    _check(isinstance(label, str) and label and " " not in label,
           f"{where}.name: expected a label without spaces, got {label!r}")
    _check(label not in known or label == config,
           f"{where}.name: {label!r} is a registered configuration; give the variant its own "
           f"name")
    _check(config in known or _importable(config), f"{where}.configuration: unknown "
           f"configuration {config!r}; expected one of {list(known)} or an import path")
    changes = entry.get("changes", {}) or {}
    _check(isinstance(changes, Mapping), f"{where}.changes: expected a mapping of scenario "
                                         f"fields, got {changes!r}")
    model = entry.get("model")
    _check(model is None or (isinstance(model, str) and model != ""),
           f"{where}.model: expected a file path, got {model!r}")
    params = entry.get("params", {}) or {}
    _check(isinstance(params, Mapping), f"{where}.params: expected a mapping of the "
                                        f"configuration's parameters, got {params!r}")
    try:
        get_configuration(config).with_params(params)
    except ValueError as err:
        raise CampaignSpecError(f"{where}.params: {err}") from None
    return label, config, dict(changes), model, dict(params)


def _check_winds(winds, path: str) -> list:
    _check(isinstance(winds, (list, tuple)) and len(winds) > 0,
           f"{path}: expected a non-empty list, got {winds!r}")
    for i, w in enumerate(winds):
        _check(isinstance(w, Mapping), f"{path}[{i}]: expected a mapping, got {w!r}")
        draw_wind(w, 0, f"{path}[{i}]")  # validates
    return list(winds)


def draw_values(value, rng: np.random.Generator, path: str = "truth"):
    """``value`` with every ``{uniform: [lo, hi]}`` drawn uniformly and every
    ``{choice: [a, b, ...]}`` replaced by one of its items (itself drawn), at any depth."""
    if isinstance(value, Mapping):
        if set(value) == {"uniform"}:
            bounds = value["uniform"]
            _check(isinstance(bounds, (list, tuple)) and len(bounds) == 2 and
                   all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
                   and bounds[0] <= bounds[1],
                   f"{path}.uniform: expected [lo, hi] with lo <= hi, got {bounds!r}")
            return float(rng.uniform(bounds[0], bounds[1]))
        if set(value) == {"choice"}:
            items = value["choice"]
            _check(isinstance(items, (list, tuple)) and len(items) > 0,
                   f"{path}.choice: expected a non-empty list, got {items!r}")
            k = int(rng.integers(len(items)))
            return draw_values(items[k], rng, f"{path}.choice[{k}]")
        return {k: draw_values(v, rng, f"{path}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [draw_values(v, rng, f"{path}[{i}]") for i, v in enumerate(value)]
    return value


def _extremes(value, path: str, limit: int = 256) -> list:
    """Every combination of the values ``value``'s draws can take at their extremes: each
    item of a ``choice``, each end of a ``uniform``; at most ``limit`` combinations."""
    if isinstance(value, Mapping):
        if set(value) == {"uniform"}:
            draw_values(value, np.random.default_rng(0), path)  # validates the bounds
            return [float(value["uniform"][0]), float(value["uniform"][1])]
        if set(value) == {"choice"}:
            draw_values(value, np.random.default_rng(0), path)
            out = []
            for k, item in enumerate(value["choice"]):
                out += _extremes(item, f"{path}.choice[{k}]", limit) or [item]
            return out
        keys = list(value)
        options = [_extremes(value[k], f"{path}.{k}", limit) or [value[k]] for k in keys]
        if all(len(o) == 1 and o[0] is value[k] for o, k in zip(options, keys)):
            return []
        combos = [dict(zip(keys, c)) for c in itertools.islice(itertools.product(*options),
                                                               limit)]
        return combos
    if isinstance(value, (list, tuple)):
        options = [_extremes(v, f"{path}[{i}]", limit) or [v] for i, v in enumerate(value)]
        if all(len(o) == 1 and o[0] is v for o, v in zip(options, value)):
            return []
        return [list(c) for c in itertools.islice(itertools.product(*options), limit)]
    return []


def _merge(base: dict, changes: Mapping) -> dict:
    """``base`` with ``changes`` merged in at any depth (mappings merge, the rest replaces)."""
    out = dict(base)
    for key, value in changes.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def draw_wind(wind: Mapping, seed: int, path: str = "wind") -> dict:
    """A WindProfile dict for a run: ``speed: [lo, hi]`` drawn uniformly and
    ``direction: random`` drawn uniformly in the horizontal plane, from ``seed``."""
    rng = np.random.default_rng((int(seed), 7))
    out = dict(wind)
    speed = out.get("speed")
    if isinstance(speed, (list, tuple)):
        from ..model.params import MAX_WIND_SPEED
        _check(len(speed) == 2 and all(isinstance(v, (int, float)) for v in speed)
               and 0 <= speed[0] <= speed[1] <= MAX_WIND_SPEED,
               f"{path}.speed: expected [lo, hi] with 0 <= lo <= hi <= {MAX_WIND_SPEED:g} "
               f"m/s, got {speed!r}")
        out["speed"] = float(rng.uniform(speed[0], speed[1]))
    else:
        rng.uniform()  # keep the direction's draw independent of how the speed is given
    if out.get("direction") == "random":
        angle = rng.uniform(0.0, 2.0 * math.pi)
        out["direction"] = [math.cos(angle), math.sin(angle), 0.0]
    try:
        from ..model.params import WindProfile
        WindProfile(**{k: tuple(v) if isinstance(v, list) else v for k, v in out.items()})
    except (TypeError, ValueError) as err:
        raise CampaignSpecError(f"{path}: {err}") from err
    return out


def run_scenario(run: RunSpec):
    """The validated Scenario of a run: its wind, its truth's overrides (drawn from the
    seed), its noise, the seeds of noise and turbulence, and its back end applied (at the
    back end's re-planning period, unless the scenario or the variant's changes set
    ``mpc.period``: then at that one)."""
    data = _merge(dict(run.scenario), run.changes) if run.changes else dict(run.scenario)
    data["wind"] = _merge(dict(data.get("wind", {}) or {}), draw_wind(run.wind, run.seed))
    if run.truth:
        rng = np.random.default_rng((int(run.seed), 13))
        data = _merge(data, draw_values(run.truth, rng, f"truth {run.truth_name!r}"))
    truth = dict(data.get("truth", {}) or {})
    truth.setdefault("turbulence_seed", run.seed)
    data["truth"] = truth
    faults = dict(data.get("faults", {}) or {})
    faults.update(run.noise)
    faults["seed"] = run.seed
    data["faults"] = faults
    period = (data.get("mpc") or {}).get("period")
    return with_backend(scenario_from_dict(data, f"run {run.run_id}"), run.backend,
                        period=period)


def campaign_reference(spec: Mapping) -> Optional[str]:
    """The configuration ratios are paired against: the spec's ``reference``, else ml-mpc
    when the campaign flies it and another configuration."""
    if spec.get("reference"):
        return spec["reference"]
    configs = [c.get("name") if isinstance(c, Mapping) else c  # a variant by its name
               for c in spec.get("configurations", ["ml-mpc"])]
    return "ml-mpc" if "ml-mpc" in configs and len(configs) > 1 else None


def load_campaign(path: str) -> dict:
    """Reads a campaign spec file (YAML); its ``model`` and ``metric`` paths are taken
    relative to the file's folder."""
    data = read_yaml(path, CampaignSpecError)
    if not isinstance(data, Mapping):
        raise CampaignSpecError(f"{path}: expected a mapping, got {data!r}")
    data = dict(data)
    here = os.path.dirname(os.path.abspath(path))
    for key in ("model", "metric"):
        if isinstance(data.get(key), str) and not os.path.isabs(data[key]):
            data[key] = os.path.join(here, data[key])
    if isinstance(data.get("configurations"), list):  # a variant's own model, likewise
        data["configurations"] = [
            {**c, "model": os.path.join(here, c["model"])}
            if isinstance(c, Mapping) and isinstance(c.get("model"), str) and c["model"]
            and not os.path.isabs(c["model"]) else c for c in data["configurations"]]
    return data
