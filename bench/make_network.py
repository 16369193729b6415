#!/usr/bin/env python3
"""Writes a synthetic network for the benchmark's network case: an MLP
(K inputs, two hidden ReLU layers of H units, 3 outputs) over the spec of
bench/make_space.py K (K numeric factors of size 10), fed the `factors`
encoding. Its decision follows make_space's: action 0 (A) where the coordinates
sum to at most 5*K, action 1 (B) elsewhere; one hidden unit carries the sum, the
others are seeded noise that the network computes but that never decides.
Usage: /usr/bin/python3 bench/make_network.py K H OUT.onnx   (Debian python3-onnx, python3-numpy)
"""
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper


def main():
    k, hidden, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    rng = np.random.default_rng(7)
    w1 = rng.normal(0, 0.3, (k, hidden)).astype(np.float32)
    b1 = rng.normal(0, 0.3, hidden).astype(np.float32)
    w1[:, 0], b1[0] = 1, 0  # unit 0: the sum of the coordinates
    w2 = rng.normal(0, 0.3, (hidden, hidden)).astype(np.float32)
    w2[:, 0], w2[0, 0] = 0, 1  # unit 0 passes the sum on
    b2 = np.zeros(hidden, np.float32)
    w3 = rng.normal(0, 0.001, (hidden, 3)).astype(np.float32)
    w3[0] = [-1, 1, 0]
    b3 = np.array([5 * k + 0.5, -5 * k - 0.5, -100], np.float32)  # ties never: the sum is an integer
    layers = [("MatMul", "obs", "w1", "m1"), ("Add", "m1", "b1", "a1"), ("Relu", "a1", None, "h1"),
              ("MatMul", "h1", "w2", "m2"), ("Add", "m2", "b2", "a2"), ("Relu", "a2", None, "h2"),
              ("MatMul", "h2", "w3", "m3"), ("Add", "m3", "b3", "logits")]
    nodes = [helper.make_node(op, [a] + ([b] if b else []), [o]) for op, a, b, o in layers]
    weights = {"w1": w1, "b1": b1, "w2": w2, "b2": b2, "w3": w3, "b3": b3}
    graph = helper.make_graph(nodes, "mlp", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["N", k])],
                              [helper.make_tensor_value_info("logits", TensorProto.FLOAT, ["N", 3])],
                              [numpy_helper.from_array(v, n) for n, v in weights.items()])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, out)
    with open(out + ".yaml", "w") as f:
        f.write("# bench/make_network.py: the factors encoding of the gridK spec\n"
                "input: obs\noutput: logits\nencoding: factors\n")


if __name__ == "__main__":
    main()
