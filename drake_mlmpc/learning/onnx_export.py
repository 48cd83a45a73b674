"""The learned basis phi(x, x_r) as an ONNX graph, for inference outside Python/numpy.

The graph is built by hand with ``onnx.helper`` from a :class:`~.basis.DisturbanceBasis`
(no torch export) and computes exactly what :meth:`DisturbanceBasis.evaluate` does, in
float64: the feature map z = [v, r3(eta), min(p_z - s_z, MAX_HEIGHT)], the ReLU MLP and
phi = [N(z) reshaped (3, h_net) | I_3]. :func:`max_difference` checks a graph against
numpy with onnxruntime.

``onnx`` (and ``onnxruntime`` for :func:`max_difference`) are an optional extra: they are
imported inside the functions, so the package never imports them unless this is used.

Inputs (batch dimension ``K`` dynamic, float64):

* ``state`` (K, 9): x = [p (m, world frame, z up), v (m/s), eta = ZYX Euler angles
  roll, pitch, yaw (rad)];
* ``surface`` (K, 6): x_r, the position (m) and velocity (m/s) of the surface under
  the vehicle (only its height s_z = surface[:, 2] enters phi).

Output: ``phi`` (K, 3, h), h = h_net + 3, float64, newtons per unit coefficient:
f_d = phi @ a.
"""

from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING, Union

import numpy as np

from .basis import DisturbanceBasis
from .features import MAX_HEIGHT, NUM_FEATURES

if TYPE_CHECKING:  # pragma: no cover
    import onnx

INPUTS = ("state", "surface")
OUTPUTS = ("phi",)
#: The ONNX operator set the graph uses (onnxruntime >= 1.13 runs it).
OPSET = 17
#: IR version matching :data:`OPSET` (so that older runtimes accept the file too).
IR_VERSION = 8
_MISSING = ("ONNX export needs the optional extra: pip install 'drake-mlmpc[onnx]' "
            "(onnx, onnxruntime)")
_LAYOUT = {
    "inputs": "state (K, 9) float64 = [p (m, z up), v (m/s), eta roll, pitch, yaw (rad, ZYX)]; "
              "surface (K, 6) float64 = x_r, surface position (m) and velocity (m/s)",
    "outputs": "phi (K, 3, h_net + 3) float64 [N per unit coefficient] = [N(z) | I_3], "
               "f_d = phi @ a",
}


def _import(name: str):
    """Imports the optional module ``name`` or raises the extra's ImportError."""
    try:
        return __import__(name)
    except ImportError as err:
        raise ImportError(_MISSING) from err


def phi_graph(basis: DisturbanceBasis) -> "onnx.ModelProto":
    """The ONNX model computing phi(state, surface) for ``basis`` (checked with
    ``onnx.checker.check_model``)."""
    onnx = _import("onnx")
    from onnx import TensorProto, helper, numpy_helper

    inits = []
    nodes = []

    def const(name: str, value) -> str:
        inits.append(numpy_helper.from_array(np.asarray(value), name))
        return name

    def node(op: str, inputs, name: str, **attrs) -> str:
        nodes.append(helper.make_node(op, list(inputs), [name], name=name, **attrs))
        return name

    i64 = lambda *v: np.array(v, dtype=np.int64)  # noqa: E731
    one = const("one", i64(1))

    def cols(src: str, start: int, stop: int, name: str) -> str:
        return node("Slice", [src, const(f"{name}_start", i64(start)),
                              const(f"{name}_stop", i64(stop)), one], name)

    # Feature map z (K, 7): order of operations as in dynamics._thrust_direction_from.
    v = cols("state", 3, 6, "v")
    eta = cols("state", 6, 9, "eta")
    c, s = node("Cos", [eta], "cos_eta"), node("Sin", [eta], "sin_eta")
    split = const("split_ones", i64(1, 1, 1))
    for trig, names in ((c, ("cr", "cp", "cy")), (s, ("sr", "sp", "sy"))):
        nodes.append(helper.make_node("Split", [trig, split], list(names), name=f"split_{trig}",
                                      axis=1))
    r3x = node("Add", [node("Mul", [node("Mul", ["cy", "sp"], "cy_sp"), "cr"], "cy_sp_cr"),
                       node("Mul", ["sy", "sr"], "sy_sr")], "r3x")
    r3y = node("Sub", [node("Mul", [node("Mul", ["sy", "sp"], "sy_sp"), "cr"], "sy_sp_cr"),
                       node("Mul", ["cy", "sr"], "cy_sr")], "r3y")
    r3z = node("Mul", ["cp", "cr"], "r3z")
    height = node("Sub", [cols("state", 2, 3, "p_z"), cols("surface", 2, 3, "s_z")], "height")
    clipped = node("Min", [height, const("max_height", np.array([MAX_HEIGHT]))], "height_clip")
    act = node("Concat", [v, r3x, r3y, r3z, clipped], "z", axis=1)

    # MLP: a <- a W^T + b, ReLU between layers, none after the last.
    last = len(basis.weights) - 1
    for i, (W, b) in enumerate(zip(basis.weights, basis.biases)):
        act = node("MatMul", [act, const(f"W{i}_T", np.ascontiguousarray(W.T, dtype=float))],
                   f"matmul{i}")
        act = node("Add", [act, const(f"b{i}", np.asarray(b, dtype=float))], f"layer{i}")
        if i < last:
            act = node("Relu", [act], f"relu{i}")

    # phi = [N(z) reshaped (K, 3, h_net) | I_3 broadcast to (K, 3, 3)].
    net = node("Reshape", [act, const("net_shape", i64(0, 3, basis.h_net))], "net_block")
    batch = node("Shape", ["state"], "batch", start=0, end=1)
    eye_shape = node("Concat", [batch, const("three_three", i64(3, 3))], "eye_shape", axis=0)
    eye = node("Expand", [const("eye3", np.eye(3)[None]), eye_shape], "bias_block")
    nodes.append(helper.make_node("Concat", [net, eye], ["phi"], name="phi", axis=2))

    dbl = TensorProto.DOUBLE
    graph = helper.make_graph(
        nodes, "disturbance_basis_phi",
        [helper.make_tensor_value_info("state", dbl, ["K", 9]),
         helper.make_tensor_value_info("surface", dbl, ["K", 6])],
        [helper.make_tensor_value_info("phi", dbl, ["K", 3, basis.h])],
        initializer=inits, doc_string=__doc__)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              ir_version=IR_VERSION, producer_name="drake_mlmpc",
                              doc_string=__doc__)
    meta = dict(_LAYOUT, h_net=basis.h_net, h=basis.h, gamma=float(basis.gamma),
                max_height=MAX_HEIGHT, num_features=NUM_FEATURES,
                num_layers=len(basis.weights),
                layer_widths=json.dumps([int(W.shape[0]) for W in basis.weights]))
    helper.set_model_props(model, {k: str(v) for k, v in meta.items()})
    onnx.checker.check_model(model, full_check=True)
    return model


def export_onnx(basis: DisturbanceBasis, path: Union[str, os.PathLike]) -> None:
    """Writes :func:`phi_graph` of ``basis`` to the file ``path`` (conventionally ``.onnx``),
    atomically."""
    from ..core.files import atomic_path
    onnx = _import("onnx")
    model = phi_graph(basis)
    with atomic_path(os.fspath(path)) as tmp:
        onnx.save_model(model, tmp)


def max_difference(basis: DisturbanceBasis,
                   path_or_model: Union[str, os.PathLike, "onnx.ModelProto"],
                   states: np.ndarray, surfaces: np.ndarray) -> float:
    """max |phi_onnx - basis.evaluate| over ``states`` (K, 9) and ``surfaces`` (K, 6) or (6,),
    phi_onnx run with onnxruntime (CPU) from a model file or ModelProto. A NaN on one side
    only counts as an infinite difference."""
    ort = _import("onnxruntime")
    source = (os.fspath(path_or_model) if isinstance(path_or_model, (str, os.PathLike))
              else path_or_model.SerializeToString())
    session = ort.InferenceSession(source, providers=["CPUExecutionProvider"])
    states = np.ascontiguousarray(np.atleast_2d(states), dtype=np.float64)
    surfaces = np.ascontiguousarray(np.broadcast_to(np.asarray(surfaces, dtype=np.float64),
                                                    (len(states), 6)))
    (got,) = session.run(list(OUTPUTS), {"state": states, "surface": surfaces})
    want = basis.evaluate(states, surfaces)
    if got.shape != want.shape:
        return float("inf")
    diff = np.abs(got - want)
    diff[np.isnan(got) & np.isnan(want)] = 0.0
    diff[np.isnan(diff)] = np.inf
    return float(diff.max()) if diff.size else 0.0
