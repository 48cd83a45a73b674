"""The online adaptive estimator of a(w): a_hat and P at 100 Hz."""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.adaptation import (kalman_predict, kalman_predict_with_rate, kalman_update,
                                measured_residual, tracking_term)
from ..model.actuators import inertial_acceleration
from ..model.dynamics import reduced_state, thrust_direction
from ..learning.basis import DisturbanceBasis
from ..model.params import EstimatorParams, QuadrotorParams
from .indi import lowpass_coefficients, lowpass_step

#: A contraction metric M(x, x_d) (9 x 9) for the tracking term of eq. (adapt_law).
Metric = Callable[[np.ndarray, np.ndarray], np.ndarray]


class AdaptiveEstimator(LeafSystem):
    """Adapts the last layer a_hat of f_d = phi(x, x_r) a online (Theorem 1, two-step Kalman form).

    Every ``period`` the measured residual over the last interval,
    y = m (v_k - v_{k-1}) / dt - (mean R(eta) e3 f_u - m g e3), updates a_hat and
    P (see :mod:`drake_mlmpc.model.adaptation`). With a ``metric`` and a connected
    ``desired_state`` the tracking term P (B B^dagger phi_tilde)^T M e is added;
    with a connected ``measured_force`` (an :class:`ImuForceMeasurement`'s: Neural-Fly's
    y = m a_IMU - f) that is y instead, with ``estimator.imu_process_noise`` and
    ``imu_measurement_noise`` as Q and R;
    without them it is left out. With ``estimator.rate_time_constant`` > 0 the filter
    runs on [a; a_dot] with a first-order model of a_dot
    (:func:`~drake_mlmpc.model.adaptation.kalman_predict_with_rate`) and outputs a_dot too.
    A sample with non-finite inputs, or an update that would make a_hat or P
    non-finite, is skipped and counted; a_hat and P keep their last good values.
    The filter starts at ``estimator.prior`` with P(0) = ``initial_covariance_scale``
    times the model's p_init, unless ``a_init`` / ``p_init`` are given.

    .. pydrake_system::

        name: AdaptiveEstimator
        input_ports:
        - state
        - thrust_torque
        - surface_state (optional)
        - desired_state (optional)
        - measured_force (optional)
        output_ports:
        - adaptation
        - covariance
        - adaptation_rate
        - disturbance_estimate
        - skipped_updates

    Ports:
        state (12): measured full state.
        thrust_torque (4): the applied input.
        surface_state (6): x_r, the surface under the vehicle; unconnected: ground at rest.
        desired_state (9): x_d for the tracking term; unconnected: no tracking term.
        measured_force (3): y measured directly [N]; unconnected: y from the state's
            velocity over the last period.
        adaptation (h): a_hat.
        covariance (h*h): P (of a_hat), row-major.
        adaptation_rate (h): a_dot_hat (zero without the rate model).
        disturbance_estimate (3): phi(x, x_r) a_hat [N] (direct feedthrough of state).
        skipped_updates (1): number of skipped samples.
    """

    def __init__(self, basis: DisturbanceBasis, params: QuadrotorParams = QuadrotorParams(),
                 estimator: EstimatorParams = EstimatorParams(), metric: Optional[Metric] = None,
                 a_init: Optional[np.ndarray] = None, p_init: Optional[np.ndarray] = None):
        super().__init__()
        self._basis, self._params, self._est, self._metric = basis, params, estimator, metric
        h = basis.h
        self._h = h
        prior = basis.a_init if estimator.prior == "trained" else np.zeros(h)
        a0 = np.array(prior if a_init is None else a_init, dtype=float)
        P0 = np.array(estimator.initial_covariance_scale * np.asarray(basis.p_init)
                      if p_init is None else p_init, dtype=float)
        if a0.shape != (h,):
            raise ValueError(f"a_init must have shape ({h},), got {a0.shape}")
        if P0.shape != (h, h) or not np.all(np.isfinite(P0)) or np.linalg.eigvalsh(
                0.5 * (P0 + P0.T)).min() <= 0:
            raise ValueError(f"p_init must be a symmetric positive-definite ({h}, {h}) matrix")
        self._Q = estimator.process_noise * np.eye(h)
        self._Q_imu = estimator.imu_process_noise * np.eye(h)
        self._Q_rate = estimator.rate_process_noise * np.eye(h)
        self._R = estimator.measurement_noise * np.eye(3)
        self._R_imu = estimator.imu_measurement_noise * np.eye(3)
        n = 2 * h if estimator.models_rate else h
        self._n = n
        # Discrete state: [s = a_hat (or a_hat, a_dot_hat) (n), P (n*n), v_prev (3),
        # thrust_vec_prev (3), have_prev, skipped].
        self._ia = slice(0, n)
        self._iP = slice(n, n + n * n)
        o = n + n * n
        self._iv, self._iT, self._iok, self._iskip = slice(o, o + 3), slice(o + 3, o + 6), o + 6, o + 7
        x0 = np.zeros(o + 8)
        x0[0:h] = a0
        P_full = np.zeros((n, n))
        P_full[:h, :h] = P0
        if estimator.models_rate:  # a_dot starts at its stationary spread
            P_full[h:, h:] = 0.5 * estimator.rate_process_noise * estimator.rate_time_constant \
                * np.eye(h)
        x0[self._iP] = P_full.ravel()
        self._xd_index = self.DeclareDiscreteState(x0)
        self._state = self.DeclareVectorInputPort("state", 12)
        self._thrust = self.DeclareVectorInputPort("thrust_torque", 4)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self._desired = self.DeclareVectorInputPort("desired_state", 9)
        self._force = self.DeclareVectorInputPort("measured_force", 3)
        self.DeclarePeriodicDiscreteUpdateEvent(estimator.period, 0.0, self._update)
        xd = {self.xd_ticket()}
        self.DeclareVectorOutputPort("adaptation", h, self._calc_a, prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("covariance", h * h, self._calc_P, prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("adaptation_rate", h, self._calc_rate,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "disturbance_estimate", 3, self._calc_force,
            prerequisites_of_calc={self.xd_ticket(), self._state.ticket(), self._surface.ticket(),
                                   self._desired.ticket()})
        self.DeclareVectorOutputPort("skipped_updates", 1, self._calc_skipped,
                                     prerequisites_of_calc=xd)

    @property
    def basis(self) -> DisturbanceBasis:
        return self._basis

    def _surface_value(self, context) -> np.ndarray:
        return self._surface.Eval(context) if self._surface.HasValue(context) else np.zeros(6)

    def _update(self, context, discrete_state) -> None:
        z = context.get_discrete_state(self._xd_index).get_value().copy()
        x = self._state.Eval(context)
        u = self._thrust.Eval(context)
        s = self._surface_value(context)
        x_d = self._desired.Eval(context) if self._desired.HasValue(context) else None
        direct = self._force.Eval(context) if self._force.HasValue(context) else None
        inputs = np.concatenate([x, u, s] + [v for v in (x_d, direct) if v is not None])
        if not np.all(np.isfinite(inputs)):
            z[self._iskip] += 1
            z[self._iok] = 0.0
            discrete_state.set_value(self._xd_index, z)
            return
        thrust_vec = thrust_direction(x[6:9]) * u[0]
        if z[self._iok] > 0 or direct is not None:
            dt = self._est.period
            if direct is None:
                y = measured_residual(x[3:6] - z[self._iv], dt,
                                      0.5 * (z[self._iT] + thrust_vec), self._params)
                Q, R = self._Q, self._R
            else:
                y, Q, R = direct, self._Q_imu, self._R_imu
            a, P = z[self._ia], z[self._iP].reshape(self._n, self._n)
            xr = reduced_state(x)
            use_tracking = self._metric is not None and x_d is not None
            phis = self._phis(xr, x_d if use_tracking else None, s)
            if self._est.models_rate:  # y = [phi 0] [a; a_dot]
                phis = np.concatenate([phis, np.zeros_like(phis)], axis=2)
                a_pred, P_pred = kalman_predict_with_rate(
                    a, P, self._est.sigma, self._est.rate_time_constant, Q, self._Q_rate, dt)
            else:
                a_pred, P_pred = kalman_predict(a, P, self._est.sigma, Q, dt)
            phi = phis[0]
            tracking = None
            if use_tracking:
                tracking = tracking_term(P_pred, phi, phis[1], xr, x_d, self._metric(xr, x_d),
                                         self._params)
            a_new, P_new = kalman_update(a_pred, P_pred, phi, y, R, dt, tracking)
            if np.all(np.isfinite(a_new)) and np.all(np.isfinite(P_new)):
                z[self._ia] = a_new
                z[self._iP] = P_new.ravel()
            else:
                z[self._iskip] += 1
        z[self._iv] = x[3:6]
        z[self._iT] = thrust_vec
        z[self._iok] = 1.0
        discrete_state.set_value(self._xd_index, z)

    def _calc_a(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(self._xd_index).get_value()[:self._h])

    def _calc_P(self, context, output: BasicVector) -> None:
        P = context.get_discrete_state(self._xd_index).get_value()[self._iP]
        output.SetFromVector(P.reshape(self._n, self._n)[:self._h, :self._h].ravel())

    def _calc_rate(self, context, output: BasicVector) -> None:
        z = context.get_discrete_state(self._xd_index).get_value()
        output.SetFromVector(z[self._h:2 * self._h] if self._n > self._h else np.zeros(self._h))

    def _phis(self, xr: np.ndarray, x_d: Optional[np.ndarray], s: np.ndarray) -> np.ndarray:
        """phi at [xr] or, for the tracking term, at [xr, x_d], in one batch (the batch the
        CBAC evaluates too, so the basis answers the second from its recent evaluations)."""
        return self._basis.evaluate(xr[None] if x_d is None else np.vstack([xr, x_d]), s)

    def _calc_force(self, context, output: BasicVector) -> None:
        a = context.get_discrete_state(self._xd_index).get_value()[:self._h]
        x = self._state.Eval(context)
        if not np.all(np.isfinite(x)):
            output.SetFromVector(np.full(3, np.nan))
            return
        x_d = None
        if self._metric is not None and self._desired.HasValue(context):
            x_d = self._desired.Eval(context)
            if not np.all(np.isfinite(x_d)):
                x_d = None
        # phi(x) a_hat, with phi(x) from the batch the update evaluated at this step.
        phi = self._phis(reduced_state(x), x_d, self._surface_value(context))[0]
        output.SetFromVector(phi @ a)

    def _calc_skipped(self, context, output: BasicVector) -> None:
        output.SetFromVector([context.get_discrete_state(self._xd_index).get_value()[self._iskip]])


class ImuForceMeasurement(LeafSystem):
    """The disturbance force as the IMU and the rotors measure it, y = m a_IMU - f
    (Neural-Fly's measurement; eq. D_i_dataset with the accelerometer's acceleration
    a_IMU = R(eta) f_IMU - g e3 in place of the differenced velocity), low-passed at the
    IMU's rate for the :class:`AdaptiveEstimator`'s ``measured_force``.

    .. pydrake_system::

        name: ImuForceMeasurement
        input_ports:
        - imu
        - applied
        - state
        output_ports:
        - measured_force

    Ports:
        imu (6): [specific force (body) [m/s^2], body rates [rad/s]].
        applied (4): the thrust and torque the rotors give [N, N m], undelayed; each IMU
            sample is paired with the thrust at its own instant.
        state (12): the state whose attitude rotates the body's force into the inertial
            frame (the estimator's own, late by the flight stack's delay: the force is
            then out of step by that delay times the turn rate).
        measured_force (3): the filtered y [N]. No direct feedthrough.

    In the body frame the measurement is exact at the sample, m f_IMU - f_u e3 (the IMU's
    noise, bias and the frame's vibration aside); each sample is low-passed (the
    Butterworth of ``cutoff`` that INDI's filter is) and the output is the filter's,
    starting at zero force. The filter is discrete state, updated every ``1 / rate``.
    """

    def __init__(self, params: QuadrotorParams, cutoff: float, rate: float):
        super().__init__()
        self._params = params
        self._b, self._a = lowpass_coefficients(cutoff, rate)
        self._imu = self.DeclareVectorInputPort("imu", 6)
        self._applied = self.DeclareVectorInputPort("applied", 4)
        self._state = self.DeclareVectorInputPort("state", 12)
        # [y (3), filter states (2 x 3), f_u at the IMU's last sample], at rest at zero force.
        start = np.zeros(10)
        start[9] = params.hover_thrust
        self.DeclareDiscreteState(start)
        self.DeclareInitializationDiscreteUpdateEvent(self._first_thrust)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate, 0.0, self._sample)
        self.DeclareVectorOutputPort("measured_force", 3, self._calc,
                                     prerequisites_of_calc={self.xd_ticket()})

    def _first_thrust(self, context, values) -> None:
        z = context.get_discrete_state(0).get_value().copy()
        z[9] = self._applied.Eval(context)[0]
        values.get_mutable_vector(0).SetFromVector(z)

    def _sample(self, context, values) -> None:
        """The IMU's output is the sample it took one period ago (its event and this one
        fall together), so it is paired with the thrust read then, not now."""
        x = self._state.Eval(context)
        f_imu = self._imu.Eval(context)[0:3]
        z = context.get_discrete_state(0).get_value().copy()
        f_u = z[9]
        z[9] = self._applied.Eval(context)[0]
        if np.all(np.isfinite(x)) and np.all(np.isfinite(f_imu)) and np.isfinite(f_u):
            y = measured_residual(inertial_acceleration(f_imu, x[6:9], self._params.gravity),
                                  1.0, thrust_direction(x[6:9]) * f_u, self._params)
            z[0:3], filt = lowpass_step(y, z[3:9].reshape(2, 3), self._b, self._a)
            z[3:9] = filt.ravel()
        values.get_mutable_vector(0).SetFromVector(z)  # a non-finite sample: y held

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(0).get_value()[0:3])
