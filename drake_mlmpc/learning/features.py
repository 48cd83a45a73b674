"""Input features of the disturbance basis phi(x, x_r), and their Jacobian with respect to x.

The disturbance is crosswind drag plus ground effect (section III):

* drag depends on the air-relative velocity v - w (w unknown: it is what the
  adapted coefficients a(w) absorb) and on the rotor plane, i.e. the thrust
  axis r3(eta) = R(eta) e3 (rotor drag acts in that plane);
* ground effect depends on the rotor height over the surface under the vehicle,
  h = p_z - s_z (x_r, the surface), and scales the thrust along r3.

So the features are z = [v (3), r3(eta) (3), min(h, h_max) (1)]: velocity,
thrust axis (smooth, no angle wrap-around) and clipped height. Horizontal
position is left out on purpose: over a ground plane it carries no physics and
would only let the network memorise trajectories.

The map's Lipschitz constant with respect to the reduced state x = [p, v, eta]
is at most sqrt(3): each column of d r3 / d eta has norm <= 1 and the other
blocks are identities or selections.
"""

from __future__ import annotations

import math

from typing import Optional

import numpy as np

from ..model.dynamics import thrust_direction, thrust_direction_and_jacobian

NUM_FEATURES = 7
#: Heights above this carry no ground effect [m]; the feature is clipped there.
MAX_HEIGHT = 2.0
#: Upper bound of |d features / d x| (spectral norm), see the module docstring.
FEATURE_LIPSCHITZ = math.sqrt(3.0)


def features(x: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """Features z(x, x_r) of reduced states ``x`` (K, 9) over surfaces ``surface`` (K, 6) or (6,)."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    s = np.broadcast_to(np.asarray(surface, dtype=float), (x.shape[0], 6))
    h = np.minimum(x[:, 2] - s[:, 2], MAX_HEIGHT)
    return np.column_stack([x[:, 3:6], thrust_direction(x[:, 6:9]), h])


def features_jacobian(x: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """d z / d x, shape (K, 7, 9)."""
    return features_and_jacobian(x, surface)[1]


def features_and_jacobian(x: np.ndarray, surface: np.ndarray):
    """(z (K, 7), d z / d x (K, 7, 9)) in one pass."""
    z, dr3, slope = features_and_jacobian_blocks(x, surface)
    J = np.zeros((z.shape[0], NUM_FEATURES, 9))
    J[:, 0:3, 3:6] = np.eye(3)
    J[:, 3:6, 6:9] = dr3
    J[:, 6, 2] = slope
    return z, J


def features_and_jacobian_blocks(x: np.ndarray, surface: np.ndarray,
                                 thrust_direction: Optional[tuple] = None):
    """(z (K, 7), d r3 / d eta (K, 3, 3), d h / d p_z (K,)): the features and the blocks of
    d z / d x that are not constant (the velocity block is I_3, the rest zero); see
    :func:`pull_back_through_features`. ``thrust_direction`` is (r3, d r3 / d eta) of
    ``x`` where the caller has it already (the dynamics need it too)."""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    s = np.broadcast_to(np.asarray(surface, dtype=float), (x.shape[0], 6))
    r3, dr3 = (thrust_direction_and_jacobian(x[:, 6:9]) if thrust_direction is None
               else thrust_direction)
    height = x[:, 2] - s[:, 2]
    z = np.empty((x.shape[0], NUM_FEATURES))
    z[:, 0:3] = x[:, 3:6]
    z[:, 3:6] = r3
    z[:, 6] = np.minimum(height, MAX_HEIGHT)
    return z, dr3, (height < MAX_HEIGHT).astype(float)


def pull_back_through_features(G: np.ndarray, dr3: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """G (K, r, 7) @ d z / d x (K, 7, 9), from :func:`features_and_jacobian_blocks`'
    blocks, without forming the mostly constant d z / d x: (K, r, 9)."""
    out = np.zeros(G.shape[:2] + (9,))
    out[:, :, 2] = G[:, :, 6] * slope[:, None]
    out[:, :, 3:6] = G[:, :, 0:3]
    out[:, :, 6:9] = G[:, :, 3:6] @ dr3
    return out
