"""What ``drake-mlmpc dataset`` prints: per condition, what the logs gave."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..learning.dataset import MetaDataset


def residual_rmse(dataset: MetaDataset, rows=None) -> float:
    """RMSE [N] of the residual y against the true force (NaN where the force is unknown):
    sqrt(mean |y - f|^2) over the rows."""
    rows = slice(None) if rows is None else rows
    e = dataset.residual[rows] - dataset.true_force[rows]
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1)))) if len(e) else float("nan")


def format_dataset(dataset: MetaDataset, notes: Sequence[str], mass_given: bool = True) -> str:
    """The table of a D_meta read from logs, then the notes of what was dropped."""
    rate = dataset.provenance.get("rate", float("nan"))
    lines = [f"{'condition':<16}{'split':>9}{'segments':>9}{'samples':>9}{'time s':>8}"
             f"{'|y| rms N':>11}{'y-f rmse N':>12}"]
    for c, label in enumerate(dataset.labels):
        r = dataset.rows(c)
        y = dataset.residual[r]
        known = np.all(np.isfinite(dataset.true_force[r]))
        rmse = f"{residual_rmse(dataset, r):.4f}" if known and len(r) else "unknown"
        lines.append(f"{label:<16}{'held-out' if c in dataset.test_conditions else 'train':>9}"
                     f"{len(np.unique(dataset.segment[r])):>9}{len(r):>9}"
                     f"{len(r) / rate:>8.1f}{np.sqrt(np.mean(np.sum(y * y, axis=1))):>11.3f}"
                     f"{rmse:>12}")
    lines.append("y: the residual of eq. (D_i_dataset) from the logged state and thrust; "
                 "y-f: against the true force, where the log recorded one (simulated logs).")
    mass = dataset.provenance.get("mass")
    lines.append(f"vehicle mass {mass:g} kg" + ("" if mass_given else
                 " (the library's vehicle: give --mass for yours)"))
    lines += [f"note: {n}" for n in notes]
    return "\n".join(lines)
