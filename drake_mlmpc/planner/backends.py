"""The planner's back ends: each way of solving Problem 2, by name, in one registry.

A back end turns the planner's :class:`~drake_mlmpc.planner.problem.MpcProblem` into a solver
with ``solve(x0, reference, guess_states, guess_inputs) -> (states, inputs, SolveInfo)``
(the MpcProblem's own interface). The names here are the only list of back ends: the
planner systems (:class:`~drake_mlmpc.systems.mpc.NominalMpc`), ``MpcParams.backend``'s
check in scenario files, campaign specs, the command line's ``--backend`` choices and the
re-planning period an experiment flies with each one all read it. Adding a back end is one
:func:`register` call::

    register(Backend("my-qp", "one line", lambda problem, mpc: MySolver(problem)))
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Optional

from ..core.registry import Registry
from ..model.params import MpcParams
from .problem import MpcProblem


@dataclass(frozen=True)
class Backend:
    """A named way of solving the planner's problem.

    Fields:
        name: lower-case (e.g. "rti"), what ``MpcParams.backend`` and ``--backend`` take.
        description: one line.
        make: callable (problem: MpcProblem, mpc: MpcParams) -> a solver with the
            MpcProblem's ``solve`` interface.
        replan_period: the re-planning period [s] an experiment or campaign flies this
            back end with (None: the scenario's own ``mpc.period``).
    """

    name: str
    description: str
    make: Callable
    replan_period: Optional[float] = None

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name and self.name == self.name.lower()
                and " " not in self.name):
            raise ValueError(f"a back-end name is one lower-case word, got {self.name!r}")
        if not callable(self.make):
            raise TypeError(f"back end {self.name!r}: make must be callable, got {self.make!r}")
        if self.replan_period is not None and not self.replan_period > 0:
            raise ValueError(f"back end {self.name!r}: replan_period must be positive [s], "
                             f"got {self.replan_period!r}")


#: The one list of back ends; :func:`register`, :func:`names`, :func:`get` and :func:`describe`
#: are its methods.
REGISTRY: Registry[Backend] = Registry("planner back end", Backend)
register, names, get, describe = (REGISTRY.register, REGISTRY.names, REGISTRY.get,
                                  REGISTRY.describe)


def check(name: str, where: str = "backend") -> str:
    """``name`` if it is a registered back end; a ValueError naming ``where`` otherwise."""
    if name not in REGISTRY:
        raise ValueError(f"{where}: unknown planner back end {name!r}; choose from "
                         f"{list(REGISTRY.names())}")
    return name


def make_solver(problem: MpcProblem, mpc: MpcParams):
    """The solver of back end ``mpc.backend`` for ``problem``."""
    return get(mpc.backend).make(problem, mpc)


def replan_period(name: str, period: float) -> float:
    """The period [s] back end ``name`` re-plans at in an experiment whose scenario says
    ``period``."""
    own = get(name).replan_period
    return period if own is None else own


# -- the project's back ends -------------------------------------------------------------------

def _ipopt(problem: MpcProblem, mpc: MpcParams):
    return problem  # the MathematicalProgram's own solve: Drake's IpoptSolver


def _sqp(problem: MpcProblem, mpc: MpcParams):
    from .sqp import SqpSolver
    return SqpSolver(problem, mpc.sqp_iterations, rti=False, qp=mpc.qp)


def _rti(problem: MpcProblem, mpc: MpcParams):
    from .sqp import SqpSolver
    return SqpSolver(problem, mpc.sqp_iterations, rti=True, qp=mpc.qp)


register(Backend("ipopt", "the paper's: the MathematicalProgram on Drake's Ipopt (L-BFGS), "
                          "warm-started", _ipopt))
register(Backend("sqp", "Gauss-Newton SQP, each QP on OSQP, up to mpc.sqp_iterations per "
                        "solve", _sqp))
register(Backend("rti", "the SQP's real-time iteration: one QP per solve, re-planning at "
                        "50 Hz", _rti, replan_period=0.02))


def with_backend(scenario, backend: str, duration: Optional[float] = None,
                 period: Optional[float] = None):
    """``scenario`` (a :class:`~drake_mlmpc.scenario.scenario.Scenario`) with the planner back end set, re-planning at ``period`` [s] or, with None, at the back end's period
    (:func:`~drake_mlmpc.planner.backends.replan_period`: RTI at 50 Hz) and, if given, the flight
    time [s]."""
    check(backend)
    mpc = replace(scenario.mpc, backend=backend,  # MpcParams checks the period
                  period=period if period is not None
                  else replan_period(backend, scenario.mpc.period))
    return replace(scenario, mpc=mpc, duration=duration or scenario.duration)
