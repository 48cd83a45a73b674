"""The simulated disturbance "truth": crosswind drag and ground effect, and the
aerodynamic laws of the shifted truth that D_meta never saw (rotor drag linear in the
body-frame airspeed, translational lift).

These functions are what :class:`~drake_mlmpc.systems.WindGroundEffectSource`
evaluates; the learned model never sees them, only the measured residual.
"""

from __future__ import annotations

import math

import numpy as np

from .dynamics import rotation, thrust_direction
from .params import AeroParams, GroundEffectParams, QuadrotorParams, WindProfile


def wind_velocity(profile: WindProfile, t: float) -> np.ndarray:
    """Inertial wind velocity w(t) [m/s] of a :class:`WindProfile`."""
    direction = profile.unit_direction
    if profile.kind == "constant":
        speed = profile.speed
    elif profile.kind == "step":
        speed = profile.speed if t >= profile.start_time else profile.speed_before
    elif profile.kind == "gust":
        s = (t - profile.start_time) / profile.duration
        bump = 0.5 * (1.0 - math.cos(2.0 * math.pi * s)) if 0.0 <= s <= 1.0 else 0.0
        speed = profile.speed_before + (profile.speed - profile.speed_before) * bump
    else:  # sinusoid
        speed = profile.speed + profile.amplitude * math.sin(2.0 * math.pi * profile.frequency * t)
    return speed * direction


def crosswind_drag_force(velocity: np.ndarray, eta: np.ndarray, wind: np.ndarray,
                         aero: AeroParams) -> np.ndarray:
    """Drag force [N] for the air-relative velocity v_a = v - w.

    ``-C_par |v_a| v_a - C_rot (I - b3 b3^T) v_a``: the parasitic airframe drag
    plus the rotor drag, linear in the airspeed in the rotor plane.
    """
    v_a = np.asarray(velocity, dtype=float) - np.asarray(wind, dtype=float)
    b3 = thrust_direction(eta)
    v_plane = v_a - b3 * (b3 @ v_a)
    return -aero.parasitic_drag * np.linalg.norm(v_a) * v_a - aero.rotor_drag * v_plane


def rotor_drag_force(velocity: np.ndarray, eta: np.ndarray, wind: np.ndarray,
                     drag) -> np.ndarray:
    """Rotor drag of Faessler, Franchi and Scaramuzza (RA-L 2018) [N]: -R D R^T v_a with
    D = diag(d_x, d_y, d_z) [kg/s] (``drag``), linear in the body-frame airspeed v_a = v - w."""
    R = rotation(eta)
    v_a = np.asarray(velocity, dtype=float) - np.asarray(wind, dtype=float)
    return -R @ (np.asarray(drag, dtype=float) * (R.T @ v_a))


def translational_lift_force(velocity: np.ndarray, eta: np.ndarray, wind: np.ndarray,
                             thrust: float, coefficient: float) -> np.ndarray:
    """Translational lift [N]: the rotors' thrust rises with the airspeed in the rotor plane,
    c |(I - b3 b3^T) v_a| f_u b3, with c [s/m] (``coefficient``) and f_u the thrust."""
    v_a = np.asarray(velocity, dtype=float) - np.asarray(wind, dtype=float)
    b3 = thrust_direction(eta)
    in_plane = float(np.linalg.norm(v_a - b3 * (b3 @ v_a)))
    return coefficient * in_plane * max(float(thrust), 0.0) * b3


def aero_shift_force(velocity: np.ndarray, eta: np.ndarray, wind: np.ndarray, thrust: float,
                     rotor_drag, translational_lift: float) -> np.ndarray:
    """The aerodynamic force of the shifted truth [N]: :func:`rotor_drag_force` with D =
    ``rotor_drag`` plus :func:`translational_lift_force` with c = ``translational_lift``."""
    return (rotor_drag_force(velocity, eta, wind, rotor_drag)
            + translational_lift_force(velocity, eta, wind, thrust, translational_lift))


def ground_effect_ratio(height: float, rotor_radius: float, min_height: float) -> float:
    """Cheeseman-Bennett thrust ratio T_IGE / T_OGE = 1 / (1 - (r / 4h)^2).

    The height h [m] of the rotors above the surface is clipped from below at
    ``min_height`` (the formula diverges at h = r/4); the ratio is 1 when the
    vehicle is not above the surface (h <= 0).
    """
    if height <= 0.0:
        return 1.0
    h = max(height, min_height)
    q = rotor_radius / (4.0 * h)
    if q >= 1.0:
        raise ValueError(
            f"min_height {min_height!r} m is at or below r/4 = {rotor_radius / 4:.4f} m; "
            "the Cheeseman-Bennett ratio diverges there")
    return 1.0 / (1.0 - q * q)


def ground_effect_force(position: np.ndarray, eta: np.ndarray, thrust: float,
                        surface_position: np.ndarray, params: QuadrotorParams,
                        ground: GroundEffectParams) -> np.ndarray:
    """Extra force [N] from ground effect: f_ge = (T_IGE - T_OGE) R(eta) e3.

    Acts only while the vehicle is above the surface (height > 0 and within
    ``ground.surface_radius`` horizontally of the surface centre).
    """
    if not ground.enabled:
        return np.zeros(3)
    offset = np.asarray(position, dtype=float) - np.asarray(surface_position, dtype=float)
    if np.hypot(offset[0], offset[1]) > ground.surface_radius:
        return np.zeros(3)
    ratio = ground_effect_ratio(offset[2], params.rotor_radius, ground.min_height)
    return (ratio - 1.0) * max(float(thrust), 0.0) * thrust_direction(eta)
