"""Incremental nonlinear dynamic inversion (INDI) of the thrust vector: the position loop
the practitioners fly in wind (Smeur, de Croon & Chu, "Cascaded incremental nonlinear
dynamic inversion for MAV disturbance rejection", CEP 2018; Tal & Karaman, "Accurate
tracking of aggressive quadrotor trajectories using incremental nonlinear dynamic inversion
and differential flatness", IEEE TCST 2021).

The commanded thrust vector is the applied one plus the mass times the acceleration still
missing: T_c = T_f + m (a_des - a_f), with the measured acceleration a_f (the
accelerometer's specific force rotated to the inertial frame, less gravity) and the applied
thrust vector T_f passed through the same low-pass filter, so that the two are in step;
a_des is the plan's acceleration plus a PD on the position and velocity errors. Whatever
force the model lacks (wind, drag, a wrong mass) is in a_f and so is cancelled, without a
model of it.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.actuators import inertial_acceleration
from ..model.dynamics import E3, euler_from_thrust_direction, thrust_direction
from ..model.params import IndiParams, QuadrotorParams


def lowpass_coefficients(cutoff: float, rate: float):
    """(b (3,), a (3,)): a second-order Butterworth low-pass at ``cutoff`` [Hz] for samples
    at ``rate`` [Hz] (bilinear transform, as scipy.signal.butter gives it)."""
    from scipy.signal import butter
    if not cutoff < rate / 2:
        raise ValueError(f"the cutoff {cutoff:g} Hz must lie below half the rate {rate:g} Hz")
    b, a = butter(2, cutoff, fs=rate)
    return np.asarray(b, dtype=float), np.asarray(a, dtype=float)


def lowpass_step(x: np.ndarray, z: np.ndarray, b: np.ndarray, a: np.ndarray):
    """(y, z'): one sample of the filter per channel (direct form II transposed); ``z`` is
    (2, channels)."""
    y = b[0] * x + z[0]
    return y, np.stack([b[1] * x - a[1] * y + z[1], b[2] * x - a[2] * y])


def desired_acceleration(x: np.ndarray, x_d: np.ndarray, u_d: np.ndarray,
                         params: QuadrotorParams, k_p: float, k_d: float) -> np.ndarray:
    """a_des = a_plan + K_p (p_d - p) + K_d (v_d - v) [m/s^2], with the plan's acceleration
    a_plan = r3(eta_d) f_u / m - g e3 (the position loops' shared baseline)."""
    a_plan = thrust_direction(x_d[6:9]) * u_d[0] / params.mass - params.gravity * E3
    return a_plan + k_p * (x_d[0:3] - x[0:3]) + k_d * (x_d[3:6] - x[3:6])


def attitude_command(thrust_vector: np.ndarray, x_d: np.ndarray, u_d: np.ndarray) -> np.ndarray:
    """[|T|, eta_c, eta_d rates] (7): a thrust vector flown by the attitude loop, at the plan's
    yaw and with its Euler rates as the feed-forward."""
    eta_c = euler_from_thrust_direction(thrust_vector, x_d[8])
    return np.concatenate([[float(np.linalg.norm(thrust_vector))], eta_c, u_d[1:4]])


def indi_thrust_vector(applied_filtered: np.ndarray, acceleration_filtered: np.ndarray,
                       desired_acceleration: np.ndarray, mass: float) -> np.ndarray:
    """T_c = T_f + m (a_des - a_f) [N]: the increment of incremental nonlinear dynamic
    inversion on the thrust vector."""
    return applied_filtered + mass * (desired_acceleration - acceleration_filtered)


class IndiPositionController(LeafSystem):
    """The INDI position loop: tracks the plan (x_d, u_d) through the attitude loop's
    command, cancelling the unmodelled force it measures.

    .. pydrake_system::

        name: IndiPositionController
        input_ports:
        - state
        - desired_state
        - desired_input
        - imu
        - applied
        output_ports:
        - attitude_command

    Ports:
        state (12): the measured state.
        desired_state (9), desired_input (4): the plan's x_d = [p, v, eta] and u_d = [f_u,
            eta rates]; its acceleration is r3(eta_d) f_u / m - g e3.
        imu (6): [specific force (body) [m/s^2], body rates [rad/s]].
        applied (4): the thrust and torque being applied [N, N m] (the rotors' where they
            are measured, else the attitude loop's command).
        attitude_command (7): [f_u, ZYX eta_c, eta_c rates] for the attitude loop.

    The filtered acceleration and thrust vector (two Butterworth states per axis each) are
    discrete state, updated at ``rate``.
    """

    def __init__(self, params: QuadrotorParams, indi: IndiParams = IndiParams(),
                 rate: float = 200.0):
        super().__init__()
        self._params, self._indi = params, indi
        self._b, self._a = lowpass_coefficients(indi.cutoff, rate)
        self._state = self.DeclareVectorInputPort("state", 12)
        self._x_d = self.DeclareVectorInputPort("desired_state", 9)
        self._u_d = self.DeclareVectorInputPort("desired_input", 4)
        self._imu = self.DeclareVectorInputPort("imu", 6)
        self._applied = self.DeclareVectorInputPort("applied", 4)
        hover = params.mass * params.gravity
        # [a_f (3), T_f (3), filter states (2 x 6)], starting in hover at rest.
        start = np.zeros(18)
        start[5] = hover
        start[6:18] = self._rest(np.concatenate([np.zeros(3), hover * E3]))
        self.DeclareDiscreteState(start)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate, 0.0, self._filter)
        # The command reads the state, the plan and the filtered values, not the IMU or the
        # applied thrust (the filter samples those), so that it closes no algebraic loop
        # through the attitude loop.
        self.DeclareVectorOutputPort(
            "attitude_command", 7, self._command,
            prerequisites_of_calc={self._state.ticket(), self._x_d.ticket(), self._u_d.ticket(),
                                   self.xd_ticket()})

    def _rest(self, value: np.ndarray) -> np.ndarray:
        """The filter states (2 x channels, flattened) that hold a constant input ``value``
        (its output equal to it: the filter's gain at zero frequency is one)."""
        b, a = self._b, self._a
        return np.stack([value - b[0] * value, b[2] * value - a[2] * value]).ravel()

    def _filter(self, context, values) -> None:
        x = self._state.Eval(context)
        accel = inertial_acceleration(self._imu.Eval(context)[0:3], x[6:9], self._params.gravity)
        applied = thrust_direction(x[6:9]) * self._applied.Eval(context)[0]
        old = context.get_discrete_state(0).get_value()
        y, z = lowpass_step(np.concatenate([accel, applied]), old[6:18].reshape(2, 6),
                            self._b, self._a)
        values.get_mutable_vector(0).SetFromVector(np.concatenate([y, z.ravel()]))

    def _command(self, context, output: BasicVector) -> None:
        x, x_d, u_d = self._state.Eval(context), self._x_d.Eval(context), self._u_d.Eval(context)
        m, indi = self._params.mass, self._indi
        a_des = desired_acceleration(x, x_d, u_d, self._params, indi.k_p, indi.k_d)
        if indi.increment:
            filtered = context.get_discrete_state(0).get_value()
            T = indi_thrust_vector(filtered[3:6], filtered[0:3], a_des, m)
        else:
            T = m * (a_des + self._params.gravity * E3)
        output.SetFromVector(attitude_command(T, x_d, u_d))


class ReferenceFeedForward(LeafSystem):
    """The plan an INDI loop flies when it flies the reference itself: u_d = [m |a_r + g e3|,
    0, 0, 0] from the reference's acceleration, so that the loop's plan acceleration
    r3(eta_r) f_u / m - g e3 is a_r (eta_r is the flat attitude of the same a_r).

    .. pydrake_system::

        name: ReferenceFeedForward
        input_ports:
        - acceleration
        output_ports:
        - desired_input

    Ports:
        acceleration (3): the reference's a_r [m/s^2] (a reference system's port).
        desired_input (4): [f_u [N], 0, 0, 0].
    """

    def __init__(self, params: QuadrotorParams):
        super().__init__()
        self._params = params
        self._a = self.DeclareVectorInputPort("acceleration", 3)
        self.DeclareVectorOutputPort("desired_input", 4, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        thrust = self._params.mass * np.linalg.norm(self._a.Eval(context)
                                                    + self._params.gravity * E3)
        output.SetFromVector([thrust, 0.0, 0.0, 0.0])
