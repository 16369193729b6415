#!/usr/bin/env python3
"""A dense MLP over a grid of FACTORS numeric factors 0..SIZE-1 whose action is
1 exactly on the corner where every factor is at most 1, and 0 elsewhere:
a decision boundary far from most states, so that certified boxes (rrcf
--engine bounds) cover nearly all of the space. The hidden layers also carry
random units of small output weight, so the bounds must hold through real
mixing, not a diagonal network. Written by torch.onnx.export, with its spec.

Layers (WIDTH units each, ACT = relu or tanh):
  relu: h_i = relu(x_i - 1.5) for i < FACTORS, then u = relu(sum h_i); q0 = u, q1 = 0.25
  tanh: h_i = tanh(4 (x_i - 1.5)), then u = tanh(sum (h_i + 1) - 1);  q0 = u, q1 = 0
plus random units, each adding at most NOISE to |q0 - q1| over the whole grid.

Usage: corner_network.py OUT_DIR FACTORS SIZE WIDTH ACT   (python3-torch, python3-onnx)
Writes OUT_DIR/corner.yaml and OUT_DIR/corner.onnx."""
import os
import sys

import torch

NOISE = 0.05  # the random units' total share of |q0 - q1|, far below the corner's gap


def network(factors, size, width, act):
    torch.manual_seed(12)
    nonlinear = torch.nn.ReLU() if act == "relu" else torch.nn.Tanh()
    first, second, out = torch.nn.Linear(factors, width), torch.nn.Linear(width, width), torch.nn.Linear(width, 2)
    with torch.no_grad():
        for layer in (first, second, out):
            layer.weight.uniform_(-1, 1)
            layer.bias.uniform_(-1, 1)
        first.weight[:factors] = 0
        second.weight[0] = 0
        out.weight[:, :1] = 0
        for i in range(factors):
            first.weight[i, i] = 1.0 if act == "relu" else 4.0
            first.bias[i] = -1.5 if act == "relu" else -6.0
            second.weight[0, i] = 1.0
        second.weight[0, factors:] = 0
        second.bias[0] = 0.0 if act == "relu" else factors - 1.0
        # the random units of the second layer: at most |w| * (|h| bound) each, scaled to NOISE in all
        largest = (size * factors + 1.0) * width if act == "relu" else 1.0
        second.weight[1:, :factors] = 0  # the random part mixes only the random first-layer units
        out.weight[:, 1:] *= NOISE / (2 * (width - 1) * largest)
        out.weight[0, 0], out.weight[1, 0] = 1.0, 0.0
        out.bias[0], out.bias[1] = 0.0, 0.25 if act == "relu" else 0.0
    return torch.nn.Sequential(first, nonlinear, second, nonlinear, out)


def write(out_dir, factors, size, width, act):
    os.makedirs(out_dir, exist_ok=True)
    net = network(factors, size, width, act)
    torch.onnx.export(net, torch.zeros(1, factors), os.path.join(out_dir, "corner.onnx"), input_names=["obs"],
                      output_names=["q"], dynamic_axes={"obs": {0: "n"}, "q": {0: "n"}})
    lines = [f"name: corner-{factors}x{size}-{act}", "factors:"]
    lines += [f"  - {{name: x{i}, kind: numeric, range: [0, {size - 1}]}}" for i in range(factors)]
    lines += ["actions: [outside, corner]", "observation:", "  encoding: factors", "  input: obs", "  output: q"]
    with open(os.path.join(out_dir, "corner.yaml"), "w") as f:
        f.write("\n".join(lines) + "\n")
    return net


if __name__ == "__main__":
    write(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
