"""Reference sources: the figure-8 and the moving landing platform as LeafSystems."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.params import MpcParams
from ..model.trajectories import Figure8, PlatformMotion


class ReferenceSource(LeafSystem):
    """Outputs a reference trajectory at the current time and over the planner's horizon,
    and its acceleration and jerk (what a controller of one's own feeds forward).

    Any object with ``sample(times) -> (K, 9)`` serves as the trajectory; with
    ``derivatives(times) -> (K, 6)`` (a_r, j_r) too, as the library's trajectories have it,
    the acceleration and jerk ports give them (NaN otherwise).

    .. pydrake_system::

        name: ReferenceSource
        output_ports:
        - reference
        - reference_horizon
        - acceleration
        - jerk

    Ports:
        reference (9): x_r(t) = [p_r, v_r, eta_r].
        reference_horizon (9 (N+1)): x_r(t + k dt), k = 0..N, row-major, for the
            planner's N and dt.
        acceleration (3): a_r(t) [m/s^2], inertial.
        jerk (3): j_r(t) [m/s^3], inertial.
    """

    def __init__(self, trajectory, mpc: MpcParams = MpcParams()):
        super().__init__()
        if not callable(getattr(trajectory, "sample", None)):
            raise TypeError(f"trajectory must have a sample(times) method, got {trajectory!r}")
        self._trajectory = trajectory
        self._offsets = mpc.time_step * np.arange(mpc.horizon + 1)
        self.DeclareVectorOutputPort("reference", 9, self._calc_reference,
                                     prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort("reference_horizon", 9 * len(self._offsets),
                                     self._calc_horizon,
                                     prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort("acceleration", 3, self._calc_acceleration,
                                     prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort("jerk", 3, self._calc_jerk,
                                     prerequisites_of_calc={self.time_ticket()})

    @property
    def trajectory(self):
        return self._trajectory

    def _calc_reference(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._trajectory.sample(context.get_time())[0])

    def _calc_horizon(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._trajectory.sample(context.get_time() + self._offsets).ravel())

    def _derivatives(self, time: float) -> np.ndarray:
        derivatives = getattr(self._trajectory, "derivatives", None)
        return (derivatives(time)[0] if callable(derivatives) else np.full(6, np.nan))

    def _calc_acceleration(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._derivatives(context.get_time())[0:3])

    def _calc_jerk(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._derivatives(context.get_time())[3:6])


class Figure8Reference(ReferenceSource):
    """The paper's rotated figure-8 in the x-z plane (see :class:`~drake_mlmpc.model.trajectories.Figure8`).

    .. pydrake_system::

        name: Figure8Reference
        output_ports:
        - reference
        - reference_horizon
        - acceleration
        - jerk
    """

    def __init__(self, figure8: Figure8 = Figure8(), mpc: MpcParams = MpcParams()):
        super().__init__(figure8, mpc)


class MovingPlatform(ReferenceSource):
    """A landing surface with its own motion, and the landing reference above it.

    .. pydrake_system::

        name: MovingPlatform
        output_ports:
        - surface_state
        - reference
        - reference_horizon
        - acceleration
        - jerk

    Ports:
        surface_state (6): platform position [m] and velocity [m/s]; connect it
            to the disturbance source's ``surface_state``.
        reference, reference_horizon: the descent onto the platform, as in
            :class:`ReferenceSource`.
    """

    def __init__(self, motion: PlatformMotion = PlatformMotion(), mpc: MpcParams = MpcParams()):
        super().__init__(motion, mpc)
        self.DeclareVectorOutputPort("surface_state", 6, self._calc_surface,
                                     prerequisites_of_calc={self.time_ticket()})

    def _calc_surface(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._trajectory.surface(context.get_time())[0])


def flat_input(trajectory, t: float, params, step: float = 1e-3):
    """Reduced input [f_u, eta_dot] that flies ``trajectory`` exactly at time t (differential
    flatness): f_u = m |a + g e3| with a and eta_dot by central differences."""
    samples = trajectory.sample(np.array([t - step, t + step]))
    accel = (samples[1, 3:6] - samples[0, 3:6]) / (2 * step)
    thrust = params.mass * float(np.linalg.norm(accel + np.array([0.0, 0.0, params.gravity])))
    eta_dot = (samples[1, 6:9] - samples[0, 6:9]) / (2 * step)
    return np.concatenate([[thrust], eta_dot])


class FlatnessPlanner(LeafSystem):
    """A planner stand-in that flies a (dynamically feasible) reference as it is.

    desired_state = x_r(t) and desired_input = the flat input of :func:`flat_input`;
    used where a plan adds nothing, e.g. to collect the meta-learning data set
    with the nominal tracking stack.

    .. pydrake_system::

        name: FlatnessPlanner
        output_ports:
        - desired_state
        - desired_input
    """

    def __init__(self, trajectory, params):
        super().__init__()
        self._trajectory, self._params = trajectory, params
        self.DeclareVectorOutputPort("desired_state", 9, self._calc_state,
                                     prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort("desired_input", 4, self._calc_input,
                                     prerequisites_of_calc={self.time_ticket()})

    def _calc_state(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._trajectory.sample(context.get_time())[0])

    def _calc_input(self, context, output: BasicVector) -> None:
        output.SetFromVector(flat_input(self._trajectory, context.get_time(), self._params))
