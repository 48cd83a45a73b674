"""The learned basis phi(x, x_r) evaluated in numpy: no torch in the control loop.

phi(x, x_r) = [ N(z(x, x_r)) reshaped to 3 x h_net | I_3 ] in R^{3 x h}, h = h_net + 3,
where N is the ReLU MLP trained offline (eq. for phi in section III-A) and the
constant identity block lets a(w) carry a constant force per axis (the
Neural-Fly "bias" column). f_d = phi a (eq. f_d_modelguess), in newtons.

Model files are ``.npz`` archives read with ``allow_pickle=False``: weights
``W0..WL``, biases ``b0..bL`` and a JSON ``metadata`` string.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from typing import Optional, Tuple

import numpy as np

from ..core.files import check_arrays, load_npz, save_npz, shipped, shipped_or
from .features import (FEATURE_LIPSCHITZ, NUM_FEATURES, features, features_and_jacobian,
                       features_and_jacobian_blocks, pull_back_through_features)

FORMAT_VERSION = 1
#: Batches of at most this many states are remembered by DisturbanceBasis.evaluate ...
RECENT_BATCH = 4
#: ... the last this many of them (then all are forgotten at once).
RECENT_SIZE = 8


class ModelFileError(ValueError):
    """A disturbance-model file that cannot be used (corrupt, truncated or mismatched)."""


@dataclass(frozen=True)
class DisturbanceBasis:
    """phi(x, x_r) and its Jacobian for a batch, from exported MLP weights.

    Fields:
        weights: per layer, W_l of shape (out, in).
        biases: per layer, b_l of shape (out,).
        h_net: columns produced by the network (h = h_net + 3 with the bias block).
        gamma: Lipschitz bound the network was trained with, |phi(x) - phi(x')| <= gamma |x - x'|.
        a_init: initial adaptation a_hat(0) from training (mean over conditions), (h,).
        p_init: initial covariance P(0) from training (spread over conditions), (h, h).
        metadata: anything else recorded at training time.
    """

    weights: Tuple[np.ndarray, ...]
    biases: Tuple[np.ndarray, ...]
    h_net: int
    gamma: float
    a_init: np.ndarray
    p_init: np.ndarray
    metadata: dict = field(default_factory=dict)
    # phi of the last few small batches (states' and surface's bytes -> (K, 3, h)).
    _recent: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    # The hidden layers as (W, b as a column), for the batched passes.
    _hidden: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        _validate(self.weights, self.biases, self.h_net, self.a_init, self.p_init, "<in memory>")
        object.__setattr__(self, "_hidden", tuple(
            (np.asarray(W, dtype=float), np.asarray(b, dtype=float)[:, None])
            for W, b in zip(self.weights[:-1], self.biases[:-1])))

    @property
    def h(self) -> int:
        """Number of adapted coefficients (columns of phi)."""
        return self.h_net + 3

    def without_network(self) -> "DisturbanceBasis":
        """The ablation phi = [0 | I_3]: the network's output zeroed, the bias block kept,
        so that phi a is one constant force whatever the state (a disturbance observer).
        The layout (h) is this basis's, so the same estimator, planner and controller run
        on it unchanged. The prior is this model's at hover (1 m over the ground, at rest):
        a_init's force phi(x_h) a_init in the constant block and zero elsewhere, P_init's
        force covariance phi(x_h) P_init phi(x_h)^T there and the network block's own
        diagonal elsewhere (those coefficients are never observed)."""
        x_h = np.zeros((1, 9))
        x_h[0, 2] = 1.0
        phi = self.evaluate(x_h, np.zeros(6))[0]
        a_init = np.zeros(self.h)
        a_init[self.h_net:] = phi @ self.a_init
        p_init = np.diag(np.diag(self.p_init)).astype(float)
        p_init[self.h_net:, self.h_net:] = phi @ self.p_init @ phi.T
        return replace(self, weights=self.weights[:-1] + (np.zeros_like(self.weights[-1]),),
                       biases=self.biases[:-1] + (np.zeros_like(self.biases[-1]),),
                       a_init=a_init, p_init=p_init,
                       metadata=dict(self.metadata, ablation="phi = [0 | I3]"))

    @property
    def network_is_zero(self) -> bool:
        """Whether the network's output is identically zero (phi = [0 | I_3])."""
        return not (np.any(self.weights[-1]) or np.any(self.biases[-1]))

    def _forward(self, z: np.ndarray, jac: Optional[np.ndarray]):
        """MLP forward pass; ``jac`` (K, in, 9) is carried forward-mode.

        Activations are kept as (units, K) and the Jacobian as (units, K * 9) so that
        each layer is a single matrix product for the whole batch.
        """
        a = z.T
        K = z.shape[0]
        J = None if jac is None else jac.transpose(1, 0, 2).reshape(jac.shape[1], -1)
        last = len(self.weights) - 1
        for i, (W, b) in enumerate(zip(self.weights, self.biases)):
            a = W @ a + b[:, None]
            if J is not None:
                J = W @ J
            if i < last:
                if J is None:
                    a = np.maximum(a, 0.0)
                else:
                    active = a > 0
                    a = a * active
                    J = (J.reshape(-1, K, 9) * active[:, :, None]).reshape(J.shape)
        out = a.T
        if J is not None:
            J = J.reshape(-1, K, 9).transpose(1, 0, 2)
        return out, J

    def evaluate(self, x: np.ndarray, surface: np.ndarray) -> np.ndarray:
        """phi for reduced states ``x`` (K, 9) over ``surface`` (K, 6) or (6,): (K, 3, h).

        The last :data:`RECENT_SIZE` batches of up to :data:`RECENT_BATCH` states are
        remembered, so that evaluating phi again on the same batch in the same control
        step (the CBAC and the estimator both evaluate it at [x, x_d]) costs a look-up
        and returns the same bits as a fresh evaluation of that batch would."""
        x = np.asarray(x, dtype=float)
        key = None
        if x.ndim == 2 and len(x) <= RECENT_BATCH:
            key = (x.tobytes(), np.asarray(surface, dtype=float).tobytes(), x.shape)
            found = self._recent.get(key)
            if found is not None:
                return found.copy()
        z = features(x, surface)
        out, _ = self._forward(z, None)
        phi = self._assemble(out)
        if key is not None:
            if len(self._recent) >= RECENT_SIZE:
                self._recent.clear()
            self._recent[key] = phi.copy()
        return phi

    def forget_recent(self) -> None:
        """Forgets the remembered recent evaluations (see :meth:`evaluate`), so that the next
        call computes phi (e.g. to time it)."""
        self._recent.clear()

    def evaluate_with_jacobian(self, x: np.ndarray, surface: np.ndarray):
        """(phi (K, 3, h), d phi / d x (K, 3, h, 9)) in one batched pass."""
        z, dz = features_and_jacobian(x, surface)
        out, jac = self._forward(z, dz)
        K = out.shape[0]
        dphi = np.zeros((K, 3, self.h, 9))
        dphi[:, :, : self.h_net, :] = jac.reshape(K, 3, self.h_net, 9)
        return self._assemble(out), dphi

    def _assemble(self, out: np.ndarray) -> np.ndarray:
        K = out.shape[0]
        phi = np.zeros((K, 3, self.h))
        phi[:, :, : self.h_net] = out.reshape(K, 3, self.h_net)
        phi[:, :, self.h_net:] = np.eye(3)
        return phi

    def force(self, x: np.ndarray, surface: np.ndarray, a: np.ndarray) -> np.ndarray:
        """f_d = phi a (eq. f_d_estimate) [N], (K, 3)."""
        return np.einsum("kij,j->ki", self.evaluate(x, surface), np.asarray(a, dtype=float))

    def force_and_jacobian(self, x: np.ndarray, surface: np.ndarray, a: np.ndarray,
                           thrust_direction: Optional[tuple] = None):
        """(f_d = phi a (K, 3) [N], d f_d / d x (K, 3, 9)) for a fixed ``a`` (h), or one
        ``a`` per sample (K, h).

        What the planner needs, at a fraction of :meth:`evaluate_with_jacobian`'s cost:
        ``a`` is folded into the last layer first, so the network has 3 outputs, and
        the Jacobian is carried backwards (3 rows per sample instead of 9 forward
        directions) through the hidden layers, then through the feature map.
        ``thrust_direction``: (r3, d r3 / d eta) of ``x`` where the caller has them.
        """
        a = np.asarray(a, dtype=float)
        z, dr3, slope = features_and_jacobian_blocks(x, surface, thrust_direction)
        K = z.shape[0]
        h_net = self.h_net
        W_last = self.weights[-1].reshape(3, h_net, -1)
        b_last = self.biases[-1].reshape(3, h_net)
        act = z.T
        masks = []
        for W, b in self._hidden:
            act = W @ act
            act += b
            active = act > 0
            act *= active
            masks.append(active)  # (units, K)
        if a.ndim == 1:
            W_out = np.einsum("ijn,j->in", W_last, a[:h_net])
            force = (W_out @ act).T + (b_last @ a[:h_net] + a[h_net:])
            G = W_out[None] * masks[-1].T[:, None, :]  # (K, 3, units)
        else:  # one a per sample (K, h)
            if a.shape != (K, self.h):
                raise ValueError(f"a must have shape ({self.h},) or ({K}, {self.h}), got "
                                 f"{a.shape}")
            G = np.einsum("ijn,kj->kin", W_last, a[:, :h_net])
            force = np.einsum("kin,nk->ki", G, act) + a[:, :h_net] @ b_last.T + a[:, h_net:]
            G = G * masks[-1].T[:, None, :]
        # Backwards through the hidden layers: G <- (G diag(active)) W, 3 rows a sample.
        for i in range(len(masks) - 1, 0, -1):
            G = (G.reshape(3 * K, -1) @ self.weights[i]).reshape(K, 3, -1)
            G *= masks[i - 1].T[:, None, :]
        G = (G.reshape(3 * K, -1) @ self.weights[0]).reshape(K, 3, -1)
        return force, pull_back_through_features(G, dr3, slope)

    def digest(self) -> str:
        """The first 16 hex digits of a SHA-256 over the values that set phi and its
        prior (weights, biases, a_init, P_init; not the metadata): what a calibrated tube
        records of the model it was flown with."""
        h = hashlib.sha256()
        for array in (*self.weights, *self.biases, self.a_init, self.p_init):
            h.update(np.ascontiguousarray(array, dtype="<f8").tobytes())
        return h.hexdigest()[:16]

    def lipschitz_bound(self) -> float:
        """Product of the layers' spectral norms times the feature map's bound: a certified
        Lipschitz constant of phi with respect to x (<= gamma after training)."""
        prod = 1.0
        for W in self.weights:
            prod *= float(np.linalg.norm(W, 2))
        return prod * FEATURE_LIPSCHITZ

    # -- files ---------------------------------------------------------------
    def save(self, path: str) -> None:
        arrays = {f"W{i}": W for i, W in enumerate(self.weights)}
        arrays.update({f"b{i}": b for i, b in enumerate(self.biases)})
        arrays["a_init"] = self.a_init
        arrays["p_init"] = self.p_init
        meta = dict(self.metadata, format_version=FORMAT_VERSION, h_net=int(self.h_net),
                    gamma=float(self.gamma), num_layers=len(self.weights),
                    num_features=NUM_FEATURES)
        save_npz(path, arrays, meta)

    @staticmethod
    def load(path: str) -> "DisturbanceBasis":
        """Loads a model file; raises :class:`ModelFileError` naming the file and the problem."""
        arrays, meta = load_npz(path, ModelFileError, "disturbance-model", FORMAT_VERSION)
        try:
            n = int(meta["num_layers"])
            h_net = int(meta["h_net"])
            gamma = float(meta["gamma"])
        except (ValueError, KeyError, TypeError) as err:
            raise ModelFileError(f"{path}: bad metadata ({err})") from err
        check_arrays(path, arrays, [f"W{i}" for i in range(n)] + [f"b{i}" for i in range(n)]
                     + ["a_init", "p_init"], ModelFileError)
        weights = tuple(arrays[f"W{i}"].astype(float) for i in range(n))
        biases = tuple(arrays[f"b{i}"].astype(float) for i in range(n))
        _validate(weights, biases, h_net, arrays["a_init"], arrays["p_init"], path)
        return DisturbanceBasis(weights, biases, h_net, gamma, arrays["a_init"].astype(float),
                                arrays["p_init"].astype(float), meta)


def _validate(weights, biases, h_net, a_init, p_init, where: str) -> None:
    if len(weights) == 0 or len(weights) != len(biases):
        raise ModelFileError(f"{where}: {len(weights)} weight and {len(biases)} bias arrays")
    expected_in = NUM_FEATURES
    for i, (W, b) in enumerate(zip(weights, biases)):
        W, b = np.asarray(W), np.asarray(b)
        if W.ndim != 2 or W.shape[1] != expected_in:
            raise ModelFileError(f"{where}: W{i} has shape {W.shape}, expected (*, {expected_in})")
        if b.shape != (W.shape[0],):
            raise ModelFileError(f"{where}: b{i} has shape {b.shape}, expected ({W.shape[0]},)")
        if not (np.all(np.isfinite(W)) and np.all(np.isfinite(b))):
            raise ModelFileError(f"{where}: layer {i} holds non-finite values")
        expected_in = W.shape[0]
    if expected_in != 3 * h_net:
        raise ModelFileError(f"{where}: the last layer has {expected_in} outputs, expected "
                             f"3 * h_net = {3 * h_net}")
    h = h_net + 3
    if np.shape(a_init) != (h,):
        raise ModelFileError(f"{where}: a_init has shape {np.shape(a_init)}, expected ({h},)")
    if np.shape(p_init) != (h, h):
        raise ModelFileError(f"{where}: p_init has shape {np.shape(p_init)}, expected ({h}, {h})")


SHIPPED_NAME = "disturbance_model.npz"
SHIPPED_MODEL = shipped(SHIPPED_NAME)


def load_shipped_model() -> DisturbanceBasis:
    """The small pre-trained model shipped in the package (``drake-mlmpc train`` regenerates it)."""
    return DisturbanceBasis.load(SHIPPED_MODEL)


def load_model(path: Optional[str] = None) -> DisturbanceBasis:
    """The model in the file ``path`` (written by ``drake-mlmpc train``; None: the shipped
    one); raises :class:`ModelFileError` naming the file if it cannot be used."""
    return DisturbanceBasis.load(shipped_or(path, SHIPPED_NAME))


@dataclass
class LearnedDisturbance:
    """The force model f_d(x) = phi(x, x_r) a for the planner (see ``dynamics.DisturbanceModel``).

    ``a`` and ``surface`` are plain attributes so that a planner can update them
    before each solve. ``a`` is one vector (h), or one per step of the horizon (N, h):
    then a batch must hold the N steps' states, in order (:meth:`step` gives one step's
    model, for a rollout step by step).
    """

    basis: DisturbanceBasis
    a: np.ndarray
    surface: np.ndarray = field(default_factory=lambda: np.zeros(6))

    #: It takes the states' thrust direction where the dynamics have it
    #: (``dynamics.rk4_step`` passes ``thrust_direction=(r3, d r3 / d eta)``).
    accepts_thrust_direction = True

    def __call__(self, x: np.ndarray, thrust_direction: Optional[tuple] = None):
        if self.a.ndim == 2 and len(self.a) != len(x):
            raise ValueError(f"{len(self.a)} per-step coefficient vectors for a batch of "
                             f"{len(x)} states; use step(k) for one step")
        return self.basis.force_and_jacobian(x, self.surface, self.a, thrust_direction)

    def step(self, k: int) -> "LearnedDisturbance":
        """The model of step ``k`` alone (itself when ``a`` is one vector)."""
        return self if self.a.ndim == 1 else LearnedDisturbance(self.basis, self.a[k],
                                                                self.surface)
