"""DAIML training of phi (Neural-Fly style) and the evaluation report.

Per step, for each training condition i: a_i is the ridge least-squares fit of
y ~ phi a on a small adaptation batch of that condition, clipped to
|a_i| <= ``a_max``; the loss of eq. (loss) is then sum_i |y - phi a_i|^2 on a
training batch of the same condition, minimised by Adam over Theta with a_i held.
Optionally a discriminator tries to tell the condition from phi's output and
its cross-entropy is subtracted with weight ``alpha`` (domain-adversarial:
phi is pushed to be condition-invariant, all condition-specific information
belongs in a). After every step the spectral-norm projection keeps phi's
Lipschitz constant below gamma.

Evaluation splits each condition's samples into alternating one-second chunks:
even chunks to adapt (fit a), odd chunks to test, so that both halves cover the
ground and the platform segments.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import List, Optional

import numpy as np
import torch
from torch import nn

from .basis import DisturbanceBasis
from .dataset import MetaDataset
from .features import features
from .network import PhiNetwork


@dataclass(frozen=True)
class TrainingConfig:
    """DAIML settings.

    Fields:
        hidden_width: width of each hidden layer [-].
        hidden_layers: number of hidden layers (paper: four) [-].
        h_net: learned columns of phi (h = h_net + 3 with the bias block) [-].
        gamma: Lipschitz bound of phi w.r.t. the reduced state [N per unit state].
        steps: optimizer steps (each visits every training condition) [-].
        learning_rate: Adam step size [-].
        adapt_batch: samples per condition for the a_i fit [-].
        train_batch: samples per condition for the loss [-].
        ridge: regularisation of the a_i fit [-].
        a_max: clip of |a_i| [-].
        discriminator: use the adversarial discriminator.
        alpha: weight of the discriminator loss [-].
        seed: torch and sampling seed.
        threads: torch CPU threads.
    """

    hidden_width: int = 50
    hidden_layers: int = 4
    h_net: int = 5
    gamma: float = 8.0
    steps: int = 1500
    learning_rate: float = 2e-3
    adapt_batch: int = 64
    train_batch: int = 256
    ridge: float = 1e-2
    a_max: float = 20.0
    discriminator: bool = True
    alpha: float = 0.05
    seed: int = 0
    threads: int = 2

    def __post_init__(self):
        for name in ("hidden_width", "hidden_layers", "h_net", "steps", "adapt_batch",
                     "train_batch", "threads"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")
        for name in ("gamma", "learning_rate", "a_max"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")


def fit_adaptation(phi: np.ndarray, y: np.ndarray, ridge: float = 1e-2,
                   a_max: Optional[float] = None) -> np.ndarray:
    """Ridge least squares a = argmin sum_k |y_k - phi_k a|^2 + ridge |a|^2 over a batch
    (phi (K, 3, h), y (K, 3)), optionally clipped to |a| <= a_max."""
    A = phi.reshape(-1, phi.shape[-1])
    a = np.linalg.solve(A.T @ A + ridge * np.eye(A.shape[1]), A.T @ y.reshape(-1))
    if a_max is not None:
        n = np.linalg.norm(a)
        if n > a_max:
            a *= a_max / n
    return a


def _torch_fit(phi: torch.Tensor, y: torch.Tensor, ridge: float, a_max: float) -> torch.Tensor:
    A = phi.reshape(-1, phi.shape[-1])
    G = A.T @ A + ridge * torch.eye(A.shape[1], dtype=A.dtype)
    a = torch.linalg.solve(G, A.T @ y.reshape(-1))
    n = torch.linalg.norm(a)
    return a * torch.clamp(a_max / (n + 1e-12), max=1.0)


def chunk_split(times: np.ndarray, segments: np.ndarray, chunk: float = 1.0):
    """Boolean masks (adapt, test) alternating every ``chunk`` seconds within each segment."""
    index = np.floor(times / chunk).astype(int) + 1000 * segments
    adapt = index % 2 == 0
    return adapt, ~adapt


@dataclass(frozen=True)
class TrainingResult:
    basis: DisturbanceBasis
    losses: np.ndarray
    wall_time: float
    a_train: np.ndarray


def train_daiml(dataset: MetaDataset, config: TrainingConfig = TrainingConfig(),
                progress: bool = True) -> TrainingResult:
    """Trains phi on the training conditions of ``dataset``; returns the exported basis.

    Deterministic: torch and the batch sampling are seeded from ``config.seed``, torch
    runs ``config.threads`` threads and only its deterministic algorithms (restored on
    return), so the same data set and config give the same weights to the bit on one
    machine (``tests/test_learning.py`` regenerates the shipped model's kept restart)."""
    deterministic = torch.are_deterministic_algorithms_enabled()
    threads = torch.get_num_threads()
    torch.use_deterministic_algorithms(True)
    try:
        return _train_daiml(dataset, config, progress)
    finally:
        torch.use_deterministic_algorithms(deterministic)
        torch.set_num_threads(threads)


def _train_daiml(dataset: MetaDataset, config: TrainingConfig, progress: bool) -> TrainingResult:
    torch.manual_seed(config.seed)
    torch.set_num_threads(config.threads)
    rng = np.random.default_rng(config.seed)
    start = time.perf_counter()
    z_all = features(dataset.state[:, :9], dataset.surface)
    z_t = torch.tensor(z_all, dtype=torch.float64)
    y_t = torch.tensor(dataset.residual, dtype=torch.float64)
    conditions = dataset.train_conditions
    if len(conditions) < 2:
        raise ValueError(f"DAIML needs at least two training conditions, got "
                         f"{[dataset.labels[c] for c in conditions]} (the rest are held out)")
    rows = [dataset.rows(c) for c in conditions]
    net = PhiNetwork([config.hidden_width] * config.hidden_layers, config.h_net,
                     config.gamma).double()
    opt = torch.optim.Adam(net.parameters(), lr=config.learning_rate)
    disc = disc_opt = None
    if config.discriminator:
        disc = nn.Sequential(nn.Linear(3 * config.h_net, 32), nn.ReLU(),
                             nn.Linear(32, len(conditions))).double()
        disc_opt = torch.optim.Adam(disc.parameters(), lr=config.learning_rate)
    losses = []
    from ..core.progress import Progress
    bar, bar_done = Progress(config.steps, "DAIML", "step", enabled=progress), 0
    for step in range(config.steps):
        opt.zero_grad()
        total = torch.zeros((), dtype=torch.float64)
        outs, labels = [], []
        for label, r in enumerate(rows):
            ia = torch.as_tensor(rng.choice(r, config.adapt_batch))
            it = torch.as_tensor(rng.choice(r, config.train_batch))
            with torch.no_grad():
                a = _torch_fit(net(z_t[ia]), y_t[ia], config.ridge, config.a_max)
            phi = net(z_t[it])
            pred = torch.einsum("kij,j->ki", phi, a)
            total = total + torch.mean(torch.sum((y_t[it] - pred) ** 2, dim=1))
            if disc is not None:
                outs.append(net.net(z_t[it]))
                labels.append(torch.full((len(it),), label, dtype=torch.long))
        loss = total / len(rows)
        if disc is not None:
            logits = disc(torch.cat(outs))
            target = torch.cat(labels)
            adversarial = nn.functional.cross_entropy(logits, target)
            (loss - config.alpha * adversarial).backward()
        else:
            loss.backward()
        opt.step()
        net.project_spectral_norm()
        if disc is not None:
            disc_opt.zero_grad()
            nn.functional.cross_entropy(disc(torch.cat(outs).detach()), target).backward()
            disc_opt.step()
        losses.append(float(loss.detach()))
        if step % 50 == 49 or step == config.steps - 1:
            bar.update(step + 1 - bar_done, loss=f"{np.mean(losses[-50:]):.4f}")
            bar_done = step + 1
    bar.close()
    wall = time.perf_counter() - start
    basis = net.export(np.zeros(net.h), np.eye(net.h))
    # a(w) of every training condition on all of its data: their mean is a_hat(0) and
    # their spread (plus a floor) the prior covariance P(0) = P_{D_meta}.
    a_train = np.array([fit_adaptation(basis.evaluate(dataset.state[r, :9], dataset.surface[r]),
                                       dataset.residual[r], config.ridge) for r in rows])
    a_init = a_train.mean(axis=0)
    p_init = np.cov(a_train.T) + 0.05 * np.eye(net.h)
    meta = {"training": asdict(config),
            "dataset": asdict(dataset.config) if dataset.config is not None
            else {"flight_logs": dataset.provenance, "labels": list(dataset.labels),
                  "trained_on": [dataset.labels[c] for c in conditions]},
            "training_wall_time": wall}
    basis = net.export(a_init, p_init, meta)
    return TrainingResult(basis, np.array(losses), wall, a_train)


@dataclass(frozen=True)
class EvaluationRow:
    condition: int
    wind_speed: float        # NaN where the wind is unknown (flight logs)
    held_out: bool
    no_learning: float
    mean_predictor: float
    adapted: float
    no_learning_true: float
    mean_predictor_true: float
    adapted_true: float
    label: str = ""


def evaluate(basis: DisturbanceBasis, dataset: MetaDataset, ridge: float = 1e-2) -> List[EvaluationRow]:
    """MSE [N^2] of |y - prediction|^2 on each condition's test chunks:
    no learning (predict 0), mean predictor (the adaptation chunks' mean y) and
    phi with a fitted on the adaptation chunks; the ``*_true`` fields score the
    same predictions against the true force (y carries the finite-difference
    noise, whose MSE floor is about 3 sigma_a^2)."""
    rows = []
    for c in range(dataset.num_conditions):
        r = dataset.rows(c)
        adapt, test = chunk_split(dataset.time[r], dataset.segment[r])
        ra, rt = r[adapt], r[test]
        y_a, y_t = dataset.residual[ra], dataset.residual[rt]
        a = fit_adaptation(basis.evaluate(dataset.state[ra, :9], dataset.surface[ra]), y_a, ridge)
        pred = basis.force(dataset.state[rt, :9], dataset.surface[rt], a)
        mean = y_a.mean(axis=0)
        f_t = dataset.true_force[rt]
        mse = lambda e: float(np.mean(np.sum(e * e, axis=1)))
        wind = dataset.winds[c]
        rows.append(EvaluationRow(c, math.nan if wind is None else wind.speed,
                                  c in dataset.test_conditions,
                                  mse(y_t), mse(y_t - mean), mse(y_t - pred),
                                  mse(f_t), mse(f_t - mean), mse(f_t - pred),
                                  dataset.labels[c]))
    return rows


def format_evaluation(rows: List[EvaluationRow]) -> str:
    """The report table: MSE against the measured residual y and against the true force."""
    lines = ["MSE [N^2] on each condition's test chunks   | against measured y          "
             "| against the true force",
             f"{'cond':<5}{'wind m/s':>9}{'split':>10} | {'none':>8}{'mean':>8}{'phi a':>8}"
             f"   | {'none':>8}{'mean':>8}{'phi a':>8}"]
    def fmt(label, speed, split, vals):
        return (f"{label:<5}{speed:>9}{split:>10} | {vals[0]:>8.3f}{vals[1]:>8.3f}{vals[2]:>8.3f}"
                f"   | {vals[3]:>8.3f}{vals[4]:>8.3f}{vals[5]:>8.3f}")
    keys = ("no_learning", "mean_predictor", "adapted", "no_learning_true",
            "mean_predictor_true", "adapted_true")
    for r in rows:
        known = math.isfinite(r.wind_speed)
        lines.append(fmt(str(r.condition), f"{r.wind_speed:.1f}" if known else "?",
                         "held-out" if r.held_out else "train", [getattr(r, k) for k in keys])
                     + ("" if known else f"   {r.label}"))
    held = [r for r in rows if r.held_out]
    if held:
        lines.append(fmt("mean", "", "held-out", [np.mean([getattr(r, k) for r in held]) for k in keys]))
    lines.append("none: no learning (f = 0); mean: mean predictor (the adaptation chunks' mean y); "
                 "phi a: the learned basis with a fitted on the adaptation chunks"
                 + ("; nan: the log recorded no true force." if any(
                     not math.isfinite(r.no_learning_true) for r in rows) else "."))
    return "\n".join(lines)
