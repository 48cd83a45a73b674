"""The registry of configurations: each name the command line, campaign specs, result tables
and plots use, with its builder and a one-line description.

A builder is a callable ``(scenario, *, meshcat=None, basis=None, metric=None,
disturbance=None) -> BuiltDiagram``: ``basis`` and ``metric`` are the learned model and the
contraction metric (every configuration is given them; the nominal one only observes
with the basis), ``disturbance`` a callable ``scenario -> LeafSystem`` in place of the
built-in source (the contract is :mod:`drake_mlmpc.systems.disturbance`'s). Adding a
configuration is one :func:`register` call with its builder::

    register(Configuration("my-config", "what it is, in one line", build_my_config))

or, without registering it, its import path where a name is asked for (``drake-mlmpc run
--config my_module:build_my_config``, a campaign's ``configurations``), as truths are named.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Mapping, Optional

from ..core.registry import Registry, import_object
from ..model.params import IndiParams, L1Params
from .artefacts import load_artefacts
from ..tube.scope import planner_tubes


@dataclass(frozen=True)
class Configuration:
    """A named way of flying a scenario.

    Fields:
        name: lower-case, hyphenated (e.g. "ml-mpc").
        description: one line, shown by ``drake-mlmpc run --config list``.
        builder: callable (scenario, *, meshcat, basis, metric, disturbance) -> BuiltDiagram;
            with ``params``, it takes them too (``params=``).
        params: the controller's own parameters, a frozen dataclass with units (its
            default values; None: it has none). ``fly(..., params={...})`` and a campaign
            variant's ``params`` change them, as ``changes`` change the scenario.
    """

    name: str
    description: str
    builder: Callable
    params: Optional[object] = None

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name and (":" in self.name or (
                self.name == self.name.lower() and " " not in self.name
                and "_" not in self.name))):
            raise ValueError(f"a configuration name is lower-case and hyphenated, got "
                             f"{self.name!r}")
        if not callable(self.builder):
            raise TypeError(f"configuration {self.name!r}: builder must be callable, got "
                            f"{self.builder!r}")

        if self.params is not None and not (dataclasses.is_dataclass(self.params)
                                            and not isinstance(self.params, type)):
            raise TypeError(f"configuration {self.name!r}: params must be a dataclass "
                            f"instance, got {self.params!r}")

    def with_params(self, changes: Optional[Mapping] = None):
        """Its parameters with ``changes`` (field: value) applied; a ValueError naming the
        configuration and the field for one it does not have, or when it has none."""
        if not changes:
            return self.params
        if self.params is None:
            raise ValueError(f"configuration {self.name!r} has no parameters to change, got "
                             f"{dict(changes)}")
        known = [f.name for f in dataclasses.fields(self.params)]
        unknown = sorted(set(changes) - set(known))
        if unknown:
            raise ValueError(f"configuration {self.name!r}: unknown parameter(s) {unknown}; "
                             f"it has {known}")
        try:
            return dataclasses.replace(self.params, **{k: tuple(v) if isinstance(v, list)
                                                       else v for k, v in changes.items()})
        except (TypeError, ValueError) as err:
            raise ValueError(f"configuration {self.name!r}: {err}") from None

    def build(self, scenario, meshcat=None, basis=None, metric=None, disturbance=None,
              params: Optional[Mapping] = None):
        """The diagram of this configuration for ``scenario``, with its parameters changed
        by ``params`` (field: value; see :meth:`with_params`)."""
        chosen = self.with_params(params)  # changes to a configuration without any: an error
        extra = {} if self.params is None else {"params": chosen}
        return self.builder(scenario, meshcat=meshcat, basis=basis, metric=metric,
                            disturbance=disturbance, **extra)


#: The one list of configurations; :func:`register`, :func:`names`, :func:`get` and
#: :func:`describe` are its methods ("all" and "list" are the command line's words).
REGISTRY: Registry[Configuration] = Registry("configuration", Configuration,
                                             reserved=("all", "list"))
names, describe = REGISTRY.names, REGISTRY.describe


def register(configuration: Configuration) -> Configuration:
    """Adds ``configuration`` to the registry (a name registered twice, or one with a ':',
    which names an import path, is an error)."""
    if isinstance(configuration, Configuration) and ":" in configuration.name:
        raise ValueError(f"a registered configuration's name is lower-case and hyphenated (a "
                         f"':' names an import path), got {configuration.name!r}")
    return REGISTRY.register(configuration)


def get(name: str) -> Configuration:
    """The configuration ``name`` names: a registered one, or the one at
    ``"module:function"`` (imported; a :class:`Configuration`, or a builder flown under that
    name), as a truth's factory is named; a ValueError naming ``name`` and the choices
    otherwise."""
    if isinstance(name, str) and ":" in name and name not in REGISTRY:
        found = import_object(name, "configuration")
        if isinstance(found, Configuration):
            return found
        doc = (getattr(found, "__doc__", None) or "").strip()
        return Configuration(name, doc.splitlines()[0] if doc else f"the builder {name}", found)
    return REGISTRY.get(name)


#: The colours of the configurations, in registry order (matplotlib's "C0".."C9").
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")


def colour_of(name: str) -> str:
    """The colour (hex) of configuration ``name`` in every plot and replay: its place in the
    registry; black for a name the registry does not hold."""
    registered = names()
    return COLOURS[registered.index(name) % len(COLOURS)] if name in registered else "#000000"


# -- the paper's configurations and the baselines a practitioner would fly instead -----------

#: The integral gain of ``nominal-pid`` [1/s^3]. Alone, with K_p = 16 and K_v = 7.2, the
#: position loop's poles would be -3.4 +- 1.2j and -0.5. Above a planner that re-plans
#: from the measured state the integrator and the plan act together. Retuned in the tuning
#: search on the shipped planner weights (``benchmarks/tuning.py``, tuning seeds only):
#: of 3, 6, 12, 24, 48 and 96, 6 had the lowest objective (0.0575 m; 12: 0.0584, 3: 0.0632);
#: 24 and above oscillated in the swinging wind (0.98 m and more). Earlier, on the figure-8
#: in an 18 m/s wind, 12 oscillated (RMSE 0.46 m) and 8 clipped.
PID_INTEGRAL_GAIN = (6.0, 6.0, 6.0)


@dataclass(frozen=True)
class PidParams:
    """The parameters of ``nominal-pid``.

    Fields:
        k_integral: the position loop's integral gain per axis [1/s^3] (a scenario's own
            ``tracking.k_integral``, when it sets one, wins).
    """

    k_integral: tuple = PID_INTEGRAL_GAIN

    def __post_init__(self):
        gains = tuple(float(v) for v in self.k_integral)
        if len(gains) != 3 or not all(v >= 0 for v in gains):
            raise ValueError(f"k_integral must be 3 values >= 0, got {self.k_integral!r}")
        object.__setattr__(self, "k_integral", gains)


def _shipped(basis, metric):
    return load_artefacts(basis=basis, metric=metric)


def _with_cancellation(scenario, cancellation: str):
    from dataclasses import replace
    return replace(scenario, cbac=replace(scenario.cbac, cancellation=cancellation))


def _nominal(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    from ..diagrams import build_nominal_mpc
    return build_nominal_mpc(scenario, meshcat=meshcat, estimator_basis=basis,
                             disturbance=disturbance)


def _nominal_pid(scenario, meshcat=None, basis=None, metric=None, disturbance=None,
                 params: PidParams = PidParams()):
    """The nominal stack with integral action (a scenario's own k_integral, if it sets one)."""
    from dataclasses import replace
    if not scenario.tracking.has_integral:
        scenario = replace(scenario, tracking=replace(scenario.tracking,
                                                      k_integral=params.k_integral))
    return _nominal(scenario, meshcat, basis, metric, disturbance)


def _ml_cbac(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    from ..diagrams import build_mpc_ml_cbac
    return build_mpc_ml_cbac(_with_cancellation(scenario, "whole"), meshcat=meshcat,
                             basis=basis, metric=metric, disturbance=disturbance)


def _ml_cbac_diff(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    from ..diagrams import build_mpc_ml_cbac
    return build_mpc_ml_cbac(_with_cancellation(scenario, "difference"), meshcat=meshcat,
                             basis=basis, metric=metric, disturbance=disturbance)


def _ml_mpc(scenario, meshcat=None, basis=None, metric=None, disturbance=None,
            configuration: str = "ml-mpc", cancellation: str = "residual"):
    """The ML-MPC above the CBAC; the CBAC cancels what its plan did not predict
    (``cancellation`` "residual"), or the paper's difference term for ``ml-mpc-paper``."""
    from ..diagrams import build_ml_mpc
    basis, metric = _shipped(basis, metric)
    scenario = _with_cancellation(scenario, cancellation)
    tube, tubes, note = planner_tubes(scenario, basis, metric, configuration)
    built = build_ml_mpc(scenario, meshcat=meshcat, basis=basis, metric=metric, tube=tube,
                         disturbance=disturbance)
    built.tube_note = note
    # The tubes only act on obstacles: elsewhere the run logs its plan errors, unscored.
    built.tubes = tubes if scenario.obstacles else {}
    return built


def _ml_mpc_paper(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    return _ml_mpc(scenario, meshcat, basis, metric, disturbance, configuration="ml-mpc-paper",
                   cancellation="difference")


def _offset_free(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    basis, metric = _shipped(basis, metric)
    return _ml_mpc(scenario, meshcat, basis.without_network(), metric, disturbance,
                   configuration="offset-free")


register(Configuration("nominal", "the paper's configuration 1: nominal MPC + position PD "
                                  "(an estimator only observes)", _nominal))
register(Configuration("nominal-pid", "nominal MPC + position PID with anti-windup, the "
                                      "baseline every flight stack ships", _nominal_pid,
                       PidParams()))
register(Configuration("offset-free", "ML-MPC + CBAC with phi = [0 | I3]: one constant "
                                      "adapted force, a disturbance-observer MPC (ablation)",
                       _offset_free))
register(Configuration("ml-cbac", "the paper's configuration 2: nominal MPC + CBAC "
                                  "cancelling the whole learned force (Neural-Fly-like)",
                       _ml_cbac))
register(Configuration("ml-cbac-diff", "configuration 2 as Theorem 1 reads: nominal MPC + "
                                       "CBAC cancelling phi(x) a_hat - phi(x_d) a_hat",
                       _ml_cbac_diff))
register(Configuration("ml-mpc", "the full method: ML-MPC (phi a_hat in the prediction, "
                                 "obstacles inflated by the tube) + CBAC cancelling what the "
                                 "plan did not predict", _ml_mpc))
register(Configuration("ml-mpc-paper", "the paper's configuration 3 as Theorem 1 reads: "
                                       "ML-MPC + CBAC cancelling phi(x) a_hat - phi(x_d) a_hat",
                       _ml_mpc_paper))


def _indi(scenario, meshcat=None, basis=None, metric=None, disturbance=None,
          params: IndiParams = IndiParams()):
    """INDI on the reference; on a course with obstacles (which the reference crosses), on
    the nominal planner's plan, as indi-mpc."""
    from ..diagrams.loops import build_indi
    return build_indi(scenario, meshcat, disturbance, params,
                      planner=bool(scenario.obstacles))


#: indi-mpc's gains, tuned on the realistic vehicle as indi's were (benchmarks/tuning.py):
#: below the plan the softer loop was best (K_p 25, K_d 10; 36 and more lost the vehicle in
#: some flights in the swinging wind).
INDI_MPC_PARAMS = IndiParams(k_p=25.0, k_d=10.0)


def _indi_mpc(scenario, meshcat=None, basis=None, metric=None, disturbance=None,
              params: IndiParams = INDI_MPC_PARAMS):
    from ..diagrams.loops import build_indi
    return build_indi(scenario, meshcat, disturbance, params, planner=True)


register(Configuration("indi", "INDI on the thrust vector flying the reference, from the "
                               "IMU's acceleration (Smeur et al.; Tal & Karaman): the "
                               "practitioners' wind controller (with obstacles: as indi-mpc)",
                       _indi, IndiParams()))
register(Configuration("indi-mpc", "nominal MPC + an INDI position loop on its plan, from the "
                                   "IMU's acceleration", _indi_mpc, INDI_MPC_PARAMS))


def _l1(scenario, meshcat=None, basis=None, metric=None, disturbance=None,
        params: L1Params = L1Params()):
    """L1 on the reference; on a course with obstacles, on the nominal planner's plan."""
    from ..diagrams.loops import build_l1
    return build_l1(scenario, meshcat, disturbance, params, planner=bool(scenario.obstacles))


register(Configuration("l1", "L1 adaptive augmentation of the geometric controller (a state "
                             "predictor, the piecewise-constant law, a low-pass filter; Wu et "
                             "al.) flying the reference (with obstacles: the nominal plan)",
                       _l1, L1Params()))

