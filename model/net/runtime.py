"""The inference network's shared MLPs on ONNX Runtime (issue #25), everything else in torch.

On this project's 2-core CPUs torch's linear layers run at a fraction of what ONNX Runtime's
fused Gemm + ReLU kernels reach on the same matrices (2.5-5.5x on the network's MLP shapes,
docs/INFERENCE.md), and the shared MLPs are most of the forward pass. Sampling, grouping,
interpolation and the heads' bin reading stay in numpy and torch, as they are: only each
``PointMLP`` is replaced by a module that hands its rows to an ONNX Runtime session.

    from model.net.runtime import mlps_on_onnxruntime
    network = mlps_on_onnxruntime(fuse_for_inference(network))   # inference only: no autograd

Each MLP becomes a small graph built here from its layers (``Gemm`` with the weights as
initializers, ``Relu``), so no exporter runs and the graph is the module's arithmetic, layer for
layer. The outputs equal the eager network's to float rounding (a test bounds it on the sample
view).
"""

from __future__ import annotations

import numpy as np
import onnx
import onnxruntime
import torch
from onnx import TensorProto, helper, numpy_helper
from torch import nn

from model.net.pointnet2 import PointMLP

OPSET = 17
IR_VERSION = 10  # the newest that every onnxruntime this project pins reads


def mlp_graph(mlp: PointMLP) -> bytes:
    """The ONNX model of a batch-norm-free ``PointMLP``: rows (N, C_in) -> (N, C_out)."""
    nodes, initializers, current = [], [], "rows"
    for index, layer in enumerate(mlp):
        if isinstance(layer, nn.Linear):
            weight, bias = f"weight_{index}", f"bias_{index}"
            initializers.append(numpy_helper.from_array(layer.weight.detach().float().numpy(), weight))
            has_bias = layer.bias is not None
            bias_values = layer.bias.detach().float().numpy() if has_bias else np.zeros(layer.out_features, np.float32)
            initializers.append(numpy_helper.from_array(bias_values, bias))
            nodes.append(helper.make_node("Gemm", [current, weight, bias], [f"linear_{index}"], transB=1))
            current = f"linear_{index}"
        elif isinstance(layer, nn.ReLU):
            nodes.append(helper.make_node("Relu", [current], [f"relu_{index}"]))
            current = f"relu_{index}"
        else:
            raise ValueError(f"mlp_graph: layer {index} is a {type(layer).__name__}; fold batch norms first (fuse_for_inference)")
    width_in, width_out = mlp[0].in_features, next(layer for layer in reversed(mlp) if isinstance(layer, nn.Linear)).out_features
    graph = helper.make_graph(
        [*nodes, helper.make_node("Identity", [current], ["features"])],
        "point_mlp",
        [helper.make_tensor_value_info("rows", TensorProto.FLOAT, ["rows", width_in])],
        [helper.make_tensor_value_info("features", TensorProto.FLOAT, ["rows", width_out])],
        initializers,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], ir_version=IR_VERSION)
    onnx.checker.check_model(model)
    return model.SerializeToString()


def session_options(threads: int) -> onnxruntime.SessionOptions:
    options = onnxruntime.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.graph_optimization_level = onnxruntime.GraphOptimizationLevel.ORT_ENABLE_ALL
    # Dozens of sessions share the cores with torch's own threads: idle ones must sleep, not spin.
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return options


class RuntimeMLP(nn.Module):
    """A ``PointMLP`` evaluated by ONNX Runtime, on the same channels-last (..., C) features."""

    def __init__(self, mlp: PointMLP, threads: int):
        super().__init__()
        self.session = onnxruntime.InferenceSession(mlp_graph(mlp), session_options(threads), providers=["CPUExecutionProvider"])

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        if features.requires_grad:
            raise RuntimeError("RuntimeMLP is for inference: ONNX Runtime does not differentiate")
        shape = features.shape
        rows = features.detach().reshape(-1, shape[-1]).float().contiguous().numpy()
        (out,) = self.session.run(None, {"rows": rows})
        return torch.from_numpy(out).reshape(*shape[:-1], out.shape[-1])


def mlps_on_onnxruntime(network: nn.Module, threads: int | None = None) -> nn.Module:
    """Replace every ``PointMLP`` of an eval-mode, batch-norm-folded network by a ``RuntimeMLP``
    (``threads``: ONNX Runtime's per session; default torch's). Returns the network, modified."""
    threads = threads or torch.get_num_threads()
    if network.training:
        raise ValueError("mlps_on_onnxruntime: the network is in training mode; call it on an inference network (eval, fused)")
    for module in list(network.modules()):
        for child_name, child in list(module.named_children()):
            if isinstance(child, PointMLP):
                setattr(module, child_name, RuntimeMLP(child, threads))
    return network
