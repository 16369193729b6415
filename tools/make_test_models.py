#!/usr/bin/env python3
"""Writes the tiny ONNX test models under tests/fixtures/onnx/ (committed).

For each observation encoding, a linear model (MatMul + Add, seeded weights)
over a 48-state space (numeric a in [-1, 2], categorical c in {r, g, b},
cyclic h of 4), with the actions it must give, computed here by numpy from this
script's own encoding, as a CSV table the C++ tests compare against. Plus models
that must fail: NaN outputs, an action out of range, an unsupported operator, a
3-D output, tensors that claim more values than they hold. Usage: /usr/bin/python3 tools/make_test_models.py  (python3-onnx)
"""
import os

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests", "fixtures", "onnx")
A = [-1, 0, 1, 2]
C = ["r", "g", "b"]
H = 4
STATES = [(a, c, h) for a in range(4) for c in range(3) for h in range(H)]  # positions, row-major
SCALE = {"a": 0.5, "c": 1.0, "h": 2.0}
OFFSET = {"a": 1.0, "c": 0.0, "h": -1.0}
TEMPLATE_BASE = [0.25, 0.0, 0.7, -0.3, 0.0, 0.0]
TEMPLATE_SLOTS = {"a": 1, "c": 4, "h": 5}

SPEC = """# Test space for the ONNX encodings (tools/make_test_models.py).
name: onnx-fixture
factors:
  - {{name: a, kind: numeric, range: [-1, 2]}}
  - {{name: c, kind: categorical, values: [r, g, b]}}
  - {{name: h, kind: cyclic, size: 4}}
actions: [{actions}]
observation:
{observation}
"""


def values(pos):
    a, c, h = pos
    return [A[a], c, h]  # numeric value, categorical position, cyclic position


def encode(encoding, pos):
    if encoding == "one_hot_index":
        v = np.zeros(48, np.float32)
        v[STATES.index(pos)] = 1
        return v
    if encoding == "factors":
        return np.array([x * SCALE[n] + OFFSET[n] for x, n in zip(values(pos), "ach")], np.float32)
    if encoding == "one_hot_factors":
        v = np.zeros(4 + 3 + H, np.float32)
        v[pos[0]] = 1
        v[4 + pos[1]] = 1
        v[7 + pos[2]] = 1
        return v
    if encoding == "template":
        v = np.array(TEMPLATE_BASE, np.float32)
        for x, n in zip(values(pos), "ach"):
            v[TEMPLATE_SLOTS[n]] = x * SCALE[n] + OFFSET[n]
        return v
    raise ValueError(encoding)


def linear_model(name, width, outputs, rng, post=None, out_shape=None, extra=()):
    w = rng.normal(size=(width, outputs)).astype(np.float32)
    b = rng.normal(size=(outputs,)).astype(np.float32)
    nodes = [helper.make_node("MatMul", ["obs", "W"], ["xw"], name="matmul"),
             helper.make_node("Add", ["xw", "B"], ["q" if post is None else "pre"], name="add")]
    inits = [numpy_helper.from_array(w, "W"), numpy_helper.from_array(b, "B"), *extra]
    if post is not None:
        nodes += post
    graph = helper.make_graph(nodes, name, [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["N", width])],
                              [helper.make_tensor_value_info("q", TensorProto.FLOAT, out_shape or ["N", outputs])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="rrcf-fixtures")
    return model, w, b


def save(model, name):
    onnx.save(model, os.path.join(OUT, name))


def write_spec(name, observation, actions=4):
    labels = ", ".join(f"A{i}" for i in range(actions))
    with open(os.path.join(OUT, name), "w") as f:
        f.write(SPEC.format(actions=labels, observation=observation))


def write_expected(name, actions):
    with open(os.path.join(OUT, name), "w") as f:
        f.write("a,c,h,action\n")
        for pos, act in zip(STATES, actions):
            f.write(f"{A[pos[0]]},{C[pos[1]]},{pos[2]},{act}\n")


SCALES = "  scale: {a: 0.5, h: 2.0}\n  offset: {a: 1.0, h: -1.0}"


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(1213)
    observations = {
        "one_hot_index": "  encoding: one_hot_index",
        "factors": "  encoding: factors\n" + SCALES,
        "one_hot_factors": "  encoding: one_hot_factors",
        "template": "  encoding: template\n  base: [0.25, 0, 0.7, -0.3, 0, 0]\n  slots: {a: 1, c: 4, h: 5}\n" + SCALES,
    }
    for encoding, obs in observations.items():
        width = len(encode(encoding, STATES[0]))
        model, w, b = linear_model(encoding, width, 4, rng)
        save(model, f"{encoding}.onnx")
        write_spec(f"{encoding}.yaml", obs)
        q = np.stack([encode(encoding, s) for s in STATES]) @ w + b
        write_expected(f"{encoding}.expected.csv", q.argmax(1))

    # action_from: value -- an [N,1] output holding a + 1 (the action index).
    w = np.array([[1.0], [0.0], [0.0]], np.float32)
    nodes = [helper.make_node("MatMul", ["obs", "W"], ["xw"]), helper.make_node("Add", ["xw", "B"], ["q"])]
    inits = [numpy_helper.from_array(w, "W"), numpy_helper.from_array(np.array([1.0], np.float32), "B")]
    graph = helper.make_graph(nodes, "value", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["N", 3])],
                              [helper.make_tensor_value_info("q", TensorProto.FLOAT, ["N", 1])], inits)
    save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)]), "value.onnx")
    write_spec("value.yaml", "  encoding: factors\n  action_from: value")
    write_expected("value.expected.csv", [A[s[0]] + 1 for s in STATES])

    # Failures, all over the factors encoding (3 inputs).
    model, _, _ = linear_model("nan", 3, 4, np.random.default_rng(5), post=[  # sqrt(-|x|): NaN
        helper.make_node("Abs", ["pre"], ["abs"]), helper.make_node("Neg", ["abs"], ["neg"]),
        helper.make_node("Sqrt", ["neg"], ["q"])])
    save(model, "nan.onnx")
    model, w, b = linear_model("wide", 3, 6, np.random.default_rng(6))
    save(model, "wide.onnx")  # 6 outputs against 4 declared actions
    model, _, _ = linear_model("wide_free", 3, 6, np.random.default_rng(6), out_shape=["N", "K"])
    save(model, "wide_free.onnx")  # the same, its width left free: caught per answer, not at load
    model, _, _ = linear_model("unsupported", 3, 4, rng, post=[
        helper.make_node("FrobnicateOp", ["pre"], ["q"], name="frob", domain="com.example")])
    model.opset_import.append(helper.make_opsetid("com.example", 1))
    save(model, "unsupported.onnx")
    model, _, _ = linear_model("threed", 3, 4, rng, out_shape=["N", 2, 2],
                               post=[helper.make_node("Reshape", ["pre", "shape"], ["q"], name="reshape")],
                               extra=[numpy_helper.from_array(np.array([-1, 2, 2], np.int64), "shape")])
    save(model, "threed.onnx")
    # Damaged files whose tensors claim more values than they hold (OpenCV's
    # importer trusts the dims and reads past the end): an initializer, a Constant.
    model, _, _ = linear_model("lying", 3, 4, rng)
    model.graph.initializer[0].dims[1] = 4000
    save(model, "lying_initializer.onnx")
    model, _, _ = linear_model("lying_constant", 3, 4, rng, post=[
        helper.make_node("Constant", [], ["k"], name="const", value=numpy_helper.from_array(np.ones(4, np.float32))),
        helper.make_node("Add", ["pre", "k"], ["q"], name="add_k")])
    model.graph.node[2].attribute[0].t.dims[0] = 1 << 30
    save(model, "lying_constant.onnx")
    write_spec("failing.yaml", "  encoding: factors")

    # A two-factor linear model for big spaces (tests/e2e/test_limits.py: 2^33 states).
    w = np.array([[1.0, -1.0], [-1.0, 1.0]], np.float32)
    nodes = [helper.make_node("MatMul", ["obs", "W"], ["q"])]
    graph = helper.make_graph(nodes, "diagonal", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["N", 2])],
                              [helper.make_tensor_value_info("q", TensorProto.FLOAT, ["N", 2])],
                              [numpy_helper.from_array(w, "W")])
    save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)]), "diagonal.onnx")
    print("wrote", sorted(os.listdir(OUT)))


if __name__ == "__main__":
    main()
