"""PX4's frames and the library's, converted in one place.

PX4 logs the vehicle in a local **NED** world frame (x north, y east, z down; origin where
its estimator started) with an **FRD** body frame (x forward, y right, z down), attitude as
the Hamilton quaternion q = (w, x, y, z) rotating FRD vectors into NED, and body rates in
FRD. The library's world frame has z up, and it is read as **ENU** (x east, y north, z up)
with a **FLU** body frame (x forward, y left, z up), the thrust along +z:

    p_enu = T p_ned,   R_enu<-flu = T R_ned<-frd F,   omega_flu = F omega_frd,

with T = [[0, 1, 0], [1, 0, 0], [0, 0, -1]] (swap north and east, flip down) and
F = diag(1, -1, -1). Both are their own inverses, so :func:`world_from_ned` and
:func:`ned_from_world` are exact inverses of each other; the tests check both ways.
"""

from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
from scipy.spatial.transform import Rotation

from ..model.dynamics import euler_from_rotation, rotation

#: NED <-> ENU (world), its own inverse.
T_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD <-> FLU (body), its own inverse.
F_FRD_FLU = np.diag([1.0, -1.0, -1.0])


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of Hamilton quaternions (n, 4) ordered (w, x, y, z),
    normalised first (scipy's ``Rotation``, which orders them (x, y, z, w))."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()


def rotation_to_quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4), (w, x, y, z) with w >= 0, of rotation matrices (n, 3, 3)."""
    q = Rotation.from_matrix(np.asarray(R, dtype=float).reshape(-1, 3, 3)).as_quat()
    q = q[:, [3, 0, 1, 2]]
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def world_from_ned(position_ned=None, velocity_ned=None, quaternion_ned_frd=None,
                   rates_frd=None) -> Tuple[Optional[np.ndarray], ...]:
    """PX4's NED/FRD position, velocity, attitude quaternion and body rates (each (n, .),
    any of them None) in the library's frames: (p, v, eta (ZYX Euler angles of
    R_enu<-flu), omega_flu), None where None was given."""
    p = _apply(T_NED_ENU, position_ned)
    v = _apply(T_NED_ENU, velocity_ned)
    eta = None if quaternion_ned_frd is None else euler_from_rotation(
        T_NED_ENU @ quaternion_to_rotation(quaternion_ned_frd) @ F_FRD_FLU)
    return p, v, eta, _apply(F_FRD_FLU, rates_frd)


def ned_from_world(position=None, velocity=None, eta=None, omega=None
                   ) -> Tuple[Optional[np.ndarray], ...]:
    """The inverse of :func:`world_from_ned`: the library's p, v, eta, omega (each (n, .),
    any of them None) as PX4 logs them, (position_ned, velocity_ned, quaternion_ned_frd,
    rates_frd)."""
    q = None if eta is None else rotation_to_quaternion(
        T_NED_ENU @ rotation(np.asarray(eta, dtype=float)) @ F_FRD_FLU)
    return _apply(T_NED_ENU, position), _apply(T_NED_ENU, velocity), q, \
        _apply(F_FRD_FLU, omega)


def _apply(M: np.ndarray, vectors) -> Optional[np.ndarray]:
    """M applied to each row of ``vectors`` (None stays None)."""
    return None if vectors is None else np.asarray(vectors, dtype=float) @ M.T


def thrust_from_normalized(thrust_z_frd: np.ndarray, hover_thrust: np.ndarray, mass: float,
                           gravity: float) -> np.ndarray:
    """Collective thrust f_u [N] along the library's body +z from PX4's normalised thrust
    setpoint along FRD z (negative is up) and the hover-thrust estimate: PX4's own linear
    model, f = (-T_z / T_hover) m g."""
    return -np.asarray(thrust_z_frd, dtype=float) / np.asarray(hover_thrust, dtype=float) \
        * mass * gravity


def normalized_from_thrust(thrust: np.ndarray, hover_thrust: float, mass: float,
                           gravity: float) -> np.ndarray:
    """The inverse of :func:`thrust_from_normalized`: PX4's FRD z thrust setpoint."""
    return -np.asarray(thrust, dtype=float) / (mass * gravity) * hover_thrust
