"""Wind and ground-effect disturbance source."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..disturbances import crosswind_drag_force, ground_effect_force, wind_velocity
from ..params import AeroParams, GroundEffectParams, QuadrotorParams, WindProfile


class WindGroundEffectSource(LeafSystem):
    """The disturbance force on the vehicle: crosswind drag plus Cheeseman-Bennett ground effect.

    .. pydrake_system::

        name: WindGroundEffectSource
        input_ports:
        - state
        - thrust_torque
        - surface_state (optional)
        output_ports:
        - disturbance_force
        - wind_velocity

    Ports:
        state (12): the vehicle's true state.
        thrust_torque (4): the thrust actually applied; the ground effect scales
            it (T_IGE - T_OGE), so it must reach this system. Direct feedthrough.
        surface_state (6): position [m] and velocity [m/s] of the surface under
            the vehicle; unconnected: the ground plane z = 0 at rest.
        disturbance_force (3): inertial force f_dist [N].
        wind_velocity (3): the wind w(t) [m/s] (for logging; never an input of
            the controllers).
    """

    def __init__(self, params: QuadrotorParams = QuadrotorParams(),
                 wind: WindProfile = WindProfile(),
                 aero: AeroParams = AeroParams(),
                 ground_effect: GroundEffectParams = GroundEffectParams()):
        super().__init__()
        for name, value, cls in (("params", params, QuadrotorParams), ("wind", wind, WindProfile),
                                 ("aero", aero, AeroParams),
                                 ("ground_effect", ground_effect, GroundEffectParams)):
            if not isinstance(value, cls):
                raise TypeError(f"{name} must be {cls.__name__}, got {type(value).__name__}")
        if ground_effect.min_height <= params.rotor_radius / 4:
            raise ValueError(
                f"ground_effect.min_height ({ground_effect.min_height!r} m) must exceed "
                f"rotor_radius/4 = {params.rotor_radius / 4:.4f} m, where the "
                "Cheeseman-Bennett ratio diverges")
        self._params, self._wind, self._aero, self._ground = params, wind, aero, ground_effect
        self._state = self.DeclareVectorInputPort("state", 12)
        self._thrust = self.DeclareVectorInputPort("thrust_torque", 4)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self.DeclareVectorOutputPort("disturbance_force", 3, self._calc_force)
        self.DeclareVectorOutputPort("wind_velocity", 3, self._calc_wind,
                                     prerequisites_of_calc={self.time_ticket()})

    @property
    def wind(self) -> WindProfile:
        return self._wind

    def _calc_wind(self, context, output: BasicVector) -> None:
        output.SetFromVector(wind_velocity(self._wind, context.get_time()))

    def _calc_force(self, context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        thrust = self._thrust.Eval(context)[0]
        surface = self._surface.Eval(context) if self._surface.HasValue(context) else np.zeros(6)
        w = wind_velocity(self._wind, context.get_time())
        force = crosswind_drag_force(x[3:6], x[6:9], w, self._aero)
        force = force + ground_effect_force(x[0:3], x[6:9], thrust, surface[0:3],
                                            self._params, self._ground)
        output.SetFromVector(force)
