"""The phi network in torch, with a spectral-norm projection that certifies its Lipschitz bound."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn

from .basis import DisturbanceBasis
from .features import FEATURE_LIPSCHITZ, NUM_FEATURES


class PhiNetwork(nn.Module):
    """ReLU MLP N(z) -> 3 x h_net, and phi = [N(z) | I_3] (see :mod:`.basis`).

    Args:
        hidden: widths of the hidden layers (default four layers of 50, as the paper's
            four-layer network).
        h_net: learned columns of phi.
        gamma: Lipschitz bound of phi with respect to the reduced state. Each of
            the L+1 linear layers is kept at spectral norm <= c with
            c^(L+1) * FEATURE_LIPSCHITZ = gamma (ReLU is 1-Lipschitz), by
            :meth:`project_spectral_norm` after every optimizer step.
    """

    def __init__(self, hidden: Sequence[int] = (50, 50, 50, 50), h_net: int = 5,
                 gamma: float = 8.0):
        super().__init__()
        if len(hidden) < 1 or min(hidden) < 1:
            raise ValueError(f"hidden widths must be positive, got {tuple(hidden)!r}")
        if h_net < 1:
            raise ValueError(f"h_net must be positive, got {h_net!r}")
        if not gamma > 0:
            raise ValueError(f"gamma must be positive, got {gamma!r}")
        sizes = [NUM_FEATURES, *hidden, 3 * h_net]
        self.linears = nn.ModuleList(nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
        self.h_net = h_net
        self.gamma = float(gamma)
        self.layer_bound = (self.gamma / FEATURE_LIPSCHITZ) ** (1.0 / len(self.linears))
        self.project_spectral_norm()

    @property
    def h(self) -> int:
        return self.h_net + 3

    def net(self, z: torch.Tensor) -> torch.Tensor:
        """N(z): (B, 3 h_net)."""
        a = z
        for i, lin in enumerate(self.linears):
            a = lin(a)
            if i < len(self.linears) - 1:
                a = torch.relu(a)
        return a

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        """phi: (B, 3, h)."""
        out = self.net(z).reshape(-1, 3, self.h_net)
        eye = torch.eye(3, dtype=out.dtype, device=out.device).expand(out.shape[0], 3, 3)
        return torch.cat([out, eye], dim=2)

    @torch.no_grad()
    def project_spectral_norm(self) -> None:
        """Scales every weight matrix whose spectral norm exceeds the layer bound back onto it."""
        for lin in self.linears:
            s = torch.linalg.matrix_norm(lin.weight, ord=2)
            if s > self.layer_bound:
                lin.weight.mul_(self.layer_bound / s)

    def export(self, a_init: np.ndarray, p_init: np.ndarray, metadata=None) -> DisturbanceBasis:
        """The numpy evaluator with these weights."""
        weights = tuple(lin.weight.detach().double().numpy().copy() for lin in self.linears)
        biases = tuple(lin.bias.detach().double().numpy().copy() for lin in self.linears)
        return DisturbanceBasis(weights, biases, self.h_net, self.gamma,
                                np.asarray(a_init, dtype=float), np.asarray(p_init, dtype=float),
                                dict(metadata or {}))
