"""The contraction-based adaptive controller (CBAC) of Theorem 1."""

from __future__ import annotations

from typing import Optional

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..ccm.metric import ContractionMetric
from ..model.dynamics import (euler_from_thrust_direction, reduced_input_matrix,
                              reduced_input_pseudoinverse, reduced_state, thrust_direction)
from ..learning.basis import DisturbanceBasis
from ..model.params import CbacParams, QuadrotorParams
from .attitude import ATTITUDE_COMMAND_SIZE


def feedback_gain(B: np.ndarray, M: np.ndarray, R: np.ndarray) -> np.ndarray:
    """K(x, x_d) = R^-1 B(x)^T M(x, x_d) (Theorem 1). R: the weight matrix, or its
    diagonal as a vector."""
    if R.ndim == 1:
        return (B.T @ M) / R[:, None]
    return np.linalg.solve(R, B.T @ M)


def cbac_control(x: np.ndarray, x_d: np.ndarray, u_d: np.ndarray, a_hat: np.ndarray,
                 phi_x: np.ndarray, phi_xd: np.ndarray, M: np.ndarray, R: np.ndarray,
                 params: QuadrotorParams, a_plan: Optional[np.ndarray] = None) -> np.ndarray:
    """u = u_d - K(x, x_d)(x - x_d) - B^dagger(x) (phi(x, x_r) - phi(x_d, x_r)) a_hat (Theorem 1).

    x, x_d: reduced states (9); u_d = [f_u, eta_u]; phi_x, phi_xd: the force basis (3 x h)
    at x and x_d; the difference enters the reduced dynamics as [0; (.)/m; 0].
    R: the weight (4 x 4), or its diagonal. ``a_plan``: the coefficients the plan was
    solved with, cancelling phi(x) a_hat - phi(x_d) a_plan instead (the residual of
    :func:`residual_force`); None: a_hat, Theorem 1's term.
    """
    B = reduced_input_matrix(x, params)
    K = feedback_gain(B, M, R)
    # phi_tilde a_hat lives in the velocity rows only: [0; (phi_x - phi_xd) a_hat / m; 0].
    force = residual_force(phi_x, phi_xd, a_hat, a_hat if a_plan is None else a_plan)
    matched = reduced_input_pseudoinverse(x, params)[:, 3:6] @ (force / params.mass)
    return np.asarray(u_d, dtype=float) - K @ (np.asarray(x) - np.asarray(x_d)) - matched


def residual_force(phi_x: np.ndarray, phi_xd: np.ndarray, a_hat: np.ndarray,
                   a_plan: np.ndarray) -> np.ndarray:
    """phi(x, x_r) a_hat(t) - phi(x_d, x_r) a_plan [N]: the learned force now, less the part
    the plan predicted at x_d with the coefficients it was solved with. a_plan = a_hat
    gives Theorem 1's phi_tilde a_hat; a_plan = 0 (a plan that predicted no learned
    force) the whole phi(x) a_hat. Written as Theorem 1's term plus what the estimate
    learned since the plan, (phi(x) - phi(x_d)) a_hat + phi(x_d)(a_hat - a_plan)."""
    return (phi_x - phi_xd) @ a_hat + phi_xd @ (np.asarray(a_hat) - np.asarray(a_plan))


def compensated_plan(x_d: np.ndarray, u_d: np.ndarray, force: np.ndarray,
                     params: QuadrotorParams):
    """The plan (x_d, u_d) with the whole estimated force taken out of its thrust vector,
    as Neural-Fly does (f_d = m a_d - f_hat): T = R(eta_d) e3 f_d - f_hat, realised as the
    thrust |T| and the attitude whose thrust axis is T with the plan's yaw. To first order
    the thrust changes by -r3 . f_hat, the matched cancellation B^dagger(x) f_hat of
    Theorem 1's form; the lateral part needs the tilt, which B^dagger cannot reach. T is kept above 1 % of the hover thrust vertically."""
    T = thrust_direction(np.asarray(x_d[6:9], dtype=float)) * float(u_d[0]) - np.asarray(force)
    T[2] = max(T[2], 1e-2 * params.hover_thrust)
    x_c = np.array(x_d, dtype=float)
    x_c[6:9] = euler_from_thrust_direction(T, float(x_d[8]))
    u_c = np.array(u_d, dtype=float)
    u_c[0] = float(np.linalg.norm(T))
    return x_c, u_c


class Cbac(LeafSystem):
    """Contraction-based adaptive controller at 100 Hz (Theorem 1) below a planner.

    Every ``period``: u = [f_u, eta_u] from :func:`cbac_control` with the metric M(x, x_d)
    (and K = R^-1 B^T M), the estimator's a_hat and the learned basis. What is cancelled
    is :func:`residual_force` phi(x) a_hat - phi(x_d) a_ref with a_ref = a_hat
    (``cbac.cancellation == "difference"``, Theorem 1), 0 ("whole") or the plan's a_plan
    ("residual"); it goes through B^dagger(x) in :func:`cbac_control` or through the
    plan's thrust vector (:func:`compensated_plan`), as ``cbac.route`` says. The output
    holds [f_u, eta + lead * eta_u, eta_u] for the geometric attitude loop until the
    next update (the reduced model's input is an Euler rate; the attitude loop
    realises it).

    .. pydrake_system::

        name: Cbac
        input_ports:
        - state
        - desired_state
        - desired_input
        - adaptation
        - surface_state (optional)
        - plan_adaptation (optional)
        output_ports:
        - attitude_command
        - control

    Ports:
        state (12): measured full state.
        desired_state (9), desired_input (4): the plan (x_d, u_d).
        adaptation (h): a_hat from the estimator.
        surface_state (6): x_r; unconnected: ground at rest.
        plan_adaptation (h): a_plan, the coefficients the plan was solved with (an
            MlMpc's ``plan_adaptation``), read by ``cancellation == "residual"``;
            unconnected: zero (a plan that predicted no learned force).
        attitude_command (7): [f_u, eta_c, eta_c_dot] for GeometricAttitudeController.
        control (4): the last u = [f_u, eta_u] (after clipping).
    """

    def __init__(self, metric: ContractionMetric, basis: DisturbanceBasis,
                 params: QuadrotorParams = QuadrotorParams(), cbac: CbacParams = CbacParams()):
        super().__init__()
        self._metric, self._basis, self._params, self._cbac = metric, basis, params, cbac
        self._R = np.asarray(metric.input_weight, dtype=float)  # diagonal of R
        self._state = self.DeclareVectorInputPort("state", 12)
        self._desired_state = self.DeclareVectorInputPort("desired_state", 9)
        self._desired_input = self.DeclareVectorInputPort("desired_input", 4)
        self._adaptation = self.DeclareVectorInputPort("adaptation", basis.h)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self._plan_adaptation = self.DeclareVectorInputPort("plan_adaptation", basis.h)
        hover = np.zeros(ATTITUDE_COMMAND_SIZE + 4)
        hover[0] = params.hover_thrust
        hover[ATTITUDE_COMMAND_SIZE] = params.hover_thrust
        self._index = self.DeclareDiscreteState(hover)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(cbac.period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "attitude_command", ATTITUDE_COMMAND_SIZE,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._index).get_value()[:7]),
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort(
            "control", 4,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._index).get_value()[7:]),
            prerequisites_of_calc={self.xd_ticket()})

    @property
    def cancellation(self) -> str:
        """What the controller cancels: "difference" (Theorem 1), "whole" or "residual"."""
        return self._cbac.cancellation

    def compute(self, x_full, x_d, u_d, a_hat, surface, a_plan=None) -> np.ndarray:
        """The clipped reduced input u for the given signals (``a_plan``: the plan's
        coefficients, for ``cancellation == "residual"``; None reads as zero)."""
        x = reduced_state(x_full)
        cancellation = self._cbac.cancellation
        # The coefficients the plan predicted phi(x_d) with: a_hat itself (Theorem 1),
        # none (a nominal plan, "whole"), or the plan's own ("residual").
        if cancellation == "whole":
            phi_x = self._basis.evaluate(x[None], surface)[0]
            phi_xd, a_ref = phi_x, np.zeros_like(a_hat)  # phi(x_d) enters with 0
        else:
            phi_x, phi_xd = self._basis.evaluate(np.vstack([x, x_d]), surface)
            a_ref = a_hat if cancellation == "difference" else (
                np.zeros_like(a_hat) if a_plan is None else a_plan)
        if self._cbac.route == "thrust":
            force = residual_force(phi_x, phi_xd, a_hat, a_ref)
            x_d, u_d = compensated_plan(x_d, u_d, force, self._params)
            a_ref, phi_xd = a_hat, phi_x  # nothing left for the matched term
        M = self._metric.metric(x, x_d, float(u_d[0]), self._params)
        u = cbac_control(x, x_d, u_d, a_hat, phi_x, phi_xd, M, self._R, self._params, a_ref)
        p = self._params
        u[0] = np.clip(u[0], p.min_thrust, p.max_thrust)
        u[1:] = np.clip(u[1:], -self._cbac.max_euler_rate, self._cbac.max_euler_rate)
        return u

    def _update(self, context, discrete_state) -> None:
        x = self._state.Eval(context)
        x_d = self._desired_state.Eval(context)
        u_d = self._desired_input.Eval(context)
        a = self._adaptation.Eval(context)
        s = self._surface.Eval(context) if self._surface.HasValue(context) else np.zeros(6)
        # Only the residual reads the plan's coefficients (unconnected: zero).
        residual = self._cbac.cancellation == "residual"
        a_plan = (self._plan_adaptation.Eval(context)
                  if residual and self._plan_adaptation.HasValue(context) else np.zeros_like(a))
        if not np.isfinite(np.concatenate((x, x_d, u_d, a, s, a_plan))).all():
            return  # keep the last command
        u = self.compute(x, x_d, u_d, a, s, a_plan)
        command = np.concatenate([[u[0]], x[6:9] + self._cbac.attitude_lead * u[1:], u[1:]])
        discrete_state.set_value(self._index, np.concatenate([command, u]))


class NominalEquivalentState(LeafSystem):
    """The state a disturbance-unaware planner should plan from when the controller below it
    cancels the whole learned force (``cancellation == "whole"``).

    That controller tilts the vehicle into the estimated force f_hat = phi(x, x_r) a_hat
    (:func:`compensated_plan`); a nominal planner that saw the tilted attitude would plan
    to undo it, and the compensation would be added again on top. The planner is given
    instead the attitude that produces the same net force without a disturbance: the
    thrust axis of R(eta) e3 f_u + f_hat, with the measured yaw (f_u: the applied thrust).

    .. pydrake_system::

        name: NominalEquivalentState
        input_ports:
        - state
        - adaptation
        - thrust_torque
        - surface_state (optional)
        output_ports:
        - nominal_state

    Ports:
        state (12): measured full state.
        adaptation (h): a_hat.
        thrust_torque (4): the applied [f_u, tau_u].
        surface_state (6): x_r; unconnected: ground at rest.
        nominal_state (12): the state with eta replaced.
    """

    def __init__(self, basis: DisturbanceBasis, params: QuadrotorParams = QuadrotorParams()):
        super().__init__()
        self._basis, self._params = basis, params
        self._state = self.DeclareVectorInputPort("state", 12)
        self._adaptation = self.DeclareVectorInputPort("adaptation", basis.h)
        self._thrust = self.DeclareVectorInputPort("thrust_torque", 4)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self.DeclareVectorOutputPort("nominal_state", 12, self._calc)

    def _calc(self, context, output) -> None:
        x = np.array(self._state.Eval(context), dtype=float)
        a = self._adaptation.Eval(context)
        s = self._surface.Eval(context) if self._surface.HasValue(context) else np.zeros(6)
        f_u = float(self._thrust.Eval(context)[0])
        if np.all(np.isfinite(a)) and np.all(np.isfinite(x)):
            force = self._basis.evaluate(reduced_state(x)[None], s)[0] @ a
            T = thrust_direction(x[6:9]) * f_u + force
            T[2] = max(T[2], 1e-2 * self._params.hover_thrust)
            x[6:9] = euler_from_thrust_direction(T, x[8])
        output.SetFromVector(x)
