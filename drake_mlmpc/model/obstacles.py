"""Obstacles as plain data: what a scenario holds and the planner keeps its plan out of.

Nothing here imports a solver, so that scenarios (and scenario files) are data that load
without Drake's optimisation stack; :mod:`drake_mlmpc.planner.problem` turns obstacles into
constraints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Obstacle:
    """An obstacle for the planner: a sphere, or a vertical cylinder of infinite height.

    Fields:
        centre: centre [m] (for a cylinder, its axis passes through it).
        radius: radius [m].
        kind: "sphere" or "cylinder".
    """

    centre: tuple
    radius: float
    kind: str = "cylinder"

    def __post_init__(self):
        c = np.asarray(self.centre, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"obstacle centre must be 3 finite values, got {self.centre!r}")
        object.__setattr__(self, "centre", tuple(float(v) for v in c))
        if not self.radius > 0:
            raise ValueError(f"obstacle radius must be positive, got {self.radius!r}")
        if self.kind not in ("sphere", "cylinder"):
            raise ValueError(f"obstacle kind must be 'sphere' or 'cylinder', got {self.kind!r}")

    def selector(self) -> np.ndarray:
        """The components of p - centre that count: all (sphere) or x, y (cylinder)."""
        return np.array([1.0, 1.0, 1.0 if self.kind == "sphere" else 0.0])

    def clearance(self, positions: np.ndarray, body_radius: float = 0.0) -> np.ndarray:
        """The clearance [m] of a body of ``body_radius`` centred at ``positions`` (K, 3):
        the distance from the centre to the obstacle's surface minus the body's radius
        (negative: a contact; 0, the default: a point)."""
        d = (np.atleast_2d(positions) - np.asarray(self.centre)) * self.selector()
        return np.linalg.norm(d, axis=1) - self.radius - body_radius

    def grown_radius(self, body_radius: float) -> float:
        """r + R [m]: the obstacle grown by a body of ``body_radius``, the radius the
        body's centre stays outside (the planner's obstacle rows add the tube to it)."""
        return self.radius + body_radius


def is_contact(clearance):
    """Whether a body clearance (:meth:`Obstacle.clearance`, [m]) is a contact: below zero,
    the body is inside the obstacle (element-wise for an array)."""
    return np.asarray(clearance) < 0
