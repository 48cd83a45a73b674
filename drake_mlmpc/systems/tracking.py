"""Position feedback that turns a planned (x_d, u_d) into an attitude command."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.dynamics import E3, euler_from_thrust_direction, thrust_direction
from ..model.params import QuadrotorParams, TrackingGains
from .attitude import ATTITUDE_COMMAND_SIZE


def thrust_attitude_from_acceleration(a_cmd: np.ndarray, yaw: float, current_b3: np.ndarray,
                                      params: QuadrotorParams, max_tilt: float):
    """Thrust and attitude that realise the inertial acceleration ``a_cmd`` (after Lee et al. 2010, sec. IV).

    The thrust vector is F = m (a_cmd + g e3), its direction tilted at most
    ``max_tilt`` from vertical. The commanded attitude has the thrust axis
    F/|F| and exactly the commanded ZYX yaw (Lee et al. instead project a
    heading vector, which changes the Euler yaw when the tilt is off the
    heading). The thrust is F projected on the current body z axis
    ``current_b3``. Returns (f_u [N], eta_c [rad]).
    """
    F = params.mass * (np.asarray(a_cmd, dtype=float) + params.gravity * E3)
    horizontal = np.hypot(F[0], F[1])
    F[2] = max(F[2], 1e-3 * params.hover_thrust)
    limit = np.tan(max_tilt) * F[2]
    if horizontal > limit:
        F[0:2] *= limit / horizontal
    f_u = float(F @ current_b3)
    return f_u, euler_from_thrust_direction(F, yaw)


def integrate_position_error(integral: np.ndarray, error: np.ndarray, dt: float,
                             gains: TrackingGains) -> np.ndarray:
    """One step of the PID's integrator with anti-windup by clamping:
    z <- clip(z + dt e, -a_max / k_i, a_max / k_i) per axis with k_i > 0 (0 elsewhere), so
    that k_i z never commands more than ``max_integral_acceleration``."""
    k_i = np.asarray(gains.k_integral)
    limit = np.divide(gains.max_integral_acceleration, k_i, out=np.zeros(3), where=k_i > 0)
    return np.clip(np.asarray(integral) + dt * np.asarray(error), -limit, limit)


class TrackingController(LeafSystem):
    """Plain tracking feedback of the nominal configuration: position PD (or PID) around the plan.

    The planned input gives the feed-forward acceleration
    a_d = R(eta_d) e3 f_d / m - g e3; the command is
    a_cmd = a_d + K_p (p_d - p) + K_v (v_d - v) [+ K_i z], realised by a thrust along the
    current body axis and a commanded attitude whose thrust axis is
    a_cmd + g e3 (Lee et al. 2010); the planned Euler rates pass through as the
    rate feed-forward. With the default gains there is no integral action: a persistent
    disturbance leaves a steady error, the gap the adaptive controller closes. With
    ``gains.k_integral`` > 0 (the ``nominal-pid`` configuration) z = integral of
    (p_r - p) dt, the error to the reference, updated every ``gains.integral_period`` and
    clamped for anti-windup (:func:`integrate_position_error`), is discrete state. It
    integrates the error to the reference, not to the plan: a planner that re-plans from
    the measured state starts every plan where the vehicle is, so the error to the plan
    never accumulates (measured: no change at all). Without a connected ``reference``
    the error to the plan is integrated.

    .. pydrake_system::

        name: TrackingController
        input_ports:
        - state
        - desired_state
        - desired_input
        - reference (optional)
        output_ports:
        - attitude_command

    Ports:
        state (12): measured full state.
        desired_state (9): planned reduced state [p_d, v_d, eta_d].
        desired_input (4): planned reduced input [f_d, eta_u].
        reference (9): the reference x_r(t) the integrator drives the error to.
        attitude_command (7): [f_u, eta_c, eta_c_dot] for
            :class:`GeometricAttitudeController`.
    """

    def __init__(self, params: QuadrotorParams = QuadrotorParams(),
                 gains: TrackingGains = TrackingGains()):
        super().__init__()
        self._params, self._gains = params, gains
        self._state = self.DeclareVectorInputPort("state", 12)
        self._desired_state = self.DeclareVectorInputPort("desired_state", 9)
        self._desired_input = self.DeclareVectorInputPort("desired_input", 4)
        self._reference = self.DeclareVectorInputPort("reference", 9)
        self._integral = None
        if gains.has_integral:
            self._integral = self.DeclareDiscreteState(3)
            self.DeclarePeriodicDiscreteUpdateEvent(gains.integral_period, 0.0, self._integrate)
        self.DeclareVectorOutputPort("attitude_command", ATTITUDE_COMMAND_SIZE, self._calc)

    @property
    def gains(self) -> TrackingGains:
        return self._gains

    def _integrate(self, context, discrete_state) -> None:
        x = self._state.Eval(context)
        target = (self._reference if self._reference.HasValue(context)
                  else self._desired_state).Eval(context)
        z = context.get_discrete_state(self._integral).get_value()
        e = target[0:3] - x[0:3]
        if np.all(np.isfinite(e)):
            discrete_state.set_value(self._integral, integrate_position_error(
                z, e, self._gains.integral_period, self._gains))

    def _calc(self, context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        x_d = self._desired_state.Eval(context)
        u_d = self._desired_input.Eval(context)
        p = self._params
        a_ff = thrust_direction(x_d[6:9]) * u_d[0] / p.mass - p.gravity * E3
        a_cmd = (a_ff + np.asarray(self._gains.k_position) * (x_d[0:3] - x[0:3])
                 + np.asarray(self._gains.k_velocity) * (x_d[3:6] - x[3:6]))
        if self._integral is not None:
            a_cmd = a_cmd + np.asarray(self._gains.k_integral) * \
                context.get_discrete_state(self._integral).get_value()
        f_u, eta_c = thrust_attitude_from_acceleration(
            a_cmd, x_d[8], thrust_direction(x[6:9]), p, self._gains.max_tilt)
        output.SetFromVector(np.concatenate([[f_u], eta_c, u_d[1:4]]))
