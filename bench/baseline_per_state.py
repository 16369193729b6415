#!/usr/bin/env python3
"""The per-state baseline: the thesis' reference BFS (Algorithm 1), asking the
network once per dequeued state, as the reference implementation does.

The ONNX file's MLP (Gemm/MatMul+Add, Relu) is rebuilt in torch from its
initializers, so the network runs in torch, as in the reference
implementation's Stable-Baselines3 policy. Prints JSON: action, region size,
visited, opened, search seconds (model loading excluded).

Usage: /usr/bin/python3 bench/baseline_per_state.py MODEL.onnx x,y,P,D [--table CSV]
"""
import json
import sys
import time
from collections import deque

import onnx
import torch
from onnx import numpy_helper

SIZES = [5, 5, 5, 4]  # Taxi-v3: x, y, P, D


def load_mlp(path):
    model = onnx.load(path)
    init = {t.name: torch.from_numpy(numpy_helper.to_array(t).copy()) for t in model.graph.initializer}
    layers = []
    for node in model.graph.node:
        if node.op_type == "Gemm":
            trans_b = next((a.i for a in node.attribute if a.name == "transB"), 0)
            w = init[node.input[1]]
            lin = torch.nn.Linear(w.shape[1] if trans_b else w.shape[0], w.shape[0] if trans_b else w.shape[1])
            lin.weight.data = w if trans_b else w.t().contiguous()
            lin.bias.data = init[node.input[2]]
            layers.append(lin)
        elif node.op_type == "MatMul":
            w = init[node.input[1]]
            lin = torch.nn.Linear(w.shape[0], w.shape[1], bias=False)
            lin.weight.data = w.t().contiguous()
            layers.append(lin)
        elif node.op_type == "Add" and layers and isinstance(layers[-1], torch.nn.Linear):
            layers[-1].bias = torch.nn.Parameter(init[node.input[1]])
        elif node.op_type == "Relu":
            layers.append(torch.nn.ReLU())
        elif node.op_type != "Identity":
            raise SystemExit(f"unsupported operator {node.op_type}")
    return torch.nn.Sequential(*layers).eval()


def index(s):
    return ((s[0] * 5 + s[1]) * 5 + s[2]) * 4 + s[3]


def neighbours(s):
    x, y, p, d = s
    for nx in (x - 1, x + 1):
        if 0 <= nx < 5:
            yield (nx, y, p, d)
    for ny in (y - 1, y + 1):
        if 0 <= ny < 5:
            yield (x, ny, p, d)
    for np_ in range(5):
        if np_ != p:
            yield (x, y, np_, d)
    for nd in range(4):
        if nd != d:
            yield (x, y, p, nd)


def main():
    path, seed = sys.argv[1], tuple(int(v) for v in sys.argv[2].split(","))
    if "--table" in sys.argv:
        labels = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]
        P, D = ["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"]
        table = {}
        for line in open(sys.argv[sys.argv.index("--table") + 1]).read().split("\n")[1:]:
            if line:
                x, y, p, d, a = line.split(",")
                table[(int(x), int(y), P.index(p), D.index(d))] = labels.index(a)
        policy = table.__getitem__
    else:
        net = load_mlp(path)
        torch.set_num_threads(1)

        def policy(s):
            obs = torch.zeros(1, 500)
            obs[0, index(s)] = 1.0
            with torch.no_grad():
                return int(net(obs).argmax(1)[0])

    start = time.perf_counter()
    a0 = policy(seed)
    queue, visited, region, opened = deque([seed]), {seed}, [], 0
    while queue:
        s = queue.popleft()
        opened += 1
        if policy(s) == a0:
            region.append(s)
            for n in neighbours(s):
                if n not in visited:
                    visited.add(n)
                    queue.append(n)
    elapsed = time.perf_counter() - start
    print(json.dumps({"action": a0, "region_size": len(region), "visited": len(visited), "opened": opened,
                      "search_s": elapsed}))


if __name__ == "__main__":
    main()
