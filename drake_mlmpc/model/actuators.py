"""The realistic vehicle's actuators and inertial sensor as equations, pure numpy: the
mixer from collective thrust and body torques to four rotor thrusts and back, each
rotor's first-order lag, and the specific force an accelerometer measures.

Rotors in an X, arm length l, at 45 degrees between the body axes (x forward, y left,
z up): rotor 0 front right (+l/sqrt2, -l/sqrt2), 1 rear left (-, +), 2 front left (+, +),
3 rear right (-, -); rotors 0 and 1 turn one way (their reaction torque about z is
+kappa T_i), 2 and 3 the other (-kappa T_i).
"""

from __future__ import annotations

import math

import numpy as np

from .dynamics import E3, euler_rate_matrix, rotation


def mixer_matrix(arm_length: float, torque_coefficient: float) -> np.ndarray:
    """M (4, 4) with [f_u, tau_x, tau_y, tau_z] = M T for the rotor thrusts T [N]."""
    d = arm_length / math.sqrt(2.0)
    k = torque_coefficient
    #              T0    T1    T2    T3
    return np.array([[1.0, 1.0, 1.0, 1.0],
                     [-d, d, d, -d],        # tau_x = y_i T_i
                     [-d, d, -d, d],        # tau_y = -x_i T_i
                     [k, k, -k, -k]])


def allocate(thrust_torque: np.ndarray, mixer: np.ndarray, low: float,
             high: float) -> np.ndarray:
    """The rotor thrusts T [N] that give ``thrust_torque`` (f_u, tau) within [low, high]
    in a flight stack's mixer's order of priority (PX4's multirotor mixer): roll and pitch
    torque first, then the collective thrust, then yaw. The thrust and roll-pitch part is
    desaturated: where a rotor would leave its range every rotor is shifted by the same
    amount (the collective thrust given up, the mixer's torque rows summing to zero), and a
    spread wider than the range is centred in it and clipped (the torque then short too).
    The yaw torque, which takes larger differences of thrust (kappa, 0.016 m, is 7.5 times
    shorter than the arm's lever), is then added as far as it fits."""
    u = np.asarray(thrust_torque, dtype=float)
    thrusts = np.linalg.solve(mixer, np.array([u[0], u[1], u[2], 0.0]))
    yaw = np.linalg.solve(mixer, np.array([0.0, 0.0, 0.0, u[3]]))
    top, bottom = float(thrusts.max()), float(thrusts.min())
    if top > high or bottom < low:
        if top - bottom <= high - low:
            thrusts = thrusts + ((high - top) if top > high else (low - bottom))
        else:
            thrusts = thrusts + 0.5 * ((high + low) - (top + bottom))
    thrusts = np.clip(thrusts, low, high)
    share = 1.0  # the largest share of the yaw rotors that keeps each rotor in its range
    for thrust, step in zip(thrusts, yaw):
        if step != 0.0:
            share = min(share, ((high if step > 0.0 else low) - thrust) / step)
    return np.clip(thrusts + max(share, 0.0) * yaw, low, high)


def rotor_lag_rate(thrust: np.ndarray, command: np.ndarray, time_constant_up: float,
                   time_constant_down: float) -> np.ndarray:
    """dT/dt of each rotor's first-order lag toward its command, faster up than down."""
    thrust, command = np.asarray(thrust, dtype=float), np.asarray(command, dtype=float)
    tau = np.where(command >= thrust, time_constant_up, time_constant_down)
    return (command - thrust) / tau


def inertial_acceleration(specific_force_body: np.ndarray, eta: np.ndarray,
                          gravity: float) -> np.ndarray:
    """a = R(eta) f_IMU - g e3 [m/s^2]: the acceleration an accelerometer's specific force
    (body frame) gives, in the inertial frame (the inverse of :func:`specific_force`)."""
    return rotation(np.asarray(eta, dtype=float)) @ np.asarray(specific_force_body, dtype=float) \
        - gravity * E3


def propagate_with_imu(x: np.ndarray, samples: np.ndarray, durations: np.ndarray,
                       gravity: float) -> np.ndarray:
    """The state ``x`` (12) carried forward through IMU ``samples`` (K, 6: specific force
    [m/s^2] and body rates [rad/s]), each held for its duration in ``durations`` (K,) [s]:
    per sample, a = R(eta) f_IMU - g e3, p += v dt + a dt^2 / 2, v += a dt,
    eta += R_T(eta) omega dt (a flight stack's output predictor, PX4 EKF2's, to first
    order); the body rates become the last sample's."""
    out = np.array(x, dtype=float)
    for sample, dt in zip(np.asarray(samples, dtype=float), np.asarray(durations, dtype=float)):
        a = inertial_acceleration(sample[0:3], out[6:9], gravity)
        out[0:3] += out[3:6] * dt + 0.5 * a * dt * dt
        out[3:6] += a * dt
        out[6:9] += euler_rate_matrix(out[6:9]) @ sample[3:6] * dt
        out[9:12] = sample[3:6]
    return out


def specific_force(x: np.ndarray, thrust: float, disturbance_force: np.ndarray,
                   mass: float) -> np.ndarray:
    """What an ideal accelerometer at the centre of mass measures, in the body frame [m/s^2]:
    R^T (a + g e3) = (f_u e3 + R^T f_dist) / m, the acceleration less gravity."""
    R = rotation(np.asarray(x, dtype=float)[6:9])
    return (np.array([0.0, 0.0, thrust]) + R.T @ np.asarray(disturbance_force, dtype=float)) / mass
