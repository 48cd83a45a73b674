"""Reference trajectories as data: the paper's figure-8 and a moving landing platform.

Each reference is a frozen dataclass with a pure, vectorised ``sample(times)``
that returns reduced reference states x_r = [p_r, v_r, eta_r] of shape (K, 9),
where eta_r is the attitude that realises the reference acceleration
(differential flatness, zero yaw).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from .dynamics import euler_from_thrust_direction
from .params import as_tuple, check_nonnegative, check_positive

Vector3 = Tuple[float, float, float]


def flat_attitude(acceleration: np.ndarray, gravity: float, yaw: float = 0.0) -> np.ndarray:
    """ZYX Euler angles whose thrust axis is parallel to a + g e3, for a batch of accelerations (K, 3)."""
    a = np.atleast_2d(acceleration)
    return euler_from_thrust_direction(a + np.array([0.0, 0.0, gravity]), yaw)


def hermite_position(p0, v0, p1, v1, h: float, s) -> np.ndarray:
    """The cubic Hermite position between two knots (positions p0, p1 [m], velocities v0,
    v1 [m/s] as slopes, h [s] apart) at fraction(s) ``s`` of the step: the path a plan
    asks to be flown between its knots (:meth:`~drake_mlmpc.planner.problem.Plan.state_at`) and
    the one the tube's flown-path score measures against. Broadcasts over leading axes."""
    if np.ndim(s) == 0:  # one fraction (the 100 Hz desired state): the weights as floats
        s = float(s)
    else:
        s = np.asarray(s, dtype=float)[..., None]
    s2, s3 = s * s, s * s * s
    h00, h10 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s
    h01, h11 = -2 * s3 + 3 * s2, s3 - s2
    return h00 * p0 + (h10 * h) * v0 + h01 * p1 + (h11 * h) * v1


@dataclass(frozen=True)
class Figure8:
    """The paper's rotated figure-8 in the x-z plane (ground at z = 0).

    p_r(t) = centre + [A_x sin(w t), 0, A_z sin(2 w t)], w = 2 pi / period.

    Fields:
        centre: centre of the figure [m]. Default height 0.72 m.
        amplitude_x: half-width along x [m].
        amplitude_z: half-height along z [m]. Default 0.6 m, so the lowest point
            is 0.12 m above the ground: one rotor radius, where the
            Cheeseman-Bennett ratio is 1/(1 - 1/16) (about 0.65 N extra thrust).
        period: time for one figure-8 [s].
    """

    centre: Vector3 = (0.0, 0.0, 0.72)
    amplitude_x: float = 1.5
    amplitude_z: float = 0.6
    period: float = 8.0
    gravity: float = 9.81

    def __post_init__(self):
        object.__setattr__(self, "centre", as_tuple("centre", self.centre, 3))
        check_nonnegative("amplitude_x", self.amplitude_x)
        check_nonnegative("amplitude_z", self.amplitude_z)
        check_positive("period", self.period)
        check_positive("gravity", self.gravity)

    def sample(self, times) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        w = 2.0 * math.pi / self.period
        s1, s2 = np.sin(w * t), np.sin(2 * w * t)
        out = np.zeros((len(t), 9))
        out[:, 0:3] = self.centre
        out[:, 0] += self.amplitude_x * s1
        out[:, 2] += self.amplitude_z * s2
        out[:, 3] = self.amplitude_x * w * np.cos(w * t)
        out[:, 5] = 2 * w * self.amplitude_z * np.cos(2 * w * t)
        out[:, 6:9] = flat_attitude(self._acceleration(w, s1, s2), self.gravity)
        return out

    def _acceleration(self, w: float, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
        a = np.zeros((len(s1), 3))
        a[:, 0] = -self.amplitude_x * w**2 * s1
        a[:, 2] = -4 * w**2 * self.amplitude_z * s2
        return a

    def derivatives(self, times) -> np.ndarray:
        """(K, 6): the acceleration a_r [m/s^2] and the jerk j_r [m/s^3] at ``times``."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        w = 2.0 * math.pi / self.period
        jerk = np.zeros((len(t), 3))
        jerk[:, 0] = -self.amplitude_x * w**3 * np.cos(w * t)
        jerk[:, 2] = -8 * w**3 * self.amplitude_z * np.cos(2 * w * t)
        return np.hstack([self._acceleration(w, np.sin(w * t), np.sin(2 * w * t)), jerk])


@dataclass(frozen=True)
class PlatformMotion:
    """A landing platform moving with constant velocity plus a vertical heave.

    s(t) = start + velocity t + [0, 0, heave_amplitude sin(2 pi heave_frequency t)].
    The landing reference hovers ``start_height`` above it and descends at
    ``descent_rate`` to ``final_height``.

    Fields:
        start: platform position at t = 0 [m].
        velocity: platform velocity [m/s].
        heave_amplitude: vertical oscillation amplitude [m].
        heave_frequency: vertical oscillation frequency [Hz].
        radius: platform radius [m] (ground effect acts only above it).
        start_height: initial height of the reference above the platform [m].
        descent_rate: descent speed of the reference [m/s].
        final_height: height above the platform where the descent ends [m].
    """

    start: Vector3 = (0.0, 0.0, 0.0)
    velocity: Vector3 = (0.3, 0.0, 0.0)
    heave_amplitude: float = 0.0
    heave_frequency: float = 0.2
    radius: float = 0.6
    start_height: float = 1.0
    descent_rate: float = 0.2
    final_height: float = 0.05
    gravity: float = 9.81

    def __post_init__(self):
        object.__setattr__(self, "start", as_tuple("start", self.start, 3))
        object.__setattr__(self, "velocity", as_tuple("velocity", self.velocity, 3))
        check_nonnegative("heave_amplitude", self.heave_amplitude)
        check_nonnegative("heave_frequency", self.heave_frequency)
        check_positive("radius", self.radius)
        check_nonnegative("final_height", self.final_height)
        check_nonnegative("descent_rate", self.descent_rate)
        if self.start_height < self.final_height:
            raise ValueError(f"start_height ({self.start_height!r}) must be at least "
                             f"final_height ({self.final_height!r})")

    def surface(self, times) -> np.ndarray:
        """Surface position and velocity, shape (K, 6)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        w = 2.0 * math.pi * self.heave_frequency
        p = np.asarray(self.start) + np.outer(t, self.velocity)
        v = np.tile(np.asarray(self.velocity), (len(t), 1))
        p[:, 2] += self.heave_amplitude * np.sin(w * t)
        v[:, 2] += self.heave_amplitude * w * np.cos(w * t)
        return np.hstack([p, v])

    def sample(self, times) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        s = self.surface(t)
        w = 2.0 * math.pi * self.heave_frequency
        descending = self.start_height - self.descent_rate * t > self.final_height
        h = np.where(descending, self.start_height - self.descent_rate * t, self.final_height)
        hdot = np.where(descending, -self.descent_rate, 0.0)
        p = s[:, 0:3] + np.column_stack([np.zeros_like(h), np.zeros_like(h), h])
        v = s[:, 3:6] + np.column_stack([np.zeros_like(h), np.zeros_like(h), hdot])
        return np.hstack([p, v, flat_attitude(self._acceleration(w, t), self.gravity)])

    def _acceleration(self, w: float, t: np.ndarray) -> np.ndarray:
        a = np.zeros((len(t), 3))
        a[:, 2] = -self.heave_amplitude * w**2 * np.sin(w * t)
        return a

    def derivatives(self, times) -> np.ndarray:
        """(K, 6): the acceleration a_r [m/s^2] and the jerk j_r [m/s^3] at ``times`` (the
        heave's; the descent is at constant speed, and its end is a kink in p, not a force
        to fly)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        w = 2.0 * math.pi * self.heave_frequency
        jerk = np.zeros((len(t), 3))
        jerk[:, 2] = -self.heave_amplitude * w**3 * np.cos(w * t)
        return np.hstack([self._acceleration(w, t), jerk])


@dataclass(frozen=True)
class SumOfSines:
    """A smooth random-looking trajectory: per axis a sum of sines.

    ``p_i(t) = centre_i + sum_j amplitudes[i][j] sin(frequencies[i][j] t + phases[i][j])``.
    :func:`random_sum_of_sines` draws one that dips to a given height.

    Fields:
        centre: [m]; amplitudes: [m]; frequencies: [rad/s]; phases: [rad].
    """

    centre: Vector3
    amplitudes: tuple
    frequencies: tuple
    phases: tuple
    gravity: float = 9.81

    def sample(self, times) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        A, w, ph = (np.asarray(self.amplitudes), np.asarray(self.frequencies),
                    np.asarray(self.phases))
        arg = w[None] * t[:, None, None] + ph[None]          # (T, 3, J)
        p = np.asarray(self.centre) + np.sum(A * np.sin(arg), axis=2)
        v = np.sum(A * w * np.cos(arg), axis=2)
        a = -np.sum(A * w * w * np.sin(arg), axis=2)
        return np.hstack([p, v, flat_attitude(a, self.gravity)])

    def derivatives(self, times) -> np.ndarray:
        """(K, 6): the acceleration a_r [m/s^2] and the jerk j_r [m/s^3] at ``times``."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        A, w, ph = (np.asarray(self.amplitudes), np.asarray(self.frequencies),
                    np.asarray(self.phases))
        arg = w[None] * t[:, None, None] + ph[None]
        return np.hstack([-np.sum(A * w * w * np.sin(arg), axis=2),
                          -np.sum(A * w * w * w * np.cos(arg), axis=2)])


def random_sum_of_sines(rng: np.random.Generator, lowest: float, highest: float,
                        duration: float, half_width: float = 1.2, terms: int = 3,
                        max_speed: float = 2.5, gravity: float = 9.81) -> SumOfSines:
    """A random :class:`SumOfSines` whose height spans exactly [lowest, highest] over
    [0, duration] and whose speed bound is at most ``max_speed``."""
    freqs = rng.uniform(0.3, 1.4, size=(3, terms))
    amps = rng.uniform(0.2, 1.0, size=(3, terms))
    phases = rng.uniform(0, 2 * math.pi, size=(3, terms))
    amps[0:2] *= half_width / amps[0:2].sum(axis=1, keepdims=True)
    speed_bound = np.linalg.norm((amps * freqs).sum(axis=1))
    if speed_bound > max_speed:
        freqs *= max_speed / speed_bound
    t = np.linspace(0.0, duration, 2000)
    z = np.sum(amps[2] * np.sin(freqs[2] * t[:, None] + phases[2]), axis=1)
    scale = (highest - lowest) / (z.max() - z.min())
    amps[2] *= scale
    centre = (0.0, 0.0, lowest - scale * z.min())
    return SumOfSines(centre, tuple(map(tuple, amps)), tuple(map(tuple, freqs)),
                      tuple(map(tuple, phases)), gravity)


@dataclass(frozen=True)
class Transit:
    """A rest-to-rest straight transit from ``start`` to ``goal`` in ``duration`` (smoothstep
    s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5), then hover at the goal.

    Fields: start [m], goal [m], duration [s].
    """

    start: Vector3 = (-2.0, 0.0, 1.0)
    goal: Vector3 = (2.0, 0.0, 1.0)
    duration: float = 8.0
    gravity: float = 9.81

    def __post_init__(self):
        object.__setattr__(self, "start", as_tuple("start", self.start, 3))
        object.__setattr__(self, "goal", as_tuple("goal", self.goal, 3))
        check_positive("duration", self.duration)

    def sample(self, times) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, dtype=float))
        tau = np.clip(t / self.duration, 0.0, 1.0)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / self.duration
        dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / self.duration**2
        inside = (t >= 0) & (t <= self.duration)
        ds, dds = ds * inside, dds * inside
        d = np.asarray(self.goal) - np.asarray(self.start)
        p = np.asarray(self.start) + np.outer(s, d)
        v = np.outer(ds, d)
        a = np.outer(dds, d)
        return np.hstack([p, v, flat_attitude(a, self.gravity)])

    def derivatives(self, times) -> np.ndarray:
        """(K, 6): the acceleration a_r [m/s^2] and the jerk j_r [m/s^3] at ``times`` (zero
        at rest, before and after the transit)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        tau = np.clip(t / self.duration, 0.0, 1.0)
        inside = (t >= 0) & (t <= self.duration)
        dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / self.duration**2 * inside
        ddds = (60 - 360 * tau + 360 * tau**2) / self.duration**3 * inside
        d = np.asarray(self.goal) - np.asarray(self.start)
        return np.hstack([np.outer(dds, d), np.outer(ddds, d)])
