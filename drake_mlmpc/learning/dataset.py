"""The meta data set D_meta: flights under M wind conditions, recorded as a real vehicle would.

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

import json
import math
import sys
import time
from dataclasses import asdict, dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..adaptation import measured_residual
from ..dynamics import thrust_direction
from ..params import (AeroParams, AttitudeGains, GroundEffectParams, QuadrotorParams,
                      TrackingGains, WindProfile)
from ..references import PlatformMotion, random_sum_of_sines
from ..systems.references import FlatnessPlanner, MovingPlatform

FIELDS = ("state", "input", "surface", "residual", "true_force", "condition", "segment", "time")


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
    """D_meta as arrays (one row per sample) plus the configuration that generated it."""

    state: np.ndarray        # (N, 12) measured state
    input: np.ndarray        # (N, 4) applied [f_u, tau_u]
    surface: np.ndarray      # (N, 6) x_r: surface position and velocity
    residual: np.ndarray     # (N, 3) y [N]
    true_force: np.ndarray   # (N, 3) the true disturbance [N], evaluation only
    condition: np.ndarray    # (N,) condition index
    segment: np.ndarray      # (N,) 0 ground, 1 platform
    time: np.ndarray         # (N,) time within the segment [s]
    config: DatasetConfig
    winds: Tuple[WindProfile, ...]

    @property
    def train_conditions(self) -> List[int]:
        return list(range(self.config.num_train))

    @property
    def test_conditions(self) -> List[int]:
        return list(range(self.config.num_train, len(self.winds)))

    def rows(self, condition: int) -> np.ndarray:
        return np.flatnonzero(self.condition == condition)

    def save(self, path: str) -> None:
        meta = {"config": asdict(self.config), "winds": [asdict(w) for w in self.winds]}
        np.savez_compressed(path, **{k: getattr(self, k) for k in FIELDS},
                            metadata=np.array(json.dumps(meta)))

    @staticmethod
    def load(path: str) -> "MetaDataset":
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        missing = [k for k in FIELDS + ("metadata",) if k not in arrays]
        if missing:
            raise ValueError(f"{path}: not a meta data set, missing {missing}")
        meta = json.loads(str(arrays["metadata"]))
        cfg = meta["config"]
        for key in ("train_speeds", "test_speeds", "lowest_pass"):
            cfg[key] = tuple(cfg[key])
        winds = tuple(WindProfile(**{**w, "direction": tuple(w["direction"])}) for w in meta["winds"])
        return MetaDataset(**{k: arrays[k] for k in FIELDS}, config=DatasetConfig(**cfg),
                           winds=winds)


def _progress(done: int, total: int, label: str, start: float) -> None:
    width = 30
    filled = int(width * done / total)
    sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<24}"
                     f" {time.perf_counter() - start:6.1f} s")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def fly_segment(trajectory, wind: WindProfile, duration: float, params: QuadrotorParams,
                platform: Optional[PlatformMotion] = None, sample_period: float = 0.01,
                aero: AeroParams = AeroParams(), ground: GroundEffectParams = GroundEffectParams(),
                tracking: TrackingGains = TrackingGains(),
                attitude: AttitudeGains = AttitudeGains()) -> Dict[str, np.ndarray]:
    """Flies ``trajectory`` with the nominal tracking stack; returns the true logged signals."""
    from ..diagrams.nominal import add_vehicle
    builder = DiagramBuilder()
    if platform is not None:
        ground = GroundEffectParams(ground.min_height, platform.radius, ground.enabled)
        surface = builder.AddSystem(MovingPlatform(platform))
    planner = builder.AddSystem(FlatnessPlanner(trajectory, params))
    vehicle = add_vehicle(builder, params, wind, aero, ground, tracking, attitude,
                          planner.GetOutputPort("desired_state"),
                          planner.GetOutputPort("desired_input"),
                          surface.GetOutputPort("surface_state") if platform is not None else None)
    plant = vehicle.plant
    logs = {"state": LogVectorOutput(plant.get_output_port(), builder, sample_period),
            "input": LogVectorOutput(vehicle.attitude.GetOutputPort("thrust_torque"), builder, sample_period),
            "true_force": LogVectorOutput(vehicle.disturbance.GetOutputPort("disturbance_force"),
                                          builder, sample_period)}
    if platform is not None:
        logs["surface"] = LogVectorOutput(surface.GetOutputPort("surface_state"), builder,
                                          sample_period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    x0 = np.zeros(12)
    x0[:9] = trajectory.sample(0.0)[0]
    plant.set_initial_state(plant.GetMyMutableContextFromRoot(context), x0)
    simulator.get_mutable_integrator().set_maximum_step_size(sample_period)
    simulator.AdvanceTo(duration)
    out = {k: log.FindLog(context).data().T for k, log in logs.items()}
    n = min(len(v) for v in out.values())
    out = {k: v[:n] for k, v in out.items()}
    out["time"] = logs["state"].FindLog(context).sample_times()[:n]
    if platform is None:
        out["surface"] = np.zeros((n, 6))
    return out


def measure(signals: Dict[str, np.ndarray], params: QuadrotorParams, config: DatasetConfig,
            rng: np.random.Generator) -> Dict[str, np.ndarray]:
    """Adds sensor noise and computes the residual y from the measured state only."""
    x = signals["state"]
    n = len(x)
    noise = np.concatenate([np.full(3, config.position_noise), np.full(3, config.velocity_noise),
                            np.full(3, config.attitude_noise), np.full(3, config.rate_noise)])
    measured = x + rng.standard_normal(x.shape) * noise
    w = config.fd_half_window
    dt = config.sample_period
    thrust_vec = thrust_direction(measured[:, 6:9]) * signals["input"][:, 0:1]
    kernel = np.ones(2 * w + 1) / (2 * w + 1)
    mean_thrust = np.column_stack([np.convolve(thrust_vec[:, i], kernel, mode="valid")
                                   for i in range(3)])
    dv = measured[2 * w:, 3:6] - measured[:-2 * w, 3:6]
    y = measured_residual(dv, 2 * w * dt, mean_thrust, params)
    keep = slice(w, n - w)
    return {"state": measured[keep], "input": signals["input"][keep],
            "surface": signals["surface"][keep], "residual": y,
            "true_force": signals["true_force"][keep], "time": signals["time"][keep]}


def generate_dataset(config: DatasetConfig = DatasetConfig(),
                     params: QuadrotorParams = QuadrotorParams(),
                     progress: bool = True) -> MetaDataset:
    """Flies every condition's two segments and assembles D_meta."""
    winds = config.conditions()
    rng = np.random.default_rng(config.seed)
    parts = {k: [] for k in FIELDS}
    start = time.perf_counter()
    total = 2 * len(winds)
    for i, wind in enumerate(winds):
        lowest = rng.uniform(*config.lowest_pass)
        segments = [
            (0, random_sum_of_sines(rng, lowest, lowest + rng.uniform(0.8, 1.4),
                                    config.ground_duration, gravity=params.gravity),
             None, config.ground_duration),
        ]
        angle = rng.uniform(0, 2 * math.pi)
        speed = rng.uniform(0.0, 0.6)
        platform = PlatformMotion(
            start=(0.0, 0.0, rng.uniform(0.0, 0.3)),
            velocity=(speed * math.cos(angle), speed * math.sin(angle), 0.0),
            heave_amplitude=rng.uniform(0.0, 0.05), heave_frequency=rng.uniform(0.1, 0.4),
            radius=0.6, start_height=rng.uniform(0.8, 1.2), descent_rate=rng.uniform(0.15, 0.3),
            final_height=rng.uniform(0.07, 0.12), gravity=params.gravity)
        segments.append((1, platform, platform, config.platform_duration))
        for seg, trajectory, plat, duration in segments:
            if progress:
                _progress(2 * i + seg, total, f"wind {wind.speed:g} m/s seg {seg}", start)
            signals = fly_segment(trajectory, wind, duration, params, plat, config.sample_period)
            m = measure(signals, params, config, rng)
            for k in ("state", "input", "surface", "residual", "true_force", "time"):
                parts[k].append(m[k])
            parts["condition"].append(np.full(len(m["time"]), i))
            parts["segment"].append(np.full(len(m["time"]), seg))
    if progress:
        _progress(total, total, "done", start)
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    return MetaDataset(**arrays, config=config, winds=tuple(winds))
