"""The 12-state quadrotor plant."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.dynamics import FULL_INPUT_SIZE, FULL_STATE_SIZE, full_dynamics
from ..model.params import QuadrotorParams, check_vector


class QuadrotorPlant(LeafSystem):
    """Rigid-body quadrotor of eq. (system): 12 continuous states x = [p, v, eta, omega].

    .. pydrake_system::

        name: QuadrotorPlant
        input_ports:
        - thrust_torque
        - disturbance_force (optional)
        output_ports:
        - state

    Ports:
        thrust_torque (4): collective thrust f_u [N] and body torque tau_u [N m].
        disturbance_force (3): inertial disturbance force f_dist [N]; read as
            zero when unconnected.
        state (12): the continuous state. No direct feedthrough.
    """

    def __init__(self, params: QuadrotorParams = QuadrotorParams()):
        super().__init__()
        if not isinstance(params, QuadrotorParams):
            raise TypeError(f"params must be QuadrotorParams, got {type(params).__name__}")
        self._params = params
        self.DeclareContinuousState(FULL_STATE_SIZE)
        self._thrust_torque = self.DeclareVectorInputPort("thrust_torque", FULL_INPUT_SIZE)
        self._disturbance = self.DeclareVectorInputPort("disturbance_force", 3)
        self.DeclareVectorOutputPort(
            "state", FULL_STATE_SIZE, self._calc_state,
            prerequisites_of_calc={self.xc_ticket()})

    @property
    def params(self) -> QuadrotorParams:
        return self._params

    def set_initial_state(self, context, x0) -> None:
        """Sets the plant's state in ``context``; rejects wrong sizes and non-finite values."""
        x0 = check_vector("initial state", x0, FULL_STATE_SIZE)
        context.SetContinuousState(x0)

    def _calc_state(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        x = context.get_continuous_state_vector().CopyToVector()
        u = self._thrust_torque.Eval(context)
        if self._disturbance.HasValue(context):
            f_dist = self._disturbance.Eval(context)
        else:
            f_dist = np.zeros(3)
        derivatives.get_mutable_vector().SetFromVector(full_dynamics(x, u, f_dist, self._params))
