"""The nominal model-predictive planner as a LeafSystem."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from ..planner.backends import make_solver
from ..model.dynamics import reduced_state
from ..model.params import FaultParams, MpcParams, QuadrotorParams
from ..planner.problem import MpcProblem, Plan

#: Layout of the ``solver_stats`` output.
SOLVER_STATS = ("solves", "failures", "last_solve_time", "last_defect", "overruns")


@dataclass(frozen=True)
class PlannerState:
    """The planner's abstract state: the current plan and its solve counters.

    Fields:
        plan: the plan being flown.
        solves: solves attempted [-].
        failures: solves that failed or ran over ``max_solve_time``; the shifted
            previous plan was kept [-].
        last_solve_time: wall-clock time of the last solve [s].
        last_defect: dynamics defect of the last solve's iterate [-].
        pending: with a modelled computation delay, the plan being "computed",
            flown from ``pending_from`` [s] on; None when no solve is in flight.
        overruns: re-planning instants skipped because a solve was in flight [-].
        last_start: simulated time of the last solve [s].
    """

    plan: Plan
    solves: int = 0
    failures: int = 0
    last_solve_time: float = 0.0
    last_defect: float = 0.0
    pending: Optional[Plan] = None
    pending_from: float = 0.0
    overruns: int = 0
    last_start: float = -math.inf

    def __deepcopy__(self, memo) -> "PlannerState":
        # Immutable (frozen, and its plans are): Drake copies abstract state at every update.
        return self


class NominalMpc(LeafSystem):
    """Problem 2 of the paper without disturbance knowledge, re-solved every ``mpc.period``.

    The MathematicalProgram (:class:`~drake_mlmpc.planner.problem.MpcProblem`) is built
    once; a periodic unrestricted update (and one at initialization) solves it
    from the measured state with the back end of ``mpc.backend``
    (:func:`~drake_mlmpc.planner.backends.make_solver`: Ipopt, or the SQP of :mod:`drake_mlmpc.planner.sqp`), warm-started from the previous plan
    shifted to the current time, and stores the plan in abstract state. A
    failed or over-time solve keeps the previous plan, which the interpolating
    outputs fly on shifted in time, and counts a failure.

    .. pydrake_system::

        name: NominalMpc
        input_ports:
        - state
        - reference_horizon
        output_ports:
        - desired_state
        - desired_input
        - plan
        - plan_positions
        - plan_velocities
        - solver_stats

    Ports:
        state (12): measured full state (the planner uses [p, v, eta]).
        reference_horizon (9 (N+1)): x_r(t + k dt), k = 0..N.
        desired_state (9): x_d(t) interpolated from the plan.
        desired_input (4): u_d(t) = [f_u, eta_u] from the plan.
        plan (abstract :class:`~drake_mlmpc.planner.problem.Plan`): the current plan.
        plan_positions (1 + 3 (N+1)): [t_0, p_0, ..., p_N], the current plan's start time
            [s] and knot positions [m], for logging (the tube's calibration scores it).
        plan_velocities (3 (N+1)): [v_0, ..., v_N], the same plan's knot velocities [m/s]
            (with plan_positions, the path x_d(t) between knots: the tube's flown score).
        solver_stats (5): [solves, failures, last_solve_time [s], last_defect, overruns].

    The outputs depend only on time and the plan: no direct feedthrough.

    ``faults`` (:class:`~drake_mlmpc.model.params.FaultParams`) models a computation delay
    (``planner_delay``: a plan takes effect that long after the state it was solved
    from; re-planning instants while a solve is in flight are skipped and counted in
    ``overruns``) and injected solver failures (``fail_every``).
    """

    def __init__(self, params: QuadrotorParams = QuadrotorParams(),
                 mpc: MpcParams = MpcParams(), problem: Optional[MpcProblem] = None,
                 faults: FaultParams = FaultParams()):
        super().__init__()
        if not isinstance(faults, FaultParams):
            raise TypeError(f"faults must be FaultParams, got {type(faults).__name__}")
        self._params, self._mpc, self._faults = params, mpc, faults
        self._problem = problem if problem is not None else MpcProblem(params, mpc)
        self._solver = make_solver(self._problem, mpc)
        N = mpc.horizon
        self._state = self.DeclareVectorInputPort("state", 12)
        self._reference = self.DeclareVectorInputPort("reference_horizon", 9 * (N + 1))
        initial = PlannerState(Plan.hold(np.zeros(9), params, mpc))
        self._plan_index = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclareInitializationUnrestrictedUpdateEvent(self._replan)
        self.DeclarePeriodicUnrestrictedUpdateEvent(mpc.period, 0.0, self._replan)
        deps = {self.time_ticket(), self.abstract_state_ticket(self._plan_index)}
        self.DeclareVectorOutputPort("desired_state", 9, self._calc_desired_state,
                                     prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("desired_input", 4, self._calc_desired_input,
                                     prerequisites_of_calc=deps)
        self.DeclareAbstractOutputPort(
            "plan", lambda: AbstractValue.Make(initial.plan), self._calc_plan,
            prerequisites_of_calc={self.abstract_state_ticket(self._plan_index)})
        self.DeclareVectorOutputPort(
            "plan_positions", 1 + 3 * (N + 1), self._calc_plan_positions,
            prerequisites_of_calc={self.abstract_state_ticket(self._plan_index)})
        self.DeclareVectorOutputPort(
            "plan_velocities", 3 * (N + 1), self._calc_plan_velocities,
            prerequisites_of_calc={self.abstract_state_ticket(self._plan_index)})
        self.DeclareVectorOutputPort(
            "solver_stats", len(SOLVER_STATS), self._calc_stats,
            prerequisites_of_calc={self.abstract_state_ticket(self._plan_index)})

    @property
    def problem(self) -> MpcProblem:
        return self._problem

    @property
    def mpc_params(self) -> MpcParams:
        return self._mpc

    def planner_state(self, context) -> PlannerState:
        return context.get_abstract_state(self._plan_index).get_value()

    def _replan(self, context, state) -> None:
        t = context.get_time()
        previous: PlannerState = context.get_abstract_state(self._plan_index).get_value()
        if previous.solves > 0 and previous.last_start == t:
            return  # the initialization event already planned at this instant
        if previous.pending is not None and t >= previous.pending_from - 1e-9:
            previous = replace(previous, plan=previous.pending, pending=None)
        if previous.pending is not None:  # the last solve is still "running"
            state.get_mutable_abstract_state(self._plan_index).set_value(
                replace(previous, overruns=previous.overruns + 1))
            return
        x = reduced_state(self._state.Eval(context))
        reference = self._reference.Eval(context).reshape(-1, 9)
        first = previous.solves == 0
        if first:
            guess_x, guess_u = reference.copy(), None
        else:
            guess_x, guess_u = previous.plan.shifted(t, self._mpc)
        every = self._faults.fail_every
        injected = every > 0 and (previous.solves + 1) % every == 0
        start = time.perf_counter()
        ok, defect = False, float("inf")
        if not injected:
            try:
                self._before_solve(context, t)
                X, U, info = self._solver.solve(x, reference, guess_x, guess_u)
                ok, defect = info.success, info.defect
            except Exception:  # never raise inside a simulation
                ok, defect = False, float("inf")
        elapsed = time.perf_counter() - start
        ok = ok and elapsed <= self._mpc.max_solve_time
        counters = dict(solves=previous.solves + 1, last_solve_time=elapsed, last_defect=defect,
                        last_start=t)
        flown = previous.plan
        if first:  # nothing to fly yet: hover where we are (or at the reference)
            anchor = x if np.all(np.isfinite(x)) else reference[0]
            if not np.all(np.isfinite(anchor)):
                anchor = np.zeros(9)
            flown = Plan.hold(anchor, self._params, self._mpc, t)
        if ok:
            plan = Plan(t, self._mpc.time_step, X, U, self._plan_coefficients())
            if self._faults.planner_delay > 0:
                new = replace(previous, plan=flown, pending=plan,
                              pending_from=t + self._faults.planner_delay, **counters)
            else:
                new = replace(previous, plan=plan, **counters)
        else:
            new = replace(previous, plan=flown, failures=previous.failures + 1, **counters)
        state.get_mutable_abstract_state(self._plan_index).set_value(new)

    def _before_solve(self, context, t: float) -> None:
        """Hook to update the problem's parameters from inputs before a solve (none here)."""

    def _plan_coefficients(self) -> Optional[np.ndarray]:
        """The learned force's coefficients the last solve predicted with, (N, h), carried
        with its plan; None here (no learned force)."""
        return None

    def _calc_desired_state(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.planner_state(context).plan.state_at(context.get_time()))

    def _calc_desired_input(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.planner_state(context).plan.input_at(context.get_time()))

    def _calc_plan(self, context, output) -> None:
        output.set_value(self.planner_state(context).plan)

    def _calc_plan_positions(self, context, output: BasicVector) -> None:
        plan = self.planner_state(context).plan
        out = output.get_mutable_value()
        out[0] = plan.start_time
        out[1:] = plan.states[:, 0:3].ravel()

    def _calc_plan_velocities(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.planner_state(context).plan.states[:, 3:6].ravel())

    def _calc_stats(self, context, output: BasicVector) -> None:
        s = self.planner_state(context)
        output.SetFromVector([s.solves, s.failures, s.last_solve_time, s.last_defect, s.overruns])


class MlMpc(NominalMpc):
    """Problem 2 of the paper with the learned disturbance model: the meta-learning augmented MPC.

    The same problem as :class:`NominalMpc`, with phi(x, x_r) a_hat in the
    prediction (a_hat from the estimator, x_r the surface) and obstacles
    inflated by a tube e_bar(t_k, a_hat, P); NominalMpc is the case
    phi a_hat = 0, e_bar = 0.

    .. pydrake_system::

        name: MlMpc
        input_ports:
        - state
        - reference_horizon
        - adaptation
        - covariance
        - surface_state (optional)
        - adaptation_rate (optional)
        output_ports:
        - desired_state
        - desired_input
        - plan
        - plan_positions
        - plan_velocities
        - solver_stats
        - tube_margins
        - plan_adaptation

    Ports (beyond NominalMpc's):
        plan_adaptation (h): a_plan(t), the coefficients the current plan predicted the
            learned force with at time t (held over each step; zeros for a plan that
            predicted none, such as the first hold): what the controller below subtracts
            to cancel only what the plan did not predict (``cbac.cancellation ==
            "residual"``).
        tube_margins (N): the tube e_bar_k [m] that inflates the obstacles at knots 1..N,
            from the present a_hat and P (zeros without a tube or obstacles); for drawing.
        adaptation (h): a_hat; non-finite values keep the previous a_hat.
        covariance (h*h): P, for the tube.
        surface_state (6): x_r; unconnected: ground at rest.
        adaptation_rate (h): a_dot_hat of an estimator with a first-order model of a_dot;
            with ``rate_time_constant`` > 0 and this input connected, step k predicts with
            a(t_k) = a_hat + a_dot_hat tau (1 - exp(-t_k / tau)) at its midpoint t_k
            (:func:`~drake_mlmpc.model.adaptation.predicted_coefficients`); unconnected: a_hat
            throughout, the paper's planner.

    Args:
        basis: the learned basis phi.
        obstacles: :class:`~drake_mlmpc.planner.problem.Obstacle` s.
        tube: callable (offsets (N,) [s], a_hat, P) -> e_bar_k (N,), the margins
            that inflate the obstacles; None: no inflation.
        rate_time_constant: tau of the estimator's model of a_dot [s] (0: no rate).
    """

    def __init__(self, params: QuadrotorParams, mpc: MpcParams, basis, obstacles=(),
                 tube=None, faults: FaultParams = FaultParams(),
                 rate_time_constant: float = 0.0):
        from ..learning.basis import LearnedDisturbance
        disturbance = LearnedDisturbance(basis, np.array(basis.a_init, dtype=float), np.zeros(6))
        problem = MpcProblem(params, mpc, disturbance, obstacles)
        super().__init__(params, mpc, problem, faults)
        self._basis, self._tube = basis, tube
        h = basis.h
        self._adaptation = self.DeclareVectorInputPort("adaptation", h)
        self._covariance = self.DeclareVectorInputPort("covariance", h * h)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self._rate = self.DeclareVectorInputPort("adaptation_rate", h)
        self._tau = float(rate_time_constant)
        self._offsets = mpc.time_step * np.arange(1, mpc.horizon + 1)
        self.DeclareVectorOutputPort(
            "tube_margins", mpc.horizon, self._calc_tube_margins,
            prerequisites_of_calc={self._adaptation.ticket(), self._covariance.ticket()})
        self._midpoints = mpc.time_step * (np.arange(mpc.horizon) + 0.5)
        self.DeclareVectorOutputPort(
            "plan_adaptation", h,
            lambda c, o: o.SetFromVector(self.planner_state(c).plan.coefficients_at(
                c.get_time(), h)),
            prerequisites_of_calc={self.time_ticket(),
                                   self.abstract_state_ticket(self._plan_index)})

    def _plan_coefficients(self) -> np.ndarray:
        a = self._problem.disturbance.a
        return np.array(np.broadcast_to(a, (self._mpc.horizon, self._basis.h)))

    def _margins(self, context, a: np.ndarray) -> Optional[np.ndarray]:
        """The tube e_bar_k (N) at a_hat = ``a`` and the input P; None without a tube or
        obstacles."""
        if self._tube is None or not self._problem.obstacles:
            return None
        h = self._basis.h
        P = self._covariance.Eval(context).reshape(h, h)
        return np.maximum(np.asarray(self._tube(self._offsets, a, P), dtype=float), 0.0)

    def _calc_tube_margins(self, context, output: BasicVector) -> None:
        a = self._adaptation.Eval(context)
        margins = self._margins(context, a) if np.all(np.isfinite(a)) else None
        ok = margins is not None and np.all(np.isfinite(margins))
        output.SetFromVector(margins if ok else np.zeros(self._mpc.horizon))

    def _before_solve(self, context, t: float) -> None:
        from ..model.adaptation import predicted_coefficients
        disturbance = self._problem.disturbance
        a = self._adaptation.Eval(context)
        if np.all(np.isfinite(a)):
            disturbance.a = np.array(a)
            if self._tau > 0 and self._rate.HasValue(context):
                rate = self._rate.Eval(context)
                if np.all(np.isfinite(rate)):
                    disturbance.a = predicted_coefficients(a, rate, self._tau, self._midpoints)
        a_now = disturbance.a if disturbance.a.ndim == 1 else disturbance.a[0]
        if self._surface.HasValue(context):
            s = self._surface.Eval(context)
            if np.all(np.isfinite(s)):
                self._problem.disturbance.surface = np.array(s)
        margins = self._margins(context, a_now)
        if margins is not None:
            self._problem.set_obstacle_margins(margins)
