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

from ..dynamics import euler_from_rotation, rotation

#: NED <-> ENU (world), its own inverse.
T_NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD <-> FLU (body), its own inverse.
F_FRD_FLU = np.diag([1.0, -1.0, -1.0])


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of Hamilton quaternions (..., 4) ordered (w, x, y, z),
    normalised first."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = (q[..., i] for i in range(4))
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def rotation_to_quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4), (w, x, y, z) with w >= 0, of rotation matrices (..., 3, 3)
    (Shepperd's method: the largest of the four candidates is divided by)."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R, axis1=-2, axis2=-1)
    cand = np.stack([1 + tr, 1 + 2 * R[..., 0, 0] - tr, 1 + 2 * R[..., 1, 1] - tr,
                     1 + 2 * R[..., 2, 2] - tr], axis=-1)
    k = np.argmax(cand, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 1e-300))
    q = np.empty(R.shape[:-2] + (4,))
    # the other three components times 4 s_k, for each k
    sum_ = lambda i, j: R[..., i, j] + R[..., j, i]  # noqa: E731
    dif = lambda i, j: R[..., i, j] - R[..., j, i]  # noqa: E731
    off = {0: (dif(2, 1), dif(0, 2), dif(1, 0)), 1: (dif(2, 1), sum_(0, 1), sum_(0, 2)),
           2: (dif(0, 2), sum_(0, 1), sum_(1, 2)), 3: (dif(1, 0), sum_(0, 2), sum_(1, 2))}
    order = {0: (0, 1, 2, 3), 1: (1, 0, 2, 3), 2: (2, 0, 1, 3), 3: (3, 0, 1, 2)}
    for kk in range(4):
        m = k == kk
        if not np.any(m):
            continue
        i0, i1, i2, i3 = order[kk]
        q[m, i0] = 0.5 * s[m]
        q[m, i1] = off[kk][0][m] / (2 * s[m])
        q[m, i2] = off[kk][1][m] / (2 * s[m])
        q[m, i3] = off[kk][2][m] / (2 * s[m])
    return q * np.where(q[..., :1] < 0, -1.0, 1.0)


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
