"""The disturbance source: the simulated truth that pushes the vehicle, and its port contract.

Every configuration's diagram has one system named "disturbance" between the plant's
state and its ``disturbance_force`` input: the source of the scenario's truth
(``Scenario.truth.kind``, a name of :mod:`drake_mlmpc.scenario.truths` or a user's factory by import
path), whose built-in ones are :class:`WindGroundEffectSource`; a builder's
``disturbance`` argument (a callable ``scenario -> LeafSystem``) puts any other in its place. The contract such a system
meets (checked by :func:`check_disturbance_source` when the diagram is built):

Inputs:
    state (12, required): the vehicle's true state x = [p, v, eta, omega].
    thrust_torque (4, optional): the applied [f_u, tau_u] (e.g. for ground effect,
        which scales the thrust). Connected when the system declares it.
    surface_state (6, optional): position [m] and velocity [m/s] of the surface under
        the vehicle (the landing platform); connected in landing scenarios when the
        system declares it; unconnected, read it as the ground z = 0 at rest.
Outputs:
    disturbance_force (3): the inertial force f_dist on the vehicle [N]. It is logged
        (``BuiltDiagram.force_logger``) and never reaches a controller.
Any other port it declares is left unconnected (an extra output, e.g. the wind for
logging, is fine; an extra input must be optional to the system).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem, System

#: The ports of the disturbance-source contract: name -> (size, required).
DISTURBANCE_INPUTS = {"state": (12, True), "thrust_torque": (4, False), "surface_state": (6, False)}
DISTURBANCE_OUTPUT = ("disturbance_force", 3)


def check_disturbance_source(system) -> None:
    """Raises TypeError/ValueError naming the port if ``system`` does not meet the contract
    of this module's docstring."""
    if not isinstance(system, System):
        raise TypeError(f"a disturbance source must be a Drake System, got "
                        f"{type(system).__name__}: {system!r}")
    label = f"disturbance source {type(system).__name__}"
    for name, (size, required) in DISTURBANCE_INPUTS.items():
        if not system.HasInputPort(name):
            if required:
                raise ValueError(f"{label} has no input port {name!r} (size {size})")
            continue
        port = system.GetInputPort(name)
        if port.size() != size:
            raise ValueError(f"{label}: input port {name!r} has size {port.size()}, "
                             f"expected {size}")
    name, size = DISTURBANCE_OUTPUT
    if not system.HasOutputPort(name):
        raise ValueError(f"{label} has no output port {name!r} (size {size})")
    if system.GetOutputPort(name).size() != size:
        raise ValueError(f"{label}: output port {name!r} has size "
                         f"{system.GetOutputPort(name).size()}, expected {size}")

from ..model.forces import crosswind_drag_force, ground_effect_force, wind_velocity
from ..model.params import AeroParams, GroundEffectParams, QuadrotorParams, WindProfile


class WindGroundEffectSource(LeafSystem):
    """The disturbance force on the vehicle: the wind's aerodynamic force plus
    Cheeseman-Bennett ground effect.

    ``drag`` is the aerodynamic law, a callable (velocity (3,), eta (3,), wind (3,), thrust
    f_u) -> force [N]; None: :func:`~drake_mlmpc.model.forces.crosswind_drag_force` with
    ``aero`` (the in-class law, which generated D_meta). ``gusts`` (an object with
    ``velocity(t)``, e.g. :class:`~drake_mlmpc.model.turbulence.DrydenGusts`) adds to the wind
    profile's velocity. The named truths of :mod:`drake_mlmpc.scenario.truths` build it.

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
        wind_velocity (3): the wind w(t) [m/s], gusts included (for logging; never an
            input of the controllers).
    """

    def __init__(self, params: QuadrotorParams = QuadrotorParams(),
                 wind: WindProfile = WindProfile(),
                 aero: AeroParams = AeroParams(),
                 ground_effect: GroundEffectParams = GroundEffectParams(),
                 drag=None, gusts=None):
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
        if drag is not None and not callable(drag):
            raise TypeError(f"drag must be a callable (velocity, eta, wind, thrust) -> force, "
                            f"got {drag!r}")
        if gusts is not None and not callable(getattr(gusts, "velocity", None)):
            raise TypeError(f"gusts must have a velocity(t) method, got {gusts!r}")
        self._params, self._wind, self._aero, self._ground = params, wind, aero, ground_effect
        self._drag, self._gusts = drag, gusts
        self._state = self.DeclareVectorInputPort("state", 12)
        self._thrust = self.DeclareVectorInputPort("thrust_torque", 4)
        self._surface = self.DeclareVectorInputPort("surface_state", 6)
        self.DeclareVectorOutputPort("disturbance_force", 3, self._calc_force)
        self.DeclareVectorOutputPort("wind_velocity", 3, self._calc_wind,
                                     prerequisites_of_calc={self.time_ticket()})

    @property
    def wind(self) -> WindProfile:
        return self._wind

    def wind_at(self, t: float) -> np.ndarray:
        """The wind w(t) [m/s]: the profile's, plus the gusts'."""
        w = wind_velocity(self._wind, t)
        return w if self._gusts is None else w + self._gusts.velocity(t)

    def _calc_wind(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.wind_at(context.get_time()))

    def _calc_force(self, context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        thrust = self._thrust.Eval(context)[0]
        surface = self._surface.Eval(context) if self._surface.HasValue(context) else np.zeros(6)
        w = self.wind_at(context.get_time())
        if self._drag is None:
            force = crosswind_drag_force(x[3:6], x[6:9], w, self._aero)
        else:
            force = self._drag(x[3:6], x[6:9], w, thrust)
        force = force + ground_effect_force(x[0:3], x[6:9], thrust, surface[0:3],
                                            self._params, self._ground)
        output.SetFromVector(force)
