"""The contraction metric M(x, x_d) = W^-1 of Problem 1, evaluated anywhere from a synthesized grid.

Problem 1 is solved pointwise on a regular grid of the variables A and B depend
on: the desired roll and pitch, the attitude error eta_tilde = eta - eta_d and
the planned thrust f_u. Yaw needs no grid axis: rotating p and v errors by
Rz(psi_d) maps the problem at yaw psi_d exactly onto the one at yaw 0, so
W_bar(psi_d) = T W_bar(0) T^T with T = diag(Rz, Rz, I3).

Between grid points W_bar and nu are interpolated multilinearly (a convex
combination of positive-definite matrices stays positive definite); outside
the grid the arguments are clamped to it. M = W^-1 = nu W_bar^-1.

Files are ``.npz`` read with ``allow_pickle=False``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np

from ..core.files import load_npz, save_npz, shipped, shipped_or
from ..model.params import QuadrotorParams

GRID_AXES = ("roll_d", "pitch_d", "roll_error", "pitch_error", "yaw_error", "thrust")
FORMAT_VERSION = 1


class MetricFileError(ValueError):
    """A metric file that cannot be used (corrupt, truncated or mismatched)."""


_CORNERS = {}


def _corner_offsets(n: int) -> np.ndarray:
    """The 2^n corners of a unit cell as 0/1 offsets, (2^n, n)."""
    if n not in _CORNERS:
        _CORNERS[n] = np.array(list(itertools.product((0, 1), repeat=n)), dtype=int)
    return _CORNERS[n]


def yaw_rotation_9(yaw: float) -> np.ndarray:
    """T = diag(Rz(yaw), Rz(yaw), I3) acting on the reduced state error."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = _IDENTITY_9.copy()
    T[0, 0] = T[1, 1] = T[3, 3] = T[4, 4] = c
    T[0, 1] = T[3, 4] = -s
    T[1, 0] = T[4, 3] = s
    return T


_IDENTITY_9 = np.eye(9)


def grid_coordinates(x: np.ndarray, x_d: np.ndarray, thrust: float) -> np.ndarray:
    """(roll_d, pitch_d, eta_tilde, f_u) of a state pair: the metric's arguments."""
    eta_d = np.asarray(x_d, dtype=float)[6:9]
    eta_t = np.asarray(x, dtype=float)[6:9] - eta_d
    return np.array([eta_d[0], eta_d[1], eta_t[0], eta_t[1], eta_t[2], float(thrust)])


@dataclass(frozen=True)
class ContractionMetric:
    """A synthesized metric: pointwise W_bar, nu on a grid, and the constant-metric baseline.

    Fields:
        axes: grid values of each of ``GRID_AXES`` (6 arrays).
        w_bar: (n_1, ..., n_6, 9, 9) pointwise W_bar.
        nu: (n_1, ..., n_6) pointwise nu = 1 / lambda_min(W).
        alpha: contraction rate the metric was synthesised for [1/s].
        constant_w_bar, constant_nu: one W_bar, nu valid on the whole grid at rate
            ``constant_alpha`` (None if infeasible for every candidate rate).
        input_weight: the weight R of K = R^-1 B^T M (4,).
        kind: "pointwise" (interpolated grid) or "constant".
        metadata: synthesis settings and results.
    """

    axes: Tuple[np.ndarray, ...]
    w_bar: np.ndarray
    nu: np.ndarray
    alpha: float
    constant_w_bar: Optional[np.ndarray]
    constant_nu: Optional[float]
    input_weight: np.ndarray
    kind: str = "pointwise"
    metadata: dict = field(default_factory=dict)
    constant_alpha: Optional[float] = None

    @property
    def rate(self) -> float:
        """The contraction rate of the metric in use: ``alpha`` or ``constant_alpha``."""
        return float(self.constant_alpha) if self.kind == "constant" else float(self.alpha)

    def __post_init__(self):
        _validate(self, "<in memory>")
        _prepare(self)

    @property
    def omega_chi(self) -> float:
        """Largest condition number omega_chi of W_bar over the grid (the pointwise metric)."""
        eig = np.linalg.eigvalsh(self.w_bar.reshape(-1, 9, 9))
        return float(np.max(eig[:, -1] / eig[:, 0]))

    @property
    def constant_omega_chi(self) -> Optional[float]:
        if self.constant_w_bar is None:
            return None
        eig = np.linalg.eigvalsh(self.constant_w_bar)
        return float(eig[-1] / eig[0])

    def with_kind(self, kind: str) -> "ContractionMetric":
        from dataclasses import replace
        if kind == "constant" and self.constant_w_bar is None:
            raise ValueError("this metric has no constant variant (it was infeasible)")
        return replace(self, kind=kind)

    def w_bar_and_nu(self, coords: np.ndarray) -> Tuple[np.ndarray, float]:
        """W_bar and nu at grid coordinates (yaw 0), multilinear between grid points."""
        if self.kind == "constant":
            if self.constant_w_bar is None:
                raise ValueError("this metric has no constant variant (it was infeasible)")
            return self.constant_w_bar, float(self.constant_nu)
        c = self._cache
        v = np.minimum(np.maximum(np.asarray(coords, dtype=float), c["lo"]), c["hi"])
        if c["uniform"]:
            s = (v - c["lo"]) / c["step"]
            lows = np.minimum(s.astype(int), c["last_cell"])
            fracs = s - lows
        else:
            lows, fracs = np.zeros(len(v), dtype=int), np.zeros(len(v))
            for d, axis in enumerate(self.axes):
                if len(axis) > 1:
                    i = min(max(int(np.searchsorted(axis, v[d])) - 1, 0), len(axis) - 2)
                    lows[d], fracs[d] = i, (v[d] - axis[i]) / (axis[i + 1] - axis[i])
        flat = c["corner_flat"] + lows @ c["strides"]
        # Each corner's weight: the product over the axes of f (its upper neighbour) or 1 - f.
        weights = np.prod(np.where(c["upper"], fracs, 1.0 - fracs), axis=1)
        W = (weights @ c["w_flat"][flat]).reshape(9, 9)
        return W, float(weights @ c["nu_flat"][flat])


    def metric(self, x: np.ndarray, x_d: np.ndarray, thrust: Optional[float] = None,
               params: QuadrotorParams = QuadrotorParams()) -> np.ndarray:
        """M(x, x_d) = nu W_bar^-1 (9 x 9); ``thrust``: u_d's f_u (default: hover)."""
        thrust = params.hover_thrust if thrust is None else thrust
        W, nu = self.w_bar_and_nu(grid_coordinates(x, x_d, thrust))
        T = yaw_rotation_9(float(np.asarray(x_d)[8]))
        M0 = nu * np.linalg.inv(W)
        return T @ M0 @ T.T

    def __call__(self, x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """M(x, x_d) at hover thrust: the estimator's metric callable."""
        return self.metric(x, x_d)

    # -- files ---------------------------------------------------------------
    def save(self, path: str) -> None:
        arrays = {f"axis{i}": a for i, a in enumerate(self.axes)}
        arrays.update(w_bar=self.w_bar, nu=self.nu, input_weight=self.input_weight)
        if self.constant_w_bar is not None:
            arrays["constant_w_bar"] = self.constant_w_bar
            arrays["constant_nu"] = np.array(self.constant_nu)
        meta = dict(self.metadata, format_version=FORMAT_VERSION, alpha=float(self.alpha),
                    kind=self.kind, constant_alpha=self.constant_alpha)
        save_npz(path, arrays, meta)

    @staticmethod
    def load(path: str) -> "ContractionMetric":
        """Loads a metric file; raises :class:`MetricFileError` naming the file and the problem."""
        arrays, meta = load_npz(path, MetricFileError, "metric", FORMAT_VERSION,
                                required=[f"axis{i}" for i in range(len(GRID_AXES))]
                                + ["w_bar", "nu", "input_weight"])
        try:
            alpha = float(meta["alpha"])
        except (ValueError, KeyError, TypeError) as err:
            raise MetricFileError(f"{path}: bad metadata ({err})") from err
        metric = ContractionMetric.__new__(ContractionMetric)
        fields = dict(axes=tuple(arrays[f"axis{i}"] for i in range(len(GRID_AXES))),
                      w_bar=arrays["w_bar"], nu=arrays["nu"], alpha=alpha,
                      constant_w_bar=arrays.get("constant_w_bar"),
                      constant_nu=(float(arrays["constant_nu"]) if "constant_nu" in arrays else None),
                      input_weight=arrays["input_weight"], kind=meta.get("kind", "pointwise"),
                      metadata=meta, constant_alpha=meta.get("constant_alpha"))
        for k, v in fields.items():
            object.__setattr__(metric, k, v)
        _validate(metric, path)
        _prepare(metric)
        return metric


def _prepare(m: "ContractionMetric") -> None:
    """Precomputes what the multilinear interpolation needs (not part of the data)."""
    shape = tuple(len(a) for a in m.axes)
    corners = _corner_offsets(len(shape)) * np.array([1 if n > 1 else 0 for n in shape])
    strides = np.array([int(np.prod(shape[d + 1:])) for d in range(len(shape))])
    steps = np.array([(a[-1] - a[0]) / (len(a) - 1) if len(a) > 1 else 1.0 for a in m.axes])
    uniform = all(len(a) < 3 or np.allclose(np.diff(a), np.diff(a)[0]) for a in m.axes)
    object.__setattr__(m, "_cache", {
        "lo": np.array([a[0] for a in m.axes]), "hi": np.array([a[-1] for a in m.axes]),
        "step": steps, "uniform": uniform, "strides": strides,
        "upper": _corner_offsets(len(shape)).astype(bool),        # a corner's upper axes
        "last_cell": np.maximum(np.array(shape) - 2, 0),          # the last cell's low index
        "corner_flat": corners @ strides, "w_flat": m.w_bar.reshape(-1, 81),
        "nu_flat": m.nu.reshape(-1)})


def _validate(m: "ContractionMetric", where: str) -> None:
    if len(m.axes) != len(GRID_AXES):
        raise MetricFileError(f"{where}: {len(m.axes)} grid axes, expected {len(GRID_AXES)}")
    shape = tuple(len(a) for a in m.axes)
    for name, a in zip(GRID_AXES, m.axes):
        if np.ndim(a) != 1 or len(a) < 1 or np.any(np.diff(a) <= 0):
            raise MetricFileError(f"{where}: grid axis {name} must be increasing, got {a!r}")
    if np.shape(m.w_bar) != shape + (9, 9):
        raise MetricFileError(f"{where}: w_bar has shape {np.shape(m.w_bar)}, expected {shape + (9, 9)}")
    if np.shape(m.nu) != shape:
        raise MetricFileError(f"{where}: nu has shape {np.shape(m.nu)}, expected {shape}")
    if np.shape(m.input_weight) != (4,) or np.min(m.input_weight) <= 0:
        raise MetricFileError(f"{where}: input_weight must be 4 positive values, got {m.input_weight!r}")
    if m.constant_w_bar is not None and np.shape(m.constant_w_bar) != (9, 9):
        raise MetricFileError(f"{where}: constant_w_bar has shape {np.shape(m.constant_w_bar)}, "
                              "expected (9, 9)")
    if not (np.all(np.isfinite(m.w_bar)) and np.all(np.isfinite(m.nu))):
        raise MetricFileError(f"{where}: non-finite metric values")
    if m.kind not in ("pointwise", "constant"):
        raise MetricFileError(f"{where}: kind must be 'pointwise' or 'constant', got {m.kind!r}")
    if not m.alpha > 0:
        raise MetricFileError(f"{where}: alpha must be positive, got {m.alpha!r}")


SHIPPED_NAME = "contraction_metric.npz"
SHIPPED_METRIC = shipped(SHIPPED_NAME)


def load_shipped_metric() -> ContractionMetric:
    """The metric shipped with the package (``drake-mlmpc ccm`` regenerates it)."""
    return ContractionMetric.load(SHIPPED_METRIC)


def load_metric(path: Optional[str] = None) -> ContractionMetric:
    """The metric in the file ``path`` (written by ``drake-mlmpc ccm``; None: the shipped
    one); raises :class:`MetricFileError` naming the file if it cannot be used."""
    return ContractionMetric.load(shipped_or(path, SHIPPED_NAME))
