#!/usr/bin/env python3
"""Writes the example Taxi-v3 networks policies/taxi-v3/mlp-{0,50,100}.onnx.

An MLP over the one-hot Taxi-v3 observation (500 -> 64 -> 6, ReLU), trained by
imitation (cross-entropy) of policies/taxi-v3/optimal.csv and exported at three
stages of the same run: untrained (step 0), part-trained (half the steps) and
fully trained, each with its side-car (input/output names, encoding).
Deterministic: fixed seed, full-batch training on CPU, one thread.

Usage: /usr/bin/python3 tools/make_taxi_networks.py   (Debian python3-torch)
"""
import csv
import os

import torch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "policies", "taxi-v3")
ACTIONS = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]
P = ["R", "G", "Y", "B", "InTaxi"]
D = ["R", "G", "Y", "B"]
STEPS = 200
SIDECAR = "# How a Taxi-v3 state feeds this network (see docs/policies.md).\n" \
          "input: obs\noutput: logits\nencoding: one_hot_index\n"


def targets():
    y = torch.zeros(500, dtype=torch.long)
    with open(os.path.join(OUT, "optimal.csv")) as f:
        for row in csv.DictReader(f):
            s = ((int(row["x"]) * 5 + int(row["y"])) * 5 + P.index(row["P"])) * 4 + D.index(row["D"])
            y[s] = ACTIONS.index(row["action"])
    return y


def export(model, name):
    model.eval()
    path = os.path.join(OUT, name)
    torch.onnx.export(model, torch.zeros(1, 500), path, input_names=["obs"], output_names=["logits"],
                      dynamic_axes={"obs": {0: "batch"}, "logits": {0: "batch"}}, opset_version=13)
    with open(path + ".yaml", "w") as f:
        f.write(SIDECAR)
    model.train()


def accuracy(model, x, y):
    with torch.no_grad():
        return (model(x).argmax(1) == y).float().mean().item()


def main():
    torch.manual_seed(0)
    torch.set_num_threads(1)
    x, y = torch.eye(500), targets()
    model = torch.nn.Sequential(torch.nn.Linear(500, 64), torch.nn.ReLU(), torch.nn.Linear(64, 6))
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    for step in range(STEPS + 1):
        if step in (0, STEPS // 2, STEPS):
            stage = 100 * step // STEPS
            export(model, f"mlp-{stage}.onnx")
            print(f"mlp-{stage}.onnx: step {step}, imitation accuracy {accuracy(model, x, y):.3f}")
        if step == STEPS:
            break
        opt.zero_grad()
        loss = torch.nn.functional.cross_entropy(model(x), y)
        loss.backward()
        opt.step()


if __name__ == "__main__":
    main()
