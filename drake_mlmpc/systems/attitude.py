"""Geometric attitude controller on SO(3) (Lee, Leok and McClamroch, 2010)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from ..model.dynamics import cross3, euler_rate_matrix_inverse, rotation, vee
from ..model.params import AttitudeGains, QuadrotorParams

#: Layout of the attitude command: [f_u, roll, pitch, yaw, roll_rate, pitch_rate, yaw_rate].
ATTITUDE_COMMAND_SIZE = 7


def attitude_control_torque(R: np.ndarray, omega: np.ndarray, R_c: np.ndarray,
                            omega_c: np.ndarray, params: QuadrotorParams,
                            gains: AttitudeGains) -> np.ndarray:
    """Lee et al. (2010) attitude tracking torque (their eq. 11, with a zero commanded angular acceleration).

    e_R = 1/2 vee(R_c^T R - R^T R_c), e_W = omega - R^T R_c omega_c,
    tau = -k_R e_R - k_W e_W + omega x J omega - J (omega^ R^T R_c omega_c).
    The gyroscopic term cancels the plant's J omega x omega of eq. (system).
    """
    J = params.inertia_matrix
    S = R_c.T @ R  # R^T R_c = S^T: one product serves both terms
    e_R = 0.5 * vee(S - S.T)
    omega_c_body = S.T @ omega_c
    e_W = omega - omega_c_body
    return (-np.asarray(gains.k_rotation) * e_R - np.asarray(gains.k_rate) * e_W
            + cross3(omega, J @ omega) - J @ cross3(omega, omega_c_body))


class GeometricAttitudeController(LeafSystem):
    """Tracks a commanded thrust and attitude with the SO(3) controller of Lee et al. (2010).

    .. pydrake_system::

        name: GeometricAttitudeController
        input_ports:
        - state
        - attitude_command
        output_ports:
        - thrust_torque
        - saturated

    Ports:
        state (12): measured full state.
        attitude_command (7): [f_u [N], eta_c [rad], eta_c_dot [rad/s]]: the
            collective thrust, the commanded ZYX Euler angles and their rates
            (the reduced model's input eta_u serves as eta_c_dot).
        thrust_torque (4): [f_u, tau_u], clipped to the actuator limits of
            :class:`QuadrotorParams`.
        saturated (1): 1 while the clipping is active (thrust or any torque), else 0.
    """

    def __init__(self, params: QuadrotorParams = QuadrotorParams(),
                 gains: AttitudeGains = AttitudeGains()):
        super().__init__()
        self._params, self._gains = params, gains
        self._max_torque = np.asarray(params.max_torque, dtype=float)
        self._state = self.DeclareVectorInputPort("state", 12)
        self._command = self.DeclareVectorInputPort("attitude_command", ATTITUDE_COMMAND_SIZE)
        # Both outputs come from one computation, cached: [f_u, tau_u (3), saturated].
        self._result = self.DeclareCacheEntry(
            "clipped thrust, torque and saturation flag",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(5)),
                          calc=self._calc_result),
            {self._state.ticket(), self._command.ticket()})
        self.DeclareVectorOutputPort("thrust_torque", 4, self._calc,
                                     prerequisites_of_calc={self._result.ticket()})
        self.DeclareVectorOutputPort("saturated", 1, self._calc_saturated,
                                     prerequisites_of_calc={self._result.ticket()})

    def _calc_result(self, context, value) -> None:
        value.set_value(self._clipped_output(context))

    def _clipped_output(self, context) -> np.ndarray:
        """[the clipped f_u, tau_u, 1 if anything was clipped else 0]."""
        x = self._state.Eval(context)
        cmd = self._command.Eval(context)
        R = rotation(x[6:9])
        R_c = rotation(cmd[1:4])
        omega_c = euler_rate_matrix_inverse(cmd[1:4]) @ cmd[4:7]
        tau = attitude_control_torque(R, x[9:12], R_c, omega_c, self._params, self._gains)
        p = self._params
        out = np.empty(5)
        out[0] = min(max(float(cmd[0]), p.min_thrust), p.max_thrust)
        np.clip(tau, -self._max_torque, self._max_torque, out=out[1:4])
        out[4] = 1.0 if out[0] != cmd[0] or (out[1:4] != tau).any() else 0.0
        return out

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._result.Eval(context)[:4])

    def _calc_saturated(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._result.Eval(context)[4])
