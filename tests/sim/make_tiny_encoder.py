#!/usr/bin/env python3
"""A tiny ONNX policy encoder for tests/sim/test_onnx_encoder.cpp, built with
python3-onnx: images [1, 6, 16, 16] -> Flatten -> MatMul(W) -> Tanh -> [1, 32].
Writes encoder.onnx and its weight matrix W.npy (1536 x 32) into OUTDIR."""
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(7)
    weights = (rng.normal(size=(6 * 16 * 16, 32)) / np.sqrt(6 * 16 * 16)).astype(np.float32)
    graph = helper.make_graph(
        [
            helper.make_node("Flatten", ["images"], ["flat"], axis=1),
            helper.make_node("MatMul", ["flat", "W"], ["projected"]),
            helper.make_node("Tanh", ["projected"], ["embedding"]),
        ],
        "tiny_encoder",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 6, 16, 16])],
        [helper.make_tensor_value_info("embedding", TensorProto.FLOAT, [1, 32])],
        [numpy_helper.from_array(weights, name="W")],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 11)])
    model.ir_version = 7
    onnx.checker.check_model(model)
    onnx.save(model, os.path.join(out, "encoder.onnx"))
    np.save(os.path.join(out, "W.npy"), weights)
    print(f"wrote {out}/encoder.onnx (onnx {onnx.__version__})")


if __name__ == "__main__":
    main()
