"""Scenario files: YAML (or plain dicts) validated against the scenario's dataclasses.

A scenario file names a preset and overrides any field, at any depth::

    preset: obstacles          # figure8 | landing_ground | landing_platform | obstacles | gap | pillar | passage
    duration: 6.0
    wind: {kind: step, speed: 12.0, start_time: 1.0}
    mpc: {backend: rti, period: 0.02}
    faults: {position_noise: 0.01, seed: 4}
    obstacles:
      - {centre: [0.0, 0.35, 1.0], radius: 0.2, kind: cylinder}   # or center: [...]

An obstacle's ``centre`` [m] may also be spelt ``center`` (not both); ``kind`` is
``cylinder`` (vertical, the default) or ``sphere``. The vehicle's body is a sphere of
radius ``quadrotor: {collision_radius: R}`` [m] (null, the default: arm_length +
rotor_radius), which the property
:attr:`~drake_mlmpc.model.params.QuadrotorParams.body_radius` gives.

``true_quadrotor`` is the simulated vehicle, given as the fields in which it differs
from the believed ``quadrotor`` (e.g. ``true_quadrotor: {mass: 1.1}``: a 1.1 kg vehicle
flown by controllers tuned for the believed one); ``null`` makes them the same again.

A file may also hold a list of such mappings (several scenarios, as ``drake-mlmpc run
--save-scenario`` writes them: every field, no preset). ``truth.kind`` and ``mpc.backend``
must be names of their registries (:mod:`drake_mlmpc.scenario.truths`, :mod:`drake_mlmpc.planner.backends`;
a truth may be a factory's import path, which is imported here).

Without ``preset`` the fields start from :class:`~drake_mlmpc.scenario.scenario.Scenario`'s
defaults. ``reference`` takes a ``kind`` (figure8, platform, transit) to replace the
preset's reference, or only fields to change it. Every key must be a field of the
dataclass it lands in: an unknown key, a wrong type or a bad value raises a
:class:`ScenarioFileError` that names the key's path (e.g. ``scenario.wind.speed``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import List, Mapping, Sequence

from ..planner import backends
from . import truths
from ..model import trajectories as _references
from ..model.obstacles import Obstacle
from .scenario import PRESETS, Scenario


class ScenarioFileError(ValueError):
    """A scenario file or dict that does not describe a valid scenario."""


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
        return tuple(_build(Obstacle, _obstacle_keys(item, f"{path}[{i}]"), f"{path}[{i}]")
                     for i, item in enumerate(value))
    if dataclasses.is_dataclass(current) and not isinstance(current, type):
        return _merge(current, value, path)
    if isinstance(value, Mapping):
        raise ScenarioFileError(f"{path}: expected a value, got a mapping {dict(value)!r}")
    if annotation.replace("Optional[", "").rstrip("]") == "float" and value in NON_FINITE:
        return float(value)  # "inf" where JSON, which has no infinity, holds one
    _check_type(annotation, value, path)
    return _plain(value)


#: An obstacle's other spellings of its fields: the file's key -> the dataclass's field.
OBSTACLE_SPELLINGS = {"center": "centre"}


def _obstacle_keys(item, path: str):
    """An obstacle's entry with the American ``center`` read as :class:`Obstacle`'s
    ``centre``; an entry that gives both spellings of one field is refused, naming both."""
    if not isinstance(item, Mapping):
        return item  # _build names what it expected
    item = dict(item)
    for other, field in OBSTACLE_SPELLINGS.items():
        if other in item:
            if field in item:
                raise ScenarioFileError(f"{path}: give {field!r} or {other!r}, not both "
                                        f"(two spellings of one field)")
            item[field] = item.pop(other)
    return item


#: The spellings of a non-finite number a float field accepts as text: JSON has none.
NON_FINITE = ("inf", "-inf", "nan")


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
    if truth is not _ABSENT:
        where = f"{path}.true_quadrotor"
        # The true vehicle is the believed one with the given fields changed.
        true_quadrotor = (None if truth is None
                          else _merge(scenario.simulated_quadrotor, truth, where))
        try:
            scenario = dataclasses.replace(scenario, true_quadrotor=true_quadrotor)
        except (TypeError, ValueError) as err:
            raise ScenarioFileError(f"{where}: {err}") from err
    # The names the registries own: a back end and a truth (a factory path is imported).
    for check, value, where in ((backends.check, scenario.mpc.backend, f"{path}.mpc.backend"),
                                (truths.check, scenario.truth.kind, f"{path}.truth.kind")):
        try:
            check(value, where)
        except ValueError as err:
            raise ScenarioFileError(str(err)) from None
    return scenario


def scenario_to_dict(scenario: Scenario, portable: bool = False) -> dict:
    """``scenario`` as plain data (every field, no preset) that :func:`scenario_from_dict`
    turns back into the same scenario: lists for tuples, the reference with its ``kind``,
    the true vehicle in full (or None). ``portable``: non-finite numbers as the text
    "inf", "-inf" or "nan" (for JSON, which has none; :func:`scenario_from_dict` reads
    them back)."""
    kinds = {cls: name for name, cls in REFERENCE_KINDS.items()}

    def plain(value):
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out = {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
            if type(value) in kinds:
                out = {"kind": kinds[type(value)], **out}
            return out
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if isinstance(value, float) and portable and not math.isfinite(value):
            return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return value

    return plain(scenario)


def save_scenarios(scenarios: Sequence[Scenario], path: str) -> None:
    """Writes ``scenarios`` to the YAML file ``path`` (atomically) as :func:`scenario_to_dict`
    gives them: one scenario as a mapping, several as a list; :func:`load_scenarios` reads
    them back."""
    import yaml
    from ..core.files import write_text
    data = [scenario_to_dict(s) for s in scenarios]
    header = ("# Scenarios as flown (drake-mlmpc run --save-scenario): every field, no preset.\n"
              "# drake-mlmpc run EXPERIMENT --scenario THIS_FILE flies them again.\n")
    write_text(path, header + yaml.safe_dump(data[0] if len(data) == 1 else data,
                                             sort_keys=False, default_flow_style=None,
                                             width=100))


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


def load_scenarios(path: str) -> List[Scenario]:
    """Reads and validates a YAML scenario file: one scenario (a mapping) or several (a
    list of them, as :func:`save_scenarios` writes); errors name the file and the key."""
    data = read_yaml(path)
    if isinstance(data, list):
        if not data:
            raise ScenarioFileError(f"{path}: an empty list of scenarios")
        return [scenario_from_dict(d, f"{path}[{i}]") for i, d in enumerate(data)]
    return [scenario_from_dict(data if data is not None else {}, path)]


def load_scenario(path: str) -> Scenario:
    """Reads and validates a YAML file of one scenario; errors name the file and the key."""
    scenarios = load_scenarios(path)
    if len(scenarios) != 1:
        raise ScenarioFileError(f"{path}: holds {len(scenarios)} scenarios, expected one "
                                f"(load_scenarios reads them all)")
    return scenarios[0]
