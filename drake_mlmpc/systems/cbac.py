"""The contraction-based adaptive controller (CBAC) of Theorem 1."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..ccm.metric import ContractionMetric
from ..dynamics import reduced_input_matrix, reduced_input_pseudoinverse, reduced_state
from ..learning.basis import DisturbanceBasis
from ..params import CbacParams, QuadrotorParams
from .attitude import ATTITUDE_COMMAND_SIZE


def feedback_gain(B: np.ndarray, M: np.ndarray, R: np.ndarray) -> np.ndarray:
    """K(x, x_d) = R^-1 B(x)^T M(x, x_d) (Theorem 1). R: the weight matrix, or its
    diagonal as a vector."""
    if R.ndim == 1:
        return (B.T @ M) / R[:, None]
    return np.linalg.solve(R, B.T @ M)


def cbac_control(x: np.ndarray, x_d: np.ndarray, u_d: np.ndarray, a_hat: np.ndarray,
                 phi_x: np.ndarray, phi_xd: np.ndarray, M: np.ndarray, R: np.ndarray,
                 params: QuadrotorParams) -> np.ndarray:
    """u = u_d - K(x, x_d)(x - x_d) - B^dagger(x) (phi(x, x_r) - phi(x_d, x_r)) a_hat (Theorem 1).

    x, x_d: reduced states (9); u_d = [f_u, eta_u]; phi_x, phi_xd: the force basis (3 x h)
    at x and x_d; the difference enters the reduced dynamics as [0; (.)/m; 0].
    R: the weight (4 x 4), or its diagonal.
    """
    B = reduced_input_matrix(x, params)
    K = feedback_gain(B, M, R)
    # phi_tilde a_hat lives in the velocity rows only: [0; (phi_x - phi_xd) a_hat / m; 0].
    matched = reduced_input_pseudoinverse(x, params)[:, 3:6] @ ((phi_x - phi_xd) @ a_hat
                                                                 / params.mass)
    return np.asarray(u_d, dtype=float) - K @ (np.asarray(x) - np.asarray(x_d)) - matched


class Cbac(LeafSystem):
    """Contraction-based adaptive controller at 100 Hz (Theorem 1) below a planner.

    Every ``period``: u = [f_u, eta_u] from :func:`cbac_control` with the metric M(x, x_d)
    (and K = R^-1 B^T M), the estimator's a_hat and the learned basis; the output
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
        output_ports:
        - attitude_command
        - control

    Ports:
        state (12): measured full state.
        desired_state (9), desired_input (4): the plan (x_d, u_d).
        adaptation (h): a_hat from the estimator.
        surface_state (6): x_r; unconnected: ground at rest.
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

    def compute(self, x_full, x_d, u_d, a_hat, surface) -> np.ndarray:
        """The clipped reduced input u for the given signals."""
        x = reduced_state(x_full)
        phi = self._basis.evaluate(np.vstack([x, x_d]), surface)
        M = self._metric.metric(x, x_d, float(u_d[0]), self._params)
        u = cbac_control(x, x_d, u_d, a_hat, phi[0], phi[1], M, self._R, self._params)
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
        if not all(np.all(np.isfinite(v)) for v in (x, x_d, u_d, a, s)):
            return  # keep the last command
        u = self.compute(x, x_d, u_d, a, s)
        command = np.concatenate([[u[0]], x[6:9] + self._cbac.attitude_lead * u[1:], u[1:]])
        discrete_state.set_value(self._index, np.concatenate([command, u]))
