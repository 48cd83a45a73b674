"""The meta data set D_meta as data: its configuration, its arrays, and how a flight's logs
become samples (:func:`measure`). The flights themselves are :mod:`drake_mlmpc.flight.datagen`'s.

Each condition i (a constant wind of given speed and direction) flies two
segments with the nominal tracking stack (position PD + geometric attitude
loop; the reference is flown as it is, with its flat input as feed-forward,
since it is dynamically feasible):

1. a random smooth trajectory over the ground plane that dips to a few
   centimetres above it (ground effect), and
2. a descent onto a moving, heaving platform (ground effect over a moving x_r).

Each 100 Hz sample keeps the *measured* state (true state plus Gaussian sensor
noise), the applied input [f_u, tau_u], x_r (the surface's position and
velocity), and the residual y of eq. (D_i_dataset), computed from the measured
state only: the velocity is central-differenced over +-``fd_half_window``
samples and y = m dv/dt - (R(eta) e3 f_u - m g e3) with the thrust term averaged
over the same window. The true disturbance force is stored for evaluation only.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from ..model.adaptation import measured_residual
from ..model.dynamics import thrust_direction
from ..core.files import load_npz, save_npz
from ..model.params import QuadrotorParams, WindProfile

FIELDS = ("state", "input", "surface", "residual", "true_force", "condition", "segment", "time")
#: Layout of a data-set file; bump on any change (2: conditions without a configuration,
#: from flight logs: labels, held-out conditions, provenance).
FORMAT_VERSION = 2


class DatasetFileError(ValueError):
    """A D_meta file that cannot be used (corrupt, truncated or of another layout)."""


@dataclass(frozen=True)
class DatasetConfig:
    """How D_meta is generated. Deterministic given ``seed``.

    Fields:
        seed: seeds trajectories, wind directions and sensor noise.
        train_speeds: wind speeds of the training conditions [m/s].
        test_speeds: wind speeds of the held-out conditions [m/s]; at least one
            is absent from ``train_speeds``.
        ground_duration: length of the random-trajectory segment [s].
        platform_duration: length of the platform-descent segment [s].
        lowest_pass: range of the random trajectories' lowest height [m].
        sample_period: logging period [s].
        position_noise [m], velocity_noise [m/s], attitude_noise [rad],
        rate_noise [rad/s]: standard deviations of the sensor noise.
        fd_half_window: samples each side of the central velocity difference.
    """

    seed: int = 0
    train_speeds: Tuple[float, ...] = (0.0, 3.0, 6.0, 9.0, 12.0, 14.0)
    test_speeds: Tuple[float, ...] = (4.5, 10.5)
    ground_duration: float = 20.0
    platform_duration: float = 8.0
    lowest_pass: Tuple[float, float] = (0.08, 0.16)
    sample_period: float = 0.01
    position_noise: float = 0.002
    velocity_noise: float = 0.01
    attitude_noise: float = 0.002
    rate_noise: float = 0.005
    fd_half_window: int = 2

    def __post_init__(self):
        if len(self.train_speeds) < 2:
            raise ValueError(f"need at least two training conditions, got {self.train_speeds!r}")
        if min(self.train_speeds + self.test_speeds) < 0:
            raise ValueError("wind speeds must be non-negative")
        if self.fd_half_window < 1:
            raise ValueError(f"fd_half_window must be >= 1, got {self.fd_half_window!r}")

    def conditions(self) -> List[WindProfile]:
        """One constant wind per condition, training conditions first, directions from the seed."""
        rng = np.random.default_rng(self.seed + 7919)
        winds = []
        for speed in self.train_speeds + self.test_speeds:
            angle = rng.uniform(0.0, 2.0 * math.pi)
            winds.append(WindProfile(kind="constant", speed=float(speed),
                                     direction=(math.cos(angle), math.sin(angle), 0.0)))
        return winds

    @property
    def num_train(self) -> int:
        return len(self.train_speeds)


@dataclass(frozen=True)
class MetaDataset:
    """D_meta as arrays (one row per sample) plus where it came from.

    A simulated D_meta (:func:`drake_mlmpc.flight.datagen.generate_dataset`) carries the
    configuration that generated it and each condition's wind; one read from flight logs
    (:mod:`drake_mlmpc.flightlogs`) has no configuration, unknown winds (None) and
    ``true_force`` NaN unless the log recorded it, and names its conditions in ``labels``.
    """

    state: np.ndarray        # (N, 12) measured state
    input: np.ndarray        # (N, 4) applied [f_u, tau_u]
    surface: np.ndarray      # (N, 6) x_r: surface position and velocity
    residual: np.ndarray     # (N, 3) y [N]
    true_force: np.ndarray   # (N, 3) the true disturbance [N], evaluation only (NaN: unknown)
    condition: np.ndarray    # (N,) condition index
    segment: np.ndarray      # (N,) simulated: 0 ground, 1 platform; logs: airborne segment
    time: np.ndarray         # (N,) time within the segment [s]
    config: Optional[DatasetConfig]
    winds: Tuple[Optional[WindProfile], ...]
    #: Each condition's name (default: its wind speed).
    labels: Tuple[str, ...] = ()
    #: Conditions kept out of training for evaluation (None: the configuration's test speeds).
    held_out: Optional[Tuple[int, ...]] = None
    #: Where the samples came from (files, vehicle mass, ...), as recorded in the file.
    provenance: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.config is None and self.held_out is None:
            object.__setattr__(self, "held_out", ())
        if not self.labels:
            object.__setattr__(self, "labels", tuple(
                f"wind {w.speed:g} m/s" if w is not None else f"condition {i}"
                for i, w in enumerate(self.winds)))
        if len(self.labels) != len(self.winds):
            raise ValueError(f"{len(self.labels)} labels for {len(self.winds)} conditions")

    @property
    def num_conditions(self) -> int:
        return len(self.winds)

    @property
    def train_conditions(self) -> List[int]:
        if self.held_out is None:
            return list(range(self.config.num_train))
        return [c for c in range(self.num_conditions) if c not in self.held_out]

    @property
    def test_conditions(self) -> List[int]:
        if self.held_out is None:
            return list(range(self.config.num_train, self.num_conditions))
        return sorted(self.held_out)

    def rows(self, condition: int) -> np.ndarray:
        return np.flatnonzero(self.condition == condition)

    def save(self, path: str) -> None:
        """Writes the data set (npz arrays + JSON metadata, atomically)."""
        meta = {"format_version": FORMAT_VERSION,
                "config": None if self.config is None else asdict(self.config),
                "winds": [None if w is None else asdict(w) for w in self.winds],
                "labels": list(self.labels),
                "held_out": None if self.held_out is None else list(self.held_out),
                "provenance": self.provenance}
        save_npz(path, {k: getattr(self, k) for k in FIELDS}, meta)

    @staticmethod
    def load(path: str) -> "MetaDataset":
        """Reads a file written by :meth:`save`; raises :class:`DatasetFileError` naming the
        file and the problem."""
        arrays, meta = load_npz(path, DatasetFileError, "D_meta data-set", FORMAT_VERSION)
        missing = [k for k in FIELDS if k not in arrays]
        if missing:
            raise DatasetFileError(f"{path}: not a D_meta data-set file, missing {missing}")
        n = len(arrays["time"])
        bad = [k for k in FIELDS if len(arrays[k]) != n]
        if bad:
            raise DatasetFileError(f"{path}: arrays {bad} do not have the {n} rows of 'time'")
        try:
            config = None
            if meta["config"] is not None:
                cfg = dict(meta["config"])
                for key in ("train_speeds", "test_speeds", "lowest_pass"):
                    cfg[key] = tuple(cfg[key])
                config = DatasetConfig(**cfg)
            winds = tuple(None if w is None else
                          WindProfile(**{**w, "direction": tuple(w["direction"])})
                          for w in meta["winds"])
            held = meta.get("held_out")
            dataset = MetaDataset(**{k: arrays[k] for k in FIELDS}, config=config, winds=winds,
                                  labels=tuple(meta.get("labels", ())),
                                  held_out=None if held is None else tuple(held),
                                  provenance=dict(meta.get("provenance", {})))
        except (KeyError, TypeError, ValueError) as err:
            raise DatasetFileError(f"{path}: bad metadata ({type(err).__name__}: {err})") from err
        conditions = np.unique(dataset.condition)
        if len(conditions) and (conditions.min() < 0 or conditions.max() >= len(winds)):
            raise DatasetFileError(f"{path}: condition indices {conditions.tolist()} for "
                                   f"{len(winds)} conditions")
        return dataset


def measure(signals: Dict[str, np.ndarray], params: QuadrotorParams, config: DatasetConfig,
            rng: np.random.Generator) -> Dict[str, np.ndarray]:
    """Adds sensor noise and computes the residual y from the measured state only."""
    x = signals["state"]
    noise = np.concatenate([np.full(3, config.position_noise), np.full(3, config.velocity_noise),
                            np.full(3, config.attitude_noise), np.full(3, config.rate_noise)])
    measured = x + rng.standard_normal(x.shape) * noise
    return residual_samples({**signals, "state": measured}, params, config.sample_period,
                            config.fd_half_window)


def residual_samples(signals: Dict[str, np.ndarray], params: QuadrotorParams,
                     sample_period: float, fd_half_window: int) -> Dict[str, np.ndarray]:
    """The samples of one segment with their residual y
    (:func:`~drake_mlmpc.model.adaptation.measured_residual`), from the measured state
    (``signals["state"]``, (n, 12) on a uniform time base of ``sample_period``) and the
    applied input: the velocity central-differenced over +-``fd_half_window`` samples,
    the thrust vector R(eta) e3 f_u averaged over the same window. The first and last
    ``fd_half_window`` samples, which have no full window, are dropped from every array.

    The simulator's D_meta (:func:`measure`) and flight logs
    (:mod:`drake_mlmpc.flightlogs`) both make their samples here.
    """
    measured = signals["state"]
    n = len(measured)
    w = fd_half_window
    if n <= 2 * w:
        raise ValueError(f"a segment of {n} samples is too short for a window of "
                         f"+-{w} samples")
    thrust_vec = thrust_direction(measured[:, 6:9]) * signals["input"][:, 0:1]
    kernel = np.ones(2 * w + 1) / (2 * w + 1)
    mean_thrust = np.column_stack([np.convolve(thrust_vec[:, i], kernel, mode="valid")
                                   for i in range(3)])
    dv = measured[2 * w:, 3:6] - measured[:-2 * w, 3:6]
    y = measured_residual(dv, 2 * w * sample_period, mean_thrust, params)
    keep = slice(w, n - w)
    return {"state": measured[keep], "input": signals["input"][keep],
            "surface": signals["surface"][keep], "residual": y,
            "true_force": signals["true_force"][keep], "time": signals["time"][keep]}
