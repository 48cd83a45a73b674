"""Generate D_meta, train phi, evaluate, save: what ``drake-mlmpc train`` runs."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import List, Optional

from .basis import DisturbanceBasis
from .dataset import DatasetConfig, MetaDataset, generate_dataset
from .training import EvaluationRow, TrainingConfig, evaluate, format_evaluation, train_daiml


@dataclass(frozen=True)
class TrainOutput:
    basis: DisturbanceBasis
    evaluation: List[EvaluationRow]
    dataset_time: float
    training_time: float
    model_path: str
    dataset_path: Optional[str]


def train_model(output: str, dataset_config: DatasetConfig = DatasetConfig(),
                training_config: TrainingConfig = TrainingConfig(),
                dataset_path: Optional[str] = None, save_dataset: Optional[str] = None,
                progress: bool = True) -> TrainOutput:
    """Builds (or loads, from ``dataset_path``) D_meta, trains phi with DAIML, evaluates it
    on the held-out conditions and writes the model to ``output``."""
    start = time.perf_counter()
    if dataset_path is not None:
        dataset = MetaDataset.load(dataset_path)
    else:
        dataset = generate_dataset(dataset_config, progress=progress)
        if save_dataset is not None:
            os.makedirs(os.path.dirname(os.path.abspath(save_dataset)), exist_ok=True)
            dataset.save(save_dataset)
    dataset_time = time.perf_counter() - start
    result = train_daiml(dataset, training_config, progress=progress)
    rows = evaluate(result.basis, dataset, training_config.ridge)
    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    result.basis.save(output)
    return TrainOutput(result.basis, rows, dataset_time, result.wall_time, output,
                       dataset_path or save_dataset)


def report(out: TrainOutput) -> str:
    return "\n".join([
        format_evaluation(out.evaluation),
        f"data set: {out.dataset_time:.1f} s, DAIML training: {out.training_time:.1f} s, "
        f"Lipschitz bound of phi: {out.basis.lipschitz_bound():.3f} (gamma {out.basis.gamma:g})",
        f"wrote {out.model_path}"])
