"""Scenario files: YAML (or plain dicts) validated against the scenario's dataclasses.

A scenario file names a preset and overrides any field, at any depth::

    preset: obstacles          # figure8 | landing_ground | landing_platform | obstacles | gap
    duration: 6.0
    wind: {kind: step, speed: 12.0, start_time: 1.0}
    mpc: {backend: rti, period: 0.02}
    faults: {position_noise: 0.01, seed: 4}
    obstacles:
      - {centre: [0.0, 0.35, 1.0], radius: 0.2, kind: cylinder}

``true_quadrotor`` is the simulated vehicle, given as the fields in which it differs
from the believed ``quadrotor`` (e.g. ``true_quadrotor: {mass: 1.1}``: a 1.1 kg vehicle
flown by controllers tuned for the believed one); ``null`` makes them the same again.

Without ``preset`` the fields start from :class:`~drake_mlmpc.scenarios.Scenario`'s
defaults. ``reference`` takes a ``kind`` (figure8, platform, transit) to replace the
preset's reference, or only fields to change it. Every key must be a field of the
dataclass it lands in: an unknown key, a wrong type or a bad value raises a
:class:`ScenarioFileError` that names the key's path (e.g. ``scenario.wind.speed``).
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Dict, Mapping

from . import references as _references
from .planning import Obstacle
from .scenarios import Scenario, figure8, landing_on, obstacle_course, obstacle_gap


class ScenarioFileError(ValueError):
    """A scenario file or dict that does not describe a valid scenario."""


#: Named starting points of a scenario file.
PRESETS: Dict[str, Callable[[], Scenario]] = {
    "figure8": lambda: figure8(12.0),
    "landing_ground": lambda: landing_on("ground"),
    "landing_platform": lambda: landing_on("platform"),
    "obstacles": lambda: obstacle_course(12.0),
    "gap": lambda: obstacle_gap(8.0),
}

#: Reference kinds for ``reference: {kind: ...}``.
REFERENCE_KINDS = {"figure8": _references.Figure8, "platform": _references.PlatformMotion,
                   "transit": _references.Transit}


def _default(cls, name: str):
    """The default of field ``name`` of ``cls`` (None without one)."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            if f.default_factory is not dataclasses.MISSING:
                return f.default_factory()
            return None if f.default is dataclasses.MISSING else f.default
    return None


def _check_keys(cls, data, path: str) -> None:
    if not isinstance(data, Mapping):
        raise ScenarioFileError(f"{path}: expected a mapping of {cls.__name__} fields, "
                                f"got {data!r}")
    names = [f.name for f in dataclasses.fields(cls)]
    for key in data:
        if key not in names:
            raise ScenarioFileError(f"{path}: unknown key {key!r} for {cls.__name__}; "
                                    f"expected one of {names}")


def _plain(value):
    """YAML lists to tuples, all the way down (the dataclasses hold tuples)."""
    if isinstance(value, (list, tuple)):
        return tuple(_plain(v) for v in value)
    return value


def _merge(base, data, path: str):
    """``base`` (a dataclass instance) with the fields in ``data`` replaced, recursively."""
    cls = type(base)
    _check_keys(cls, data, path)
    changes = {}
    for key, value in data.items():
        changes[key] = _value(getattr(base, key), value, f"{path}.{key}", _annotation(cls, key))
    try:
        return dataclasses.replace(base, **changes)
    except (TypeError, ValueError) as err:
        raise ScenarioFileError(f"{path}: {err}") from err


def _build(cls, data, path: str):
    """A new ``cls`` from the fields in ``data`` (the others at their defaults)."""
    _check_keys(cls, data, path)
    kwargs = {}
    for key, value in data.items():
        kwargs[key] = _value(_default(cls, key), value, f"{path}.{key}", _annotation(cls, key))
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as err:
        raise ScenarioFileError(f"{path}: {err}") from err


def _annotation(cls, name: str) -> str:
    """The declared type of field ``name`` of ``cls``, as written ("float", "int", ...)."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            return f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "")
    return ""


def _value(current, value, path: str, annotation: str = ""):
    """The new value of a field whose present (or default) value is ``current`` and whose
    declared type is ``annotation``."""
    if path.endswith(".reference"):
        return _reference(current, value, path)
    if path.endswith(".obstacles"):
        if not isinstance(value, (list, tuple)):
            raise ScenarioFileError(f"{path}: expected a list of obstacles, got {value!r}")
        return tuple(_build(Obstacle, item, f"{path}[{i}]") for i, item in enumerate(value))
    if dataclasses.is_dataclass(current) and not isinstance(current, type):
        return _merge(current, value, path)
    if isinstance(value, Mapping):
        raise ScenarioFileError(f"{path}: expected a value, got a mapping {dict(value)!r}")
    _check_type(annotation, value, path)
    return _plain(value)


def _check_type(annotation: str, value, path: str) -> None:
    """Raises naming ``path`` when ``value`` is not of the field's declared type
    ``annotation``: a number for a float, an integer for an int, true or false for a bool,
    text for a str, a list for a tuple or a vector (other types: checked by the dataclass)."""
    if value is None and annotation.startswith("Optional"):
        return
    base = annotation.replace("Optional[", "").rstrip("]")
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if base == "bool":
        ok, kind = isinstance(value, bool), "true or false"
    elif base == "int":
        ok, kind = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif base == "float":
        ok, kind = number, "a number"
    elif base == "str":
        ok, kind = isinstance(value, str), "text"
    elif base in ("tuple", "Vector3"):
        ok, kind = isinstance(value, (list, tuple)) or number, "a list"
    else:
        return
    if not ok:
        raise ScenarioFileError(f"{path}: expected {kind}, got {value!r} "
                                f"({type(value).__name__})")


def _reference(current, value, path: str):
    if not isinstance(value, Mapping):
        raise ScenarioFileError(f"{path}: expected a mapping with a 'kind' or reference "
                                f"fields, got {value!r}")
    value = dict(value)
    kind = value.pop("kind", None)
    if kind is None:
        if current is None:
            raise ScenarioFileError(f"{path}: give a kind, one of {sorted(REFERENCE_KINDS)}")
        return _merge(current, value, path)
    if kind not in REFERENCE_KINDS:
        raise ScenarioFileError(f"{path}.kind: unknown reference kind {kind!r}; expected one "
                                f"of {sorted(REFERENCE_KINDS)}")
    return _build(REFERENCE_KINDS[kind], value, path)


def scenario_from_dict(data: Mapping, path: str = "scenario") -> Scenario:
    """A validated :class:`Scenario` from a dict (see the module docstring)."""
    if not isinstance(data, Mapping):
        raise ScenarioFileError(f"{path}: expected a mapping, got {data!r}")
    data = dict(data)
    preset = data.pop("preset", None)
    truth = data.pop("true_quadrotor", _ABSENT)
    if preset is None:
        scenario = _build(Scenario, data, path)
    elif preset not in PRESETS:
        raise ScenarioFileError(f"{path}.preset: unknown preset {preset!r}; expected one of "
                                f"{sorted(PRESETS)}")
    else:
        scenario = _merge(PRESETS[preset](), data, path)
    if truth is _ABSENT:
        return scenario
    where = f"{path}.true_quadrotor"
    # The true vehicle is the believed one with the given fields changed.
    true_quadrotor = None if truth is None else _merge(scenario.simulated_quadrotor, truth, where)
    try:
        return dataclasses.replace(scenario, true_quadrotor=true_quadrotor)
    except (TypeError, ValueError) as err:
        raise ScenarioFileError(f"{where}: {err}") from err


_ABSENT = object()


def read_yaml(path: str, error=ScenarioFileError):
    """The contents of a YAML file; ``error`` (a ValueError subclass) names the file when it
    cannot be read or parsed."""
    import yaml
    try:
        with open(path, encoding="utf-8") as f:
            return yaml.safe_load(f)
    except OSError as err:
        raise error(f"{path}: cannot read ({err})") from err
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise error(f"{path}: not valid YAML{where}: {problem}") from err


def load_scenario(path: str) -> Scenario:
    """Reads and validates a YAML scenario file; errors name the file and the key."""
    data = read_yaml(path)
    return scenario_from_dict(data if data is not None else {}, path)
