"""The registry of configurations: each name the command line, campaign specs, result tables
and plots use, with its builder and a one-line description.

A builder is a callable ``(scenario, *, meshcat=None, basis=None, metric=None,
disturbance=None) -> BuiltDiagram``: ``basis`` and ``metric`` are the learned model and the
contraction metric (every configuration is given them; the nominal one only observes
with the basis), ``disturbance`` a callable ``scenario -> LeafSystem`` in place of the
built-in source (the contract is :mod:`drake_mlmpc.systems.disturbance`'s). Adding a
configuration is one :func:`register` call with its builder::

    register(Configuration("my-config", "what it is, in one line", build_my_config))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..core.registry import Registry
from .artefacts import load_artefacts
from ..tube.scope import planner_tubes


@dataclass(frozen=True)
class Configuration:
    """A named way of flying a scenario.

    Fields:
        name: lower-case, hyphenated (e.g. "ml-mpc").
        description: one line, shown by ``drake-mlmpc run --config list``.
        builder: callable (scenario, *, meshcat, basis, metric, disturbance) -> BuiltDiagram.
    """

    name: str
    description: str
    builder: Callable

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name and self.name == self.name.lower()
                and " " not in self.name and "_" not in self.name):
            raise ValueError(f"a configuration name is lower-case and hyphenated, got "
                             f"{self.name!r}")
        if not callable(self.builder):
            raise TypeError(f"configuration {self.name!r}: builder must be callable, got "
                            f"{self.builder!r}")

    def build(self, scenario, meshcat=None, basis=None, metric=None, disturbance=None):
        """The diagram of this configuration for ``scenario``."""
        return self.builder(scenario, meshcat=meshcat, basis=basis, metric=metric,
                            disturbance=disturbance)


#: The one list of configurations; :func:`register`, :func:`names`, :func:`get` and
#: :func:`describe` are its methods ("all" and "list" are the command line's words).
REGISTRY: Registry[Configuration] = Registry("configuration", Configuration,
                                             reserved=("all", "list"))
register, names, get, describe = (REGISTRY.register, REGISTRY.names, REGISTRY.get,
                                  REGISTRY.describe)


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


def _shipped(basis, metric):
    return load_artefacts(basis=basis, metric=metric)


def _with_cancellation(scenario, cancellation: str):
    from dataclasses import replace
    return replace(scenario, cbac=replace(scenario.cbac, cancellation=cancellation))


def _nominal(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    from ..diagrams import build_nominal_mpc
    return build_nominal_mpc(scenario, meshcat=meshcat, estimator_basis=basis,
                             disturbance=disturbance)


def _nominal_pid(scenario, meshcat=None, basis=None, metric=None, disturbance=None):
    """The nominal stack with integral action (a scenario's own k_integral, if it sets one)."""
    from dataclasses import replace
    if not scenario.tracking.has_integral:
        scenario = replace(scenario, tracking=replace(scenario.tracking,
                                                      k_integral=PID_INTEGRAL_GAIN))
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
                                      "baseline every flight stack ships", _nominal_pid))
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
