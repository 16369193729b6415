#!/usr/bin/env python3
"""Writes the two-agent example policies of configs/tag-4x4.yaml (committed):
policies/tag-4x4/greedy.csv (one action column per agent) and joint.onnx, one
linear layer whose output is [N, agents, actions], with its side-car; and the
test fixture tests/fixtures/onnx/tag_per_agent.onnx, the same scores as one
output per agent ([N, actions] each, in the spec's order).

Both agents score the five moves linearly in the offsets dx = qx - px and
dy = qy - py and take the best (ties to the lowest action index, as argmax):
the predator closes in (east = dx, west = -dx, south = dy, north = -dy), the
prey sidesteps (north = dx, south = -dx, east = dy, west = -dy); staying scores 0.
Usage: /usr/bin/python3 tools/make_tag_game.py  (python3-onnx, python3-numpy)
"""
import os

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "policies", "tag-4x4")
ACTIONS = ["stay", "north", "south", "east", "west"]
# Rows: the inputs px, py, qx, qy; columns: predator's then prey's five moves.
W = np.zeros((4, 10), dtype=np.float32)
PX, PY, QX, QY = range(4)
for column, terms in {
    1: {PY: 1, QY: -1}, 2: {PY: -1, QY: 1}, 3: {PX: -1, QX: 1}, 4: {PX: 1, QX: -1},  # predator
    6: {PX: -1, QX: 1}, 7: {PX: 1, QX: -1}, 8: {PY: -1, QY: 1}, 9: {PY: 1, QY: -1},  # prey
}.items():
    for row, w in terms.items():
        W[row, column] = w


def best(scores):
    return max(range(len(scores)), key=lambda a: (scores[a], -a))


def write_table():
    with open(os.path.join(OUT, "greedy.csv"), "w") as f:
        f.write("px,py,qx,qy,action.predator,action.prey\n")
        for px in range(4):
            for py in range(4):
                for qx in range(4):
                    for qy in range(4):
                        scores = np.array([px, py, qx, qy]) @ W.astype(np.int64)
                        f.write(f"{px},{py},{qx},{qy},{ACTIONS[best(list(scores[:5]))]},"
                                f"{ACTIONS[best(list(scores[5:]))]}\n")


def save(graph, path, sidecar):
    """The graph as a checked ONNX model at path, and its side-car at path + .yaml."""
    model = helper.make_model(graph, producer_name="rrcf tools/make_tag_game.py",
                              opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 7
    onnx.checker.check_model(model)
    onnx.save(model, path)
    with open(path + ".yaml", "w") as f:
        f.write(sidecar)


def write_network():
    shape = numpy_helper.from_array(np.array([-1, 2, 5], dtype=np.int64), "shape")
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["obs", "W"], ["scores"]), helper.make_node("Reshape", ["scores", "shape"], ["joint"])],
        "tag-4x4-joint",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["N", 4])],
        [helper.make_tensor_value_info("joint", TensorProto.FLOAT, ["N", 2, 5])],
        [numpy_helper.from_array(W, "W"), shape])
    save(graph, os.path.join(OUT, "joint.onnx"),
         "# The joint network of configs/tag-4x4.yaml: the raw positions in, [N, agents, actions] out.\n"
         "input: obs\noutput: joint\nencoding: factors\nscale: [1, 1, 1, 1]\noffset: [0, 0, 0, 0]\n"
         "action_from: argmax\n")


def write_per_agent_network():
    fixtures = os.path.join(ROOT, "tests", "fixtures", "onnx")
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["obs", "W_predator"], ["predator"]),
         helper.make_node("MatMul", ["obs", "W_prey"], ["prey"])],
        "tag-4x4-per-agent",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["N", 4])],
        [helper.make_tensor_value_info("predator", TensorProto.FLOAT, ["N", 5]),
         helper.make_tensor_value_info("prey", TensorProto.FLOAT, ["N", 5])],
        [numpy_helper.from_array(np.ascontiguousarray(W[:, :5]), "W_predator"),
         numpy_helper.from_array(np.ascontiguousarray(W[:, 5:]), "W_prey")])
    save(graph, os.path.join(fixtures, "tag_per_agent.onnx"),
         "# One output per agent of configs/tag-4x4.yaml (tools/make_tag_game.py).\n"
         "input: obs\nencoding: factors\nscale: [1, 1, 1, 1]\noffset: [0, 0, 0, 0]\n")


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    write_table()
    write_network()
    write_per_agent_network()
