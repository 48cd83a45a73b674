"""The ONNX export of phi(x, x_r) (drake_mlmpc.learning.onnx_export) against numpy."""

import subprocess
import sys

import numpy as np
import pytest

onnxruntime = pytest.importorskip("onnxruntime")
onnx = pytest.importorskip("onnx")

from drake_mlmpc.learning import onnx_export  # noqa: E402
from drake_mlmpc.learning.basis import DisturbanceBasis, load_shipped_model  # noqa: E402
from drake_mlmpc.learning.features import MAX_HEIGHT, NUM_FEATURES  # noqa: E402
from drake_mlmpc.learning.onnx_export import (INPUTS, OUTPUTS, export_onnx, max_difference,
                                              phi_graph)

TOL = 1e-6


def random_states(K, seed=0):
    """States over random surfaces: heights from below the surface's clip level to well
    above MAX_HEIGHT, speeds up to 15 m/s, roll/pitch up to 1 rad, any yaw."""
    rng = np.random.default_rng(seed)
    surfaces = np.column_stack([rng.uniform(-3, 3, (K, 2)), rng.uniform(-0.5, 1.5, K),
                                rng.uniform(-2, 2, (K, 3))])
    states = np.column_stack([rng.uniform(-10, 10, (K, 2)),
                              surfaces[:, 2] + rng.uniform(0.0, 2.5 * MAX_HEIGHT, K),
                              rng.uniform(-15, 15, (K, 3)), rng.uniform(-1, 1, (K, 2)),
                              rng.uniform(-np.pi, np.pi, K)])
    return states, surfaces


def random_basis(widths, h_net, seed=1):
    rng = np.random.default_rng(seed)
    sizes = [NUM_FEATURES, *widths, 3 * h_net]
    weights = tuple(rng.normal(0, 1 / np.sqrt(n), (m, n)) for n, m in zip(sizes, sizes[1:]))
    biases = tuple(rng.normal(0, 0.1, m) for m in sizes[1:])
    h = h_net + 3
    return DisturbanceBasis(weights, biases, h_net, 4.0, np.zeros(h), np.eye(h))


@pytest.fixture(scope="module")
def shipped():
    return load_shipped_model()


@pytest.fixture()
def shipped_file(shipped, tmp_path):
    path = tmp_path / "phi.onnx"
    export_onnx(shipped, path)
    return path


def test_shipped_model_matches_numpy(shipped, shipped_file):
    states, surfaces = random_states(1000)
    heights = states[:, 2] - surfaces[:, 2]
    assert (heights < MAX_HEIGHT).sum() > 200 and (heights > MAX_HEIGHT).sum() > 200
    diff = max_difference(shipped, shipped_file, states, surfaces)
    assert diff <= TOL, diff


def test_batch_of_one_and_shared_surface(shipped, shipped_file):
    states, surfaces = random_states(1, seed=3)
    assert max_difference(shipped, shipped_file, states, surfaces) <= TOL
    assert max_difference(shipped, shipped_file, states[0], surfaces[0]) <= TOL
    states, _ = random_states(7, seed=4)
    assert max_difference(shipped, phi_graph(shipped), states, np.zeros(6)) <= TOL


@pytest.mark.parametrize("widths,h_net", [((16,), 2), ((8, 12, 8), 4), ((), 1)])
def test_other_architectures_match(widths, h_net, tmp_path):
    basis = random_basis(widths, h_net)
    path = tmp_path / "small.onnx"
    export_onnx(basis, path)
    states, surfaces = random_states(200, seed=5)
    assert max_difference(basis, path, states, surfaces) <= TOL


def test_interface_names_dtypes_shapes(shipped, shipped_file):
    model = onnx.load(str(shipped_file))
    onnx.checker.check_model(model)

    def dims(info):
        return [d.dim_param or d.dim_value for d in info.type.tensor_type.shape.dim]

    assert tuple(i.name for i in model.graph.input) == INPUTS == ("state", "surface")
    assert tuple(o.name for o in model.graph.output) == OUTPUTS == ("phi",)
    assert [dims(i) for i in model.graph.input] == [["K", 9], ["K", 6]]
    assert dims(model.graph.output[0]) == ["K", 3, shipped.h]
    double = onnx.TensorProto.DOUBLE
    assert all(v.type.tensor_type.elem_type == double
               for v in [*model.graph.input, *model.graph.output])
    assert all(t.data_type == double for t in model.graph.initializer
               if t.name.startswith(("W", "b")))
    props = {p.key: p.value for p in model.metadata_props}
    assert int(props["h_net"]) == shipped.h_net and int(props["h"]) == shipped.h
    assert float(props["gamma"]) == shipped.gamma and float(props["max_height"]) == MAX_HEIGHT
    assert "state (K, 9)" in props["inputs"] and "phi (K, 3" in props["outputs"]
    assert model.doc_string and model.graph.doc_string

    session = onnxruntime.InferenceSession(str(shipped_file), providers=["CPUExecutionProvider"])
    assert [(i.name, i.type, i.shape) for i in session.get_inputs()] == [
        ("state", "tensor(double)", ["K", 9]), ("surface", "tensor(double)", ["K", 6])]
    states, surfaces = random_states(5, seed=6)
    (phi,) = session.run(None, {"state": states, "surface": surfaces})
    assert phi.dtype == np.float64 and phi.shape == (5, 3, shipped.h)
    np.testing.assert_array_equal(phi[:, :, shipped.h_net:], np.broadcast_to(np.eye(3), (5, 3, 3)))


def test_altered_graph_is_detected(shipped, tmp_path):
    weights = [W.copy() for W in shipped.weights]
    weights[1] += 0.01  # every unit of the second layer (one entry may feed a dead unit)
    altered = DisturbanceBasis(tuple(weights), shipped.biases, shipped.h_net, shipped.gamma,
                               shipped.a_init, shipped.p_init)
    path = tmp_path / "altered.onnx"
    export_onnx(altered, path)
    states, surfaces = random_states(1000, seed=7)
    assert max_difference(altered, path, states, surfaces) <= TOL
    assert max_difference(shipped, path, states, surfaces) > TOL


def test_onnx_not_imported_by_package():
    code = ("import sys, drake_mlmpc, drake_mlmpc.learning, drake_mlmpc.learning.onnx_export; "
            "assert 'onnx' not in sys.modules and 'onnxruntime' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_missing_extra_message(shipped, monkeypatch):
    monkeypatch.setitem(sys.modules, "onnx", None)
    with pytest.raises(ImportError, match=r"pip install 'drake-mlmpc\[onnx\]'"):
        onnx_export.phi_graph(shipped)
