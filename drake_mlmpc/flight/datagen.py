"""D_meta by flying: each wind condition's two segments flown by the nominal tracking stack
(a Drake diagram), measured as a real vehicle would be (:func:`~drake_mlmpc.learning.dataset.measure`),
then DAIML training and the model file: what ``drake-mlmpc train`` runs.

It sits above :mod:`drake_mlmpc.diagrams` so that :mod:`drake_mlmpc.learning` stays a pure
model package (data, network, training, numpy inference) that imports no system or diagram.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, replace
from typing import Dict, Iterator, List, Optional, Tuple

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from ..diagrams.wiring import add_vehicle
from ..learning.basis import DisturbanceBasis
from ..learning.dataset import FIELDS, DatasetConfig, MetaDataset, measure
from ..learning.training import (EvaluationRow, TrainingConfig, evaluate, format_evaluation,
                                 train_daiml)
from ..model.params import (AeroParams, AttitudeGains, GroundEffectParams, QuadrotorParams,
                            TrackingGains, WindProfile)
from ..model.trajectories import PlatformMotion, random_sum_of_sines
from ..systems.references import FlatnessPlanner, MovingPlatform


def fly_segment(trajectory, wind: WindProfile, duration: float, params: QuadrotorParams,
                platform: Optional[PlatformMotion] = None, sample_period: float = 0.01,
                aero: AeroParams = AeroParams(), ground: GroundEffectParams = GroundEffectParams(),
                tracking: TrackingGains = TrackingGains(),
                attitude: AttitudeGains = AttitudeGains()) -> Dict[str, np.ndarray]:
    """Flies ``trajectory`` with the nominal tracking stack; returns the true logged signals."""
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


def flights(config: DatasetConfig, params: QuadrotorParams, rng: np.random.Generator,
            sample_period: Optional[float] = None
            ) -> Iterator[Tuple[int, WindProfile, int, Dict[str, np.ndarray]]]:
    """D_meta's flights in order: (condition, wind, segment, true logged signals) of each
    condition's two segments, their trajectories and platforms drawn from ``rng``.

    Lazy: a consumer that draws from ``rng`` between two flights (as :func:`measure` draws
    the sensor noise) draws exactly where :func:`generate_dataset` does, so every consumer
    that draws the same flies the same trajectories."""
    for i, wind in enumerate(config.conditions()):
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
            yield i, wind, seg, fly_segment(trajectory, wind, duration, params, plat,
                                            sample_period or config.sample_period)


def generate_dataset(config: DatasetConfig = DatasetConfig(),
                     params: QuadrotorParams = QuadrotorParams(),
                     progress: bool = True) -> MetaDataset:
    """Flies every condition's two segments and assembles D_meta."""
    winds = config.conditions()
    rng = np.random.default_rng(config.seed)
    parts = {k: [] for k in FIELDS}
    from ..core.progress import Progress
    bar = Progress(2 * len(winds), "D_meta", "segment", enabled=progress)
    for i, wind, seg, signals in flights(config, params, rng):
        m = measure(signals, params, config, rng)
        for k in ("state", "input", "surface", "residual", "true_force", "time"):
            parts[k].append(m[k])
        parts["condition"].append(np.full(len(m["time"]), i))
        parts["segment"].append(np.full(len(m["time"]), seg))
        bar.update(1, wind=f"{wind.speed:g} m/s")
    bar.close()
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    return MetaDataset(**arrays, config=config, winds=tuple(winds))


# -- D_meta's flights as PX4 logs -------------------------------------------------------

#: Sensor noise of simulated logs, std per state block [p (m), v (m/s), eta (rad), omega
#: (rad/s)]: none, D_meta's own, and the campaigns' (a motion-capture-grade estimate).
LOG_NOISE = {"none": (0.0, 0.0, 0.0, 0.0), "dataset": None,
             "campaign": (0.005, 0.02, 0.003, 0.02)}
#: The simulated estimator's lag: its outputs are the state this long before [s].
ESTIMATOR_LAG = 0.01


@dataclass(frozen=True)
class SimulatedLog:
    path: str
    label: str
    held_out: bool


def write_flight_logs(directory: str, config: DatasetConfig = DatasetConfig(),
                      params: QuadrotorParams = QuadrotorParams(), noise: str = "dataset",
                      lag: float = ESTIMATOR_LAG, progress: bool = True) -> List[SimulatedLog]:
    """Flies D_meta's conditions (the very trajectories, platforms and winds of
    :func:`generate_dataset` with ``config``) and writes each condition's two segments as one
    PX4 ULog (``condition-<i>-wind-<speed>.ulg``), with sensor noise (``noise``: a key of
    :data:`LOG_NOISE`) and the estimator's ``lag`` [s]."""
    from ..flightlogs.px4 import simulated_topics, write_simulated_ulog
    if noise not in LOG_NOISE:
        raise ValueError(f"noise must be one of {sorted(LOG_NOISE)}, got {noise!r}")
    if not lag >= 0:
        raise ValueError(f"lag must be non-negative, got {lag!r}")
    levels = LOG_NOISE[noise] or (config.position_noise, config.velocity_noise,
                                  config.attitude_noise, config.rate_noise)
    std = np.repeat(levels, 3)
    rng = np.random.default_rng(config.seed)
    sampling = np.random.default_rng(config.seed + 104729)  # topics' phases and drops
    os.makedirs(directory, exist_ok=True)
    from ..core.progress import Progress
    winds = config.conditions()
    bar = Progress(2 * len(winds), "flight logs", "segment", enabled=progress)
    pending, out = [], []
    for i, wind, seg, signals in flights(config, params, rng):
        # the same draws as measure(): the next condition flies D_meta's trajectories
        pending.append({**signals, "noise": rng.standard_normal(signals["state"].shape)})
        bar.update(1, wind=f"{wind.speed:g} m/s")
        if seg == 1:
            label = f"wind-{wind.speed:g}"
            path = os.path.join(directory, f"condition-{i}-{label}.ulg")
            write_simulated_ulog(path, simulated_topics(pending, params, std, lag, sampling),
                                 info={"sim_wind_speed": f"{wind.speed:g}",
                                       "sim_noise": noise, "sim_estimator_lag": f"{lag:g}"})
            out.append(SimulatedLog(path, label, i >= config.num_train))
            pending = []
    bar.close()
    return out


# -- what `drake-mlmpc train` runs ------------------------------------------------------

@dataclass(frozen=True)
class TrainOutput:
    basis: DisturbanceBasis
    evaluation: List[EvaluationRow]
    dataset_time: float
    training_time: float
    model_path: str
    dataset_path: Optional[str]
    #: Per restart: (training seed, held-out MSE against y [N^2], against the true force).
    restarts: Tuple[Tuple[int, float, float], ...] = ()


def train_model(output: str, dataset_config: DatasetConfig = DatasetConfig(),
                training_config: TrainingConfig = TrainingConfig(),
                dataset_path: Optional[str] = None, save_dataset: Optional[str] = None,
                progress: bool = True, restarts: int = 1) -> TrainOutput:
    """Builds (or loads, from ``dataset_path``) D_meta, trains phi with DAIML, evaluates it
    on the held-out conditions and writes the model to ``output``.

    With ``restarts`` > 1, DAIML is run with training seeds seed, seed + 1, ... and the phi
    kept is the one whose adapted prediction has the lowest MSE against the *measured*
    residual y on the held-out conditions (what a real vehicle's logs give; the true force
    is not used): DAIML's own randomness moves the flown RMSE by up to a quarter
    (docs/flight-logs.md)."""
    if restarts < 1:
        raise ValueError(f"restarts must be >= 1, got {restarts!r}")
    start = time.perf_counter()
    if dataset_path is not None:
        dataset = MetaDataset.load(dataset_path)
    else:
        dataset = generate_dataset(dataset_config, progress=progress)
        if save_dataset is not None:
            os.makedirs(os.path.dirname(os.path.abspath(save_dataset)), exist_ok=True)
            dataset.save(save_dataset)
    dataset_time = time.perf_counter() - start
    if restarts > 1 and not dataset.test_conditions:
        raise ValueError("--restarts chooses phi on held-out conditions, and this data set "
                         "holds none out (dataset ... --held-out NAME)")
    best, tried, wall = None, [], 0.0
    for k in range(restarts):
        config = replace(training_config, seed=training_config.seed + k)
        result = train_daiml(dataset, config, progress=progress)
        wall += result.wall_time
        rows = evaluate(result.basis, dataset, training_config.ridge)
        held = [r for r in rows if r.held_out]
        score = float(np.mean([r.adapted for r in held])) if held else float("nan")
        truth = float(np.mean([r.adapted_true for r in held])) if held else float("nan")
        tried.append((config.seed, score, truth))
        if best is None or score < best[0]:
            best = (score, result, rows)
    _, result, rows = best
    basis = result.basis
    if restarts > 1:
        basis = replace(basis, metadata=dict(basis.metadata, restarts=[
            {"seed": s, "held_out_mse_y": m, "held_out_mse_true": t} for s, m, t in tried]))
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    basis.save(output)
    return TrainOutput(basis, rows, dataset_time, wall, output,
                       dataset_path or save_dataset, tuple(tried) if restarts > 1 else ())


def report(out: TrainOutput) -> str:
    kept = min(out.restarts, key=lambda r: r[1]) if out.restarts else None
    restarts = [f"restart with training seed {s}: held-out MSE {m:.4f} N^2 against y "
                f"({t:.4f} against the true force)" + ("   <- kept" if (s, m, t) == kept else "")
                for s, m, t in out.restarts]
    return "\n".join(restarts + [
        format_evaluation(out.evaluation),
        f"data set: {out.dataset_time:.1f} s, DAIML training: {out.training_time:.1f} s, "
        f"Lipschitz bound of phi: {out.basis.lipschitz_bound():.3f} (gamma {out.basis.gamma:g})",
        f"wrote {out.model_path}"])
