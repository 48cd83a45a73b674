"""The disturbance truths: what a diagram's "disturbance" system simulates, by name.

A truth is a factory ``scenario -> LeafSystem`` meeting the port contract of
:mod:`drake_mlmpc.systems.disturbance`; ``Scenario.truth.kind`` names one. This registry
is the only list of them: the diagrams (:func:`make_source`), scenario files, campaign
specs (``truths: [{name: ..., truth: {kind: ...}}]``) and the command line's ``--truth``
all read it. A kind may also be a user's factory by import path,
``"package.module:function"`` (on the Python path or in the current directory), so that a
scenario file or a campaign can fly a disturbance written outside the library; a campaign's
workers import it too, so on a cluster the module must be importable on every worker. Adding a truth is one :func:`register` call::

    register(Truth("my-wind", "one line", lambda scenario: MySource(scenario)))

The factory reads what it needs from the scenario: the simulated vehicle
(``scenario.simulated_quadrotor``), the wind, the ground effect, ``scenario.truth``'s
parameters and the duration.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable

from ..model.forces import aero_shift_force
from ..core.registry import Registry, import_object
from .scenario import Scenario
from ..systems.disturbance import WindGroundEffectSource, check_disturbance_source


@dataclass(frozen=True)
class Truth:
    """A named disturbance truth.

    Fields:
        name: what ``truth.kind`` takes: lower-case and hyphenated for a registered truth
            (e.g. "aero-shift"), the import path for a user's factory.
        description: one line.
        factory: callable scenario -> LeafSystem (the disturbance-source contract).
    """

    name: str
    description: str
    factory: Callable

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name and " " not in self.name):
            raise ValueError(f"a truth's name is one word, got {self.name!r}")
        if not callable(self.factory):
            raise TypeError(f"truth {self.name!r}: factory must be callable, got "
                            f"{self.factory!r}")


#: The one list of registered truths; :func:`register`, :func:`names` and :func:`describe`
#: are its methods (:func:`get` also takes an import path).
REGISTRY: Registry[Truth] = Registry("truth", Truth, reserved=("list",))
names, describe = REGISTRY.names, REGISTRY.describe


def register(truth: Truth) -> Truth:
    """Adds ``truth`` to the registry (a name registered twice is an error)."""
    if not isinstance(truth, Truth) or truth.name != truth.name.lower() or ":" in truth.name:
        raise ValueError(f"a registered truth is a Truth whose name is lower-case and "
                         f"hyphenated (a ':' names an import path), got {truth!r}")
    return REGISTRY.register(truth)


def get(kind: str) -> Truth:
    """The truth ``kind`` names: a registered one, or the factory at ``"module:function"``
    (imported); a ValueError naming ``kind`` and the choices otherwise."""
    if isinstance(kind, str) and kind in REGISTRY:
        return REGISTRY.get(kind)
    if isinstance(kind, str) and ":" in kind:
        return Truth(kind, f"the factory {kind}", _import_factory(kind))
    raise ValueError(f"unknown truth kind {kind!r}; choose from {list(REGISTRY.names())} or "
                     f"give a factory as 'package.module:function'")


def _import_factory(path: str) -> Callable:
    """The factory at ``"module:function"`` (:func:`~drake_mlmpc.core.registry.import_object`)."""
    return import_object(path, "truth kind")


def check(kind: str, where: str = "truth.kind") -> str:
    """``kind`` if :func:`get` finds it; a ValueError naming ``where`` otherwise."""
    try:
        get(kind)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None
    return kind


def make_source(scenario: Scenario):
    """The disturbance source of ``scenario``'s truth, checked against the port contract."""
    system = get(scenario.truth.kind).factory(scenario)
    check_disturbance_source(system)
    return system


# -- the built-in truths -----------------------------------------------------------------------

def in_class(scenario: Scenario) -> WindGroundEffectSource:
    """The law that generated D_meta: the crosswind drag of ``scenario.aero`` and the ground
    effect, on the simulated vehicle."""
    return WindGroundEffectSource(scenario.simulated_quadrotor, scenario.wind, scenario.aero,
                                  scenario.ground_effect)


def aero_shift(scenario: Scenario) -> WindGroundEffectSource:
    """Another aerodynamic structure (:func:`~drake_mlmpc.model.forces.aero_shift_force`:
    rotor drag linear in the body-frame airspeed plus translational lift, with
    ``scenario.truth``'s coefficients) and the same ground effect."""
    truth = scenario.truth
    drag = functools.partial(_aero_shift, truth.rotor_drag, truth.translational_lift)
    return WindGroundEffectSource(scenario.simulated_quadrotor, scenario.wind, scenario.aero,
                                  scenario.ground_effect, drag=drag)


def _aero_shift(rotor_drag, translational_lift, velocity, eta, wind, thrust):
    return aero_shift_force(velocity, eta, wind, thrust, rotor_drag, translational_lift)


def dryden(scenario: Scenario) -> WindGroundEffectSource:
    """The in-class law in the mean wind plus Dryden turbulence
    (:class:`~drake_mlmpc.model.turbulence.DrydenGusts`, with ``scenario.truth``'s intensity,
    altitude, seed and grid), over the scenario's duration plus 1 s."""
    from ..model.turbulence import DrydenGusts
    truth = scenario.truth
    mean = scenario.wind.speed * scenario.wind.unit_direction
    gusts = DrydenGusts(mean, scenario.duration + 1.0, truth.turbulence,
                        truth.turbulence_altitude, truth.turbulence_seed,
                        truth.turbulence_period)
    return WindGroundEffectSource(scenario.simulated_quadrotor, scenario.wind, scenario.aero,
                                  scenario.ground_effect, gusts=gusts)


register(Truth("in-class", "the law of D_meta: quadratic parasitic plus linear rotor drag, "
                           "and ground effect", in_class))
register(Truth("aero-shift", "rotor drag -R D R^T v_a and translational lift (another "
                             "aerodynamic structure), and ground effect", aero_shift))
register(Truth("dryden", "the in-class law in the mean wind plus Dryden turbulence "
                         "(MIL-F-8785C), and ground effect", dryden))
