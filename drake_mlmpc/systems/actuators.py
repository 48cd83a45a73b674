"""The realistic vehicle's rotors and IMU as LeafSystems (their equations are
:mod:`drake_mlmpc.model.actuators`')."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..model.actuators import (allocate, mixer_matrix, propagate_with_imu, rotor_lag_rate,
                               specific_force)
from ..model.dynamics import rotation
from ..model.params import ImuParams, QuadrotorParams, RotorParams


class RotorActuators(LeafSystem):
    """Four rotors through a mixer: the commanded collective thrust and torques become four
    rotor thrusts (clipped to the rotors' limits), each reached through its first-order lag;
    the vehicle feels what the rotors give.

    .. pydrake_system::

        name: RotorActuators
        input_ports:
        - command
        output_ports:
        - thrust_torque
        - rotor_thrusts

    Ports:
        command (4): the commanded collective thrust f_u [N] and body torque tau [N m] (the
            attitude loop's ``thrust_torque``).
        thrust_torque (4): what the rotors give, M T: f_u [N] and tau [N m]. No direct
            feedthrough.
        rotor_thrusts (4): each rotor's thrust T_i [N] (the continuous state).

    The state starts at hover, m g / 4 each.
    """

    def __init__(self, params: QuadrotorParams, rotors: RotorParams = RotorParams()):
        super().__init__()
        if not isinstance(rotors, RotorParams):
            raise TypeError(f"rotors must be RotorParams, got {type(rotors).__name__}")
        self._rotors = rotors
        self._mixer = mixer_matrix(params.arm_length, rotors.torque_coefficient)
        self._low, self._high = rotors.min_rotor_thrust, rotors.rotor_limit(params)
        hover = params.mass * params.gravity / 4.0
        if not self._low <= hover <= self._high:
            raise ValueError(f"the rotors cannot hover this vehicle: m g / 4 = {hover:.3g} N "
                             f"outside [{self._low:g}, {self._high:g}] N")
        self.DeclareContinuousState(BasicVector(np.full(4, hover)))
        self._command = self.DeclareVectorInputPort("command", 4)
        self.DeclareVectorOutputPort("thrust_torque", 4, self._calc_thrust_torque,
                                     prerequisites_of_calc={self.xc_ticket()})
        self.DeclareVectorOutputPort("rotor_thrusts", 4, self._calc_rotor_thrusts,
                                     prerequisites_of_calc={self.xc_ticket()})

    @property
    def mixer(self) -> np.ndarray:
        return self._mixer.copy()

    def _thrusts(self, context) -> np.ndarray:
        return context.get_continuous_state_vector().CopyToVector()

    def _calc_thrust_torque(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._mixer @ self._thrusts(context))

    def _calc_rotor_thrusts(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._thrusts(context))

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        target = allocate(self._command.Eval(context), self._mixer, self._low, self._high)
        derivatives.get_mutable_vector().SetFromVector(rotor_lag_rate(
            self._thrusts(context), target, self._rotors.time_constant_up,
            self._rotors.time_constant_down))


class Imu(LeafSystem):
    """An accelerometer and a gyroscope at the centre of mass, sampled at ``imu.rate``: the
    specific force (:func:`~drake_mlmpc.model.actuators.specific_force`) and the body rates,
    each with its bias (a random walk) and white noise, and the frame's vibration on the
    accelerometer.

    .. pydrake_system::

        name: Imu
        input_ports:
        - state
        - thrust_torque
        - disturbance_force (optional)
        output_ports:
        - imu

    Ports:
        state (12): the plant's true state.
        thrust_torque (4): the thrust and torque the rotors give [N, N m].
        disturbance_force (3): the inertial disturbance force [N]; zero when unconnected.
        imu (6): [specific force (body) [m/s^2], body rates [rad/s]], held from the last
            sample.

    The samples and the biases are discrete state, drawn at each sample k from
    (imu.seed, seed, k) with the densities of :class:`~drake_mlmpc.model.params.ImuParams`:
    a white-noise sample has deviation density * sqrt(rate), a bias step walk * sqrt(1/rate).
    """

    def __init__(self, params: QuadrotorParams, imu: ImuParams = ImuParams(), seed: int = 0):
        super().__init__()
        if not isinstance(imu, ImuParams):
            raise TypeError(f"imu must be ImuParams, got {type(imu).__name__}")
        self._params, self._imu, self._seed = params, imu, int(seed)
        self._period = 1.0 / imu.rate
        self._state = self.DeclareVectorInputPort("state", 12)
        self._thrust_torque = self.DeclareVectorInputPort("thrust_torque", 4)
        self._disturbance = self.DeclareVectorInputPort("disturbance_force", 3)
        # [sample (6), accelerometer bias (3), gyroscope bias (3)]
        self.DeclareDiscreteState(12)
        # A first sample at initialization, so that a reader sampling at t = 0 sees the
        # vehicle's specific force, not zeros.
        self.DeclareInitializationDiscreteUpdateEvent(self._first_sample)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._sample)
        self.DeclareVectorOutputPort("imu", 6, self._calc,
                                     prerequisites_of_calc={self.xd_ticket()})

    def _first_sample(self, context, values) -> None:
        self._sample(context, values, walk=False)

    def _sample(self, context, values, walk: bool = True) -> None:
        imu, dt = self._imu, self._period
        step = round(context.get_time() / dt)
        rng = np.random.default_rng((imu.seed, self._seed, step))
        old = context.get_discrete_state(0).get_value()
        walk = math.sqrt(dt) if walk else 0.0
        bias_a = old[6:9] + imu.accel_random_walk * walk * rng.standard_normal(3)
        bias_g = old[9:12] + imu.gyro_random_walk * walk * rng.standard_normal(3)
        x = self._state.Eval(context)
        f_dist = (self._disturbance.Eval(context) if self._disturbance.HasValue(context)
                  else np.zeros(3))
        t = context.get_time()
        vibration = imu.vibration_amplitude * np.sin(
            2.0 * math.pi * imu.vibration_frequency * t + np.array([0.0, 2.1, 4.2]))
        accel = (specific_force(x, self._thrust_torque.Eval(context)[0], f_dist,
                                self._params.mass) + bias_a + vibration
                 + imu.accel_noise_density / math.sqrt(dt) * rng.standard_normal(3))
        gyro = x[9:12] + bias_g + imu.gyro_noise_density / math.sqrt(dt) * rng.standard_normal(3)
        values.get_mutable_vector(0).SetFromVector(np.concatenate([accel, gyro, bias_a, bias_g]))

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(0).get_value()[0:6])


class StateDelay(LeafSystem):
    """The state as a flight stack's estimator hands it on: the input ``steps`` samples of
    ``period`` late (a shift register sampled every ``period``).

    .. pydrake_system::

        name: StateDelay
        input_ports:
        - state
        output_ports:
        - delayed_state

    Ports:
        state (n): the state (the plant's, or a sensor's).
        delayed_state (n): the input sampled ``steps`` periods before the last sample (as
            Drake's DiscreteTimeDelay hands it on). No direct feedthrough.

    The register is discrete state. It starts holding ``initial`` (default zeros; the
    flight's start state, so that the controllers' own initialization, which reads this
    output before any event of this system, sees it) and is filled with the input at
    initialization (the state at t = 0, as a register that had run before the start
    would hold it).
    """

    def __init__(self, period: float, steps: int, size: int = 12, initial=None):
        super().__init__()
        if not period > 0.0:
            raise ValueError(f"period must be positive, got {period!r}")
        if not (isinstance(steps, (int, np.integer)) and steps >= 1):
            raise ValueError(f"steps must be a whole number of at least 1, got {steps!r}")
        self._steps, self._size = int(steps), int(size)
        self._input = self.DeclareVectorInputPort("state", self._size)
        initial = np.zeros(self._size) if initial is None else np.asarray(initial, float)
        if initial.shape != (self._size,) or not np.all(np.isfinite(initial)):
            raise ValueError(f"initial must be {self._size} finite values, got {initial!r}")
        # steps + 1 samples: the newest, and the one handed on, ``steps`` periods older.
        self.DeclareDiscreteState(np.tile(initial, self._steps + 1))
        self.DeclareInitializationDiscreteUpdateEvent(self._fill)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._shift)
        self.DeclareVectorOutputPort("delayed_state", self._size, self._calc,
                                     prerequisites_of_calc={self.xd_ticket()})

    def _fill(self, context, values) -> None:
        values.get_mutable_vector(0).SetFromVector(np.tile(self._input.Eval(context),
                                                           self._steps + 1))

    def _shift(self, context, values) -> None:
        old = context.get_discrete_state(0).get_value()
        values.get_mutable_vector(0).SetFromVector(
            np.concatenate([old[self._size:], self._input.Eval(context)]))

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_discrete_state(0).get_value()[0:self._size])


class StatePredictor(LeafSystem):
    """The late state brought up to now with the IMU: a flight stack's output predictor
    (PX4's EKF2 runs its filter on a delayed time horizon and carries its output forward
    with the IMU), :func:`~drake_mlmpc.model.actuators.propagate_with_imu` over the
    samples since the state's instant.

    .. pydrake_system::

        name: StatePredictor
        input_ports:
        - delayed_state
        - imu
        output_ports:
        - predicted_state

    Ports:
        delayed_state (12): a :class:`StateDelay`'s output, ``steps`` samples of ``period``
            old.
        imu (6): the IMU's output, sampled every ``period`` at the same instants.
        predicted_state (12): the delayed state carried through the ``steps`` IMU samples
            since it and the IMU's newest one, to the present time.

    The last ``steps`` IMU samples (and the time of the newest) are discrete state,
    shifted every ``period``.
    """

    def __init__(self, period: float, steps: int, gravity: float):
        super().__init__()
        if not period > 0.0:
            raise ValueError(f"period must be positive, got {period!r}")
        if not (isinstance(steps, (int, np.integer)) and steps >= 1):
            raise ValueError(f"steps must be a whole number of at least 1, got {steps!r}")
        self._period, self._steps, self._gravity = float(period), int(steps), float(gravity)
        self._state = self.DeclareVectorInputPort("delayed_state", 12)
        self._imu = self.DeclareVectorInputPort("imu", 6)
        # [the samples at t_j - steps period .. t_j - period (6 each), t_j]: the IMU's output
        # read at t_j is the sample it took at t_j - period (the two events fall together).
        self.DeclareDiscreteState(6 * self._steps + 1)
        self.DeclareInitializationDiscreteUpdateEvent(self._fill)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._shift)
        self.DeclareVectorOutputPort(
            "predicted_state", 12, self._calc,
            prerequisites_of_calc={self.xd_ticket(), self._state.ticket(),
                                   self._imu.ticket(), self.time_ticket()})

    def _fill(self, context, values) -> None:
        """Before the start the vehicle is taken as held where the delayed state has it:
        each held sample is the specific force that holds it, R(eta)^T g e3, and its
        rates (the IMU's own first sample is taken in the same initialization)."""
        x = self._state.Eval(context)
        rest = np.concatenate([rotation(x[6:9]).T @ np.array([0.0, 0.0, self._gravity]),
                               x[9:12]])
        z = np.concatenate([np.tile(rest, self._steps), [context.get_time() - self._period]])
        values.get_mutable_vector(0).SetFromVector(z)

    def _shift(self, context, values) -> None:
        old = context.get_discrete_state(0).get_value()
        z = np.concatenate([old[6:6 * self._steps], self._imu.Eval(context),
                            [context.get_time()]])
        values.get_mutable_vector(0).SetFromVector(z)

    def _calc(self, context, output: BasicVector) -> None:
        z = context.get_discrete_state(0).get_value()
        held = z[:6 * self._steps].reshape(self._steps, 6)
        # The newest sample, held since the last shift; before the first shift, a period.
        since = min(max(context.get_time() - z[-1], 0.0), self._period)
        samples = np.vstack([held, self._imu.Eval(context)])
        durations = np.append(np.full(self._steps, self._period), since)
        output.SetFromVector(propagate_with_imu(self._state.Eval(context), samples, durations,
                                                self._gravity))
