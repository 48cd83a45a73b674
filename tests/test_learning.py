"""The learned basis: numpy vs torch, Lipschitz bound, DAIML, the meta data set and model files."""

import os
from dataclasses import replace

import numpy as np
import pytest
import torch

from drake_mlmpc.flight.datagen import generate_dataset
from drake_mlmpc.learning import (DatasetConfig, DatasetFileError, DisturbanceBasis,
                                  LearnedDisturbance, MetaDataset, ModelFileError, features,
                                  features_jacobian, load_shipped_model, SHIPPED_MODEL)
from drake_mlmpc.learning.features import FEATURE_LIPSCHITZ, MAX_HEIGHT
from drake_mlmpc.learning.network import PhiNetwork
from drake_mlmpc.learning.training import TrainingConfig, evaluate, train_daiml
from drake_mlmpc.model.params import QuadrotorParams


def random_states(rng, n, low_heights=False):
    x = np.zeros((n, 9))
    x[:, 0:2] = rng.uniform(-2, 2, (n, 2))
    x[:, 2] = rng.uniform(0.05, 0.4, n) if low_heights else rng.uniform(-0.2, 3.0, n)
    x[:, 3:6] = rng.uniform(-3, 3, (n, 3))
    x[:, 6:8] = rng.uniform(-0.7, 0.7, (n, 2))
    x[:, 8] = rng.uniform(-3, 3, n)
    return x


def random_surfaces(rng, n):
    s = np.zeros((n, 6))
    s[:, 0:3] = rng.uniform(-0.5, 0.5, (n, 3))
    s[:, 3:6] = rng.uniform(-0.5, 0.5, (n, 3))
    return s


@pytest.fixture(scope="module")
def shipped(basis):
    return basis


def test_shipped_model_is_small_and_loads(shipped):
    assert os.path.getsize(SHIPPED_MODEL) < 5 * 2**20
    assert shipped.h == shipped.h_net + 3
    assert len(shipped.weights) == 5  # four hidden layers and the output layer
    assert np.all(np.isfinite(shipped.a_init))
    assert np.linalg.eigvalsh(shipped.p_init).min() > 0


def test_numpy_evaluator_equals_torch():
    torch.manual_seed(0)
    net = PhiNetwork((32, 32, 32, 32), h_net=4, gamma=20.0).double()
    for p in net.parameters():  # move off the initialisation
        p.data.add_(0.3 * torch.randn_like(p))
    net.project_spectral_norm()
    basis = net.export(np.zeros(net.h), np.eye(net.h))
    rng = np.random.default_rng(1)
    x, s = random_states(rng, 200), random_surfaces(rng, 200)
    z = torch.tensor(features(x, s))
    with torch.no_grad():
        phi_torch = net(z).numpy()
    np.testing.assert_allclose(basis.evaluate(x, s), phi_torch, atol=1e-6, rtol=0)
    # The Jacobian against torch autograd through the feature map.
    phi, dphi = basis.evaluate_with_jacobian(x[:5], s[:5])
    zj = torch.tensor(features(x[:5], s[:5]), requires_grad=True)
    out = net(zj)
    dz = features_jacobian(x[:5], s[:5])
    for i in range(3):
        for j in range(net.h):
            g, = torch.autograd.grad(out[:, i, j].sum(), zj, retain_graph=True)
            np.testing.assert_allclose(dphi[:, i, j, :], np.einsum("kf,kfn->kn", g.numpy(), dz),
                                       atol=1e-9)


def test_jacobian_matches_finite_differences(shipped):
    rng = np.random.default_rng(2)
    x, s = random_states(rng, 30, low_heights=True), np.zeros(6)
    phi, dphi = shipped.evaluate_with_jacobian(x, s)
    h = 1e-6
    for n in range(9):
        e = np.zeros(9)
        e[n] = h
        fd = (shipped.evaluate(x + e, s) - shipped.evaluate(x - e, s)) / (2 * h)
        np.testing.assert_allclose(dphi[..., n], fd, atol=1e-5)
    # The planner's force model: d(phi a)/dx.
    model = LearnedDisturbance(shipped, shipped.a_init, np.zeros(6))
    force, jac = model(x)
    e = np.zeros(9)
    e[5] = h
    np.testing.assert_allclose(jac[..., 5], (model(x + e)[0] - model(x - e)[0]) / (2 * h), atol=1e-5)


def test_force_jacobian_carried_backwards_equals_phi_jacobian_times_a(shipped):
    # force_and_jacobian folds a into the last layer and runs the chain rule backwards;
    # it must equal phi a and (d phi / dx) a from the forward-mode pass for any a.
    rng = np.random.default_rng(4)
    x, s = random_states(rng, 25, low_heights=True), random_surfaces(rng, 25)
    a = rng.normal(size=shipped.h)
    phi, dphi = shipped.evaluate_with_jacobian(x, s)
    force, jac = shipped.force_and_jacobian(x, s, a)
    np.testing.assert_allclose(force, np.einsum("kij,j->ki", phi, a), atol=1e-12)
    np.testing.assert_allclose(jac, np.einsum("kijn,j->kin", dphi, a), atol=1e-12)


def test_features_and_their_jacobian():
    rng = np.random.default_rng(3)
    x, s = random_states(rng, 20), random_surfaces(rng, 20)
    z = features(x, s)
    np.testing.assert_allclose(z[:, 0:3], x[:, 3:6])
    np.testing.assert_allclose(np.linalg.norm(z[:, 3:6], axis=1), 1.0)
    np.testing.assert_allclose(z[:, 6], np.minimum(x[:, 2] - s[:, 2], MAX_HEIGHT))
    J = features_jacobian(x, s)
    h = 1e-7
    for n in range(9):
        e = np.zeros(9)
        e[n] = h
        np.testing.assert_allclose(J[:, :, n], (features(x + e, s) - features(x - e, s)) / (2 * h),
                                   atol=1e-6)
    # The feature map's Lipschitz constant is within the stated bound.
    assert max(np.linalg.norm(Jk, 2) for Jk in J) <= FEATURE_LIPSCHITZ + 1e-12


def test_lipschitz_bound_holds_on_random_pairs(shipped):
    assert shipped.lipschitz_bound() <= shipped.gamma * (1 + 1e-9)
    rng = np.random.default_rng(4)
    s = np.zeros(6)
    x1 = random_states(rng, 2000, low_heights=True)
    x2 = x1 + rng.normal(scale=rng.choice([1e-3, 1e-2, 0.1, 1.0], size=(2000, 1)), size=(2000, 9))
    d_phi = np.linalg.norm(shipped.evaluate(x1, s) - shipped.evaluate(x2, s), ord=2, axis=(1, 2))
    d_x = np.linalg.norm(x1 - x2, axis=1)
    ratio = d_phi / d_x
    assert np.all(ratio <= shipped.gamma)
    assert ratio.max() > 0.05 * shipped.gamma  # the network is not trivially flat


def test_spectral_projection_bounds_every_layer():
    torch.manual_seed(1)
    net = PhiNetwork((40, 40, 40, 40), h_net=3, gamma=2.0)
    for lin in net.linears:
        lin.weight.data.mul_(10.0)
    net.project_spectral_norm()
    for lin in net.linears:
        assert torch.linalg.matrix_norm(lin.weight, ord=2) <= net.layer_bound * (1 + 1e-6)
    basis = net.double().export(np.zeros(net.h), np.eye(net.h))
    assert basis.lipschitz_bound() <= 2.0 * (1 + 1e-6)


# -- data set and training on a small D_meta ------------------------------------------

SMALL = DatasetConfig(seed=5, train_speeds=(0.0, 6.0, 12.0), test_speeds=(9.0,),
                      ground_duration=6.0, platform_duration=4.0)


@pytest.fixture(scope="module")
def small_dataset():
    return generate_dataset(SMALL, progress=False)


def test_dataset_is_deterministic_and_round_trips(small_dataset, tmp_path):
    again = generate_dataset(SMALL, progress=False)
    np.testing.assert_array_equal(small_dataset.residual, again.residual)
    np.testing.assert_array_equal(small_dataset.state, again.state)
    path = str(tmp_path / "dmeta.npz")
    small_dataset.save(path)
    loaded = MetaDataset.load(path)
    np.testing.assert_array_equal(loaded.residual, small_dataset.residual)
    assert loaded.config == SMALL
    assert loaded.winds == small_dataset.winds
    assert sorted(set(small_dataset.condition)) == [0, 1, 2, 3]
    assert set(small_dataset.segment) == {0, 1}


def assert_truncated_and_foreign_files_are_rejected(load, error, data, tmp_path):
    """``load`` raises ``error`` naming the file for the first half of ``data`` (a good
    file's bytes) and for an npz of other arrays."""
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(error, match="truncated.npz"):
        load(str(truncated))
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, something=np.zeros(3))
    with pytest.raises(error, match="foreign.npz.*metadata"):
        load(str(foreign))


def test_bad_data_set_files_name_the_file(small_dataset, tmp_path):
    path = tmp_path / "dmeta.npz"
    small_dataset.save(str(path))
    assert_truncated_and_foreign_files_are_rejected(MetaDataset.load, DatasetFileError,
                                                    path.read_bytes(), tmp_path)
    model = tmp_path / "model.npz"  # a model file is not a data set
    load_shipped_model().save(str(model))
    with pytest.raises(DatasetFileError, match="model.npz"):
        MetaDataset.load(str(model))


def test_residual_is_the_true_force_plus_finite_difference_noise(small_dataset):
    d = small_dataset
    err = d.residual - d.true_force
    assert np.all(np.abs(err.mean(axis=0)) < 0.03)
    # Velocity noise sigma, central difference over 2w samples of dt, times m, per axis.
    cfg, m = d.config, QuadrotorParams().mass
    expected = m * np.sqrt(2) * cfg.velocity_noise / (2 * cfg.fd_half_window * cfg.sample_period)
    np.testing.assert_allclose(err.std(axis=0), expected, rtol=0.2)
    # The flights include ground effect (low passes) and a 12 m/s condition with ~2 N of drag.
    low = d.state[:, 2] - d.surface[:, 2] < 0.15
    assert np.any(low) and d.true_force[low, 2].max() > 0.3
    strong = d.rows(2)
    assert np.linalg.norm(d.true_force[strong, 0:2], axis=1).mean() > 1.2


def test_training_reduces_loss_and_beats_the_mean_predictor(small_dataset):
    result = train_daiml(small_dataset, TrainingConfig(steps=400, hidden_width=32), progress=False)
    assert np.mean(result.losses[-20:]) < np.mean(result.losses[:20])
    assert result.basis.lipschitz_bound() <= result.basis.gamma * (1 + 1e-9)
    rows = evaluate(result.basis, small_dataset)
    held = [r for r in rows if r.held_out]
    assert len(held) == 1 and held[0].wind_speed not in SMALL.train_speeds
    r = held[0]
    # On this small set (10 s per condition) phi a is ~40 % better than the mean predictor
    # against the true force; on the default D_meta it is ~10x better (README).
    assert r.adapted_true < 0.75 * r.mean_predictor_true
    assert r.mean_predictor_true < 0.1 * r.no_learning_true
    assert r.adapted < r.mean_predictor < r.no_learning


def test_training_is_deterministic_and_restores_torch_settings(small_dataset):
    threads = torch.get_num_threads()
    deterministic = torch.are_deterministic_algorithms_enabled()
    config = TrainingConfig(steps=60, hidden_width=16, threads=1)
    one = train_daiml(small_dataset, config, progress=False).basis
    two = train_daiml(small_dataset, config, progress=False).basis
    assert one.digest() == two.digest()
    for a, b in zip(one.weights, two.weights):
        np.testing.assert_array_equal(a, b)
    other = train_daiml(small_dataset, replace(config, seed=1), progress=False).basis
    assert other.digest() != one.digest()
    assert torch.get_num_threads() == threads
    assert torch.are_deterministic_algorithms_enabled() == deterministic


@pytest.mark.slow
def test_the_shipped_model_is_what_make_model_gives_today(shipped):
    """`make model` (D_meta, then DAIML with four training seeds, the lowest held-out MSE
    against y kept): its record names the restarts and the one kept, and today's code,
    run on the recorded data set and the kept seed, gives the shipped weights to 1e-6."""
    meta = shipped.metadata
    restarts = meta["restarts"]
    assert len(restarts) == 4
    kept = min(restarts, key=lambda r: r["held_out_mse_y"])
    assert meta["training"]["seed"] == kept["seed"]
    dataset_config = DatasetConfig(**{k: tuple(v) if isinstance(v, list) else v
                                      for k, v in meta["dataset"].items()})
    assert dataset_config == DatasetConfig()
    config = TrainingConfig(**meta["training"])
    again = train_daiml(generate_dataset(dataset_config, progress=False), config,
                        progress=False).basis
    for name, a, b in [("W", again.weights, shipped.weights), ("b", again.biases,
                                                                shipped.biases)]:
        for i, (x, y) in enumerate(zip(a, b)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-6, err_msg=f"{name}{i}")
    np.testing.assert_allclose(again.a_init, shipped.a_init, rtol=0, atol=1e-6)
    np.testing.assert_allclose(again.p_init, shipped.p_init, rtol=0, atol=1e-6)


# -- model files ----------------------------------------------------------------------

def test_model_file_round_trip(shipped, tmp_path):
    path = str(tmp_path / "m.npz")
    shipped.save(path)
    loaded = DisturbanceBasis.load(path)
    rng = np.random.default_rng(6)
    x = random_states(rng, 10)
    np.testing.assert_array_equal(loaded.evaluate(x, np.zeros(6)), shipped.evaluate(x, np.zeros(6)))


def test_model_file_with_wrong_shapes_is_rejected(shipped, tmp_path):
    path = str(tmp_path / "bad.npz")
    weights = list(shipped.weights)
    weights[1] = weights[1][:, :-1]  # 49 inputs where the previous layer has 50 outputs
    arrays = {f"W{i}": W for i, W in enumerate(weights)}
    arrays.update({f"b{i}": b for i, b in enumerate(shipped.biases)})
    arrays.update(a_init=shipped.a_init, p_init=shipped.p_init)
    import json
    arrays["metadata"] = np.array(json.dumps({"format_version": 1, "num_layers": 5,
                                              "h_net": shipped.h_net, "gamma": shipped.gamma}))
    np.savez(path, **arrays)
    with pytest.raises(ModelFileError, match="W1"):
        DisturbanceBasis.load(path)


def test_truncated_and_foreign_files_are_rejected(tmp_path):
    data = open(SHIPPED_MODEL, "rb").read()
    assert_truncated_and_foreign_files_are_rejected(DisturbanceBasis.load, ModelFileError, data,
                                                    tmp_path)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, metadata=np.array([{"evil": 1}], dtype=object))
    with pytest.raises(ModelFileError):
        DisturbanceBasis.load(str(pickled))
