"""L1 adaptive augmentation of the geometric controller's position loop (after Wu et al.,
"L1Quad: L1 adaptive augmentation of geometric control for agile quadrotors with
performance guarantees", and Hovakimyan & Cao, "L1 Adaptive Control Theory", SIAM 2010;
written from the papers).

A state predictor of the translational dynamics, m v_hat_dot = T_applied - m g e3 + sigma_hat
+ m A_s (v_hat - v) with A_s = -a I; the piecewise-constant adaptation law, sigma_hat =
-m Phi(T_s)^-1 e^(A_s T_s) (v_hat - v), Phi(T_s) = A_s^-1 (e^(A_s T_s) - I), at each sample;
and a low-pass filter C(s) whose output the thrust vector cancels: T_c = m (a_des + g e3)
- C(s) sigma_hat, with a_des the plan's acceleration plus a PD.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.dynamics import E3, thrust_direction
from ..model.params import L1Params, QuadrotorParams
from .indi import attitude_command, desired_acceleration


def l1_adaptation(velocity_error: np.ndarray, mass: float, pole: float,
                  period: float) -> np.ndarray:
    """sigma_hat = -m Phi(T_s)^-1 e^(A_s T_s) v_tilde for A_s = -a I: the piecewise-constant
    adaptation law, -m a e^(-a T_s) / (1 - e^(-a T_s)) v_tilde [N]."""
    decay = math.exp(-pole * period)
    return -mass * pole * decay / (1.0 - decay) * np.asarray(velocity_error, dtype=float)


class L1PositionController(LeafSystem):
    """The baseline position loop (the plan's acceleration plus a PD, flown as a thrust
    vector) with L1 adaptive augmentation.

    .. pydrake_system::

        name: L1PositionController
        input_ports:
        - state
        - desired_state
        - desired_input
        - applied
        output_ports:
        - attitude_command

    Ports:
        state (12): the measured state.
        desired_state (9), desired_input (4): the plan's x_d and u_d (its acceleration is
            r3(eta_d) f_u / m - g e3).
        applied (4): the thrust and torque being applied [N, N m].
        attitude_command (7): [f_u, ZYX eta_c, eta_c rates] for the attitude loop.

    The predictor's v_hat, the adapted sigma_hat and the filtered force are discrete state,
    updated every T_s = 1 / ``l1.rate``.
    """

    def __init__(self, params: QuadrotorParams, l1: L1Params = L1Params()):
        super().__init__()
        self._params, self._l1 = params, l1
        self._period = 1.0 / l1.rate
        self._state = self.DeclareVectorInputPort("state", 12)
        self._x_d = self.DeclareVectorInputPort("desired_state", 9)
        self._u_d = self.DeclareVectorInputPort("desired_input", 4)
        self._applied = self.DeclareVectorInputPort("applied", 4)
        self.DeclareDiscreteState(9)  # [v_hat, sigma_hat, filtered sigma]
        self.DeclareInitializationDiscreteUpdateEvent(self._start)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._adapt)
        self.DeclareVectorOutputPort(
            "attitude_command", 7, self._command,
            prerequisites_of_calc={self._state.ticket(), self._x_d.ticket(), self._u_d.ticket(),
                                   self.xd_ticket()})

    def _start(self, context, values) -> None:
        """The predictor starts on the measured velocity, with nothing adapted."""
        values.get_mutable_vector(0).SetFromVector(np.concatenate(
            [self._state.Eval(context)[3:6], np.zeros(6)]))

    def _adapt(self, context, values) -> None:
        l1, dt, m, g = self._l1, self._period, self._params.mass, self._params.gravity
        x = self._state.Eval(context)
        old = context.get_discrete_state(0).get_value()
        v_hat, filtered = old[0:3], old[6:9]
        error = v_hat - x[3:6]
        sigma = l1_adaptation(error, m, l1.predictor_pole, dt)
        applied = thrust_direction(x[6:9]) * self._applied.Eval(context)[0]
        v_hat = v_hat + dt * ((applied + sigma) / m - g * E3 - l1.predictor_pole * error)
        filtered = filtered + (1.0 - math.exp(-2.0 * math.pi * l1.cutoff * dt)) * (sigma - filtered)
        values.get_mutable_vector(0).SetFromVector(np.concatenate([v_hat, sigma, filtered]))

    def _command(self, context, output: BasicVector) -> None:
        x, x_d, u_d = self._state.Eval(context), self._x_d.Eval(context), self._u_d.Eval(context)
        l1 = self._l1
        a_des = desired_acceleration(x, x_d, u_d, self._params, l1.k_p, l1.k_d)
        T = self._params.mass * (a_des + self._params.gravity * E3)
        if l1.adaptation:
            T = T - context.get_discrete_state(0).get_value()[6:9]
        output.SetFromVector(attitude_command(T, x_d, u_d))
