#!/usr/bin/env python3
"""rrcf from Python, end to end: the Taxi-v3 network shipped in policies/, and a
FrozenLake 8x8 value-iteration policy made here from Gymnasium's own model.
Trains nothing. Needs the package (pip install ./python); FrozenLake needs
gymnasium, the picture matplotlib (each skipped, with a line, when absent).

    python3 examples/python/explain.py --out /tmp/rrcf-example
"""
import argparse
import os

import numpy

import rrcf

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")


def show(title, report):
    seed, cf = report["seed"], report["counterfactuals"]
    print(f"{title}: {seed['state']} takes {seed['action_label']}; robustness region {report['region']['size']} "
          f"states; rho {cf['rho']}, {len(cf['minimal'])} minimal counterfactuals:")
    for m in cf["minimal"][:4]:
        print(f"    {m['state']} => {m['action_label']} (distance {m['distance']})")


def taxi():
    spec = rrcf.Spec.load(os.path.join(ROOT, "configs", "taxi-v3.yaml"))
    network = os.path.join(ROOT, "policies", "taxi-v3", "mlp-100.onnx")
    show("Taxi-v3 (mlp-100.onnx)", rrcf.explain(spec, network, {"x": 0, "y": 1, "P": "Y", "D": "G"}))


def value_iteration(env, gamma=0.99, tolerance=1e-10):
    """The optimal action per state from the environment's own transition table env.unwrapped.P."""
    model = env.unwrapped.P
    n, k = env.observation_space.n, env.action_space.n
    value = numpy.zeros(n)
    while True:
        q = numpy.array([[sum(p * (r + gamma * value[t] * (not done)) for p, t, r, done in model[s][a])
                          for a in range(k)] for s in range(n)])
        if numpy.max(numpy.abs(q.max(axis=1) - value)) < tolerance:
            return q.argmax(axis=1)
        value = q.max(axis=1)


def frozenlake(out):
    try:
        import gymnasium
    except ImportError:
        print("FrozenLake: skipped (gymnasium is not importable)")
        return
    env = gymnasium.make("FrozenLake-v1", map_name="8x8")
    spec = rrcf.Spec.from_env(env)  # factors row, col; holes and the goal forbidden
    best = value_iteration(env)
    policy = lambda positions: best[positions[:, 0] * 8 + positions[:, 1]]  # noqa: E731 - the env's index
    show("FrozenLake-v1 8x8 (value iteration)", rrcf.explain(spec, policy, {"row": 0, "col": 0}))
    atlas = rrcf.atlas(spec, policy)
    rho = atlas["rho"].reshape(8, 8)
    print(f"FrozenLake atlas: {atlas['summary']['regions']['count']} regions over "
          f"{atlas['summary']['valid_states']} valid states; rho per cell (-1 forbidden):")
    print("\n".join("    " + " ".join(f"{v:2d}" for v in row) for row in rho))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("FrozenLake picture: skipped (matplotlib is not importable)")
        return
    fig, ax = plt.subplots(figsize=(4, 4))
    ax.imshow(numpy.ma.masked_less(rho, 0), cmap="viridis")
    arrows = {"LEFT": "<", "DOWN": "v", "RIGHT": ">", "UP": "^"}
    for r in range(8):
        for c in range(8):
            a = atlas["action"][r * 8 + c]
            ax.text(c, r, arrows[spec.actions[a]] if a >= 0 else env.unwrapped.desc[r][c].decode(), ha="center",
                    va="center", color="white" if a >= 0 else "black")  # a hole or the goal: no decision
    ax.set_title("FrozenLake 8x8: action, and rho (colour)")
    os.makedirs(out, exist_ok=True)
    fig.savefig(os.path.join(out, "frozenlake-atlas.png"), dpi=80)
    print(f"FrozenLake picture: {os.path.join(out, 'frozenlake-atlas.png')}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="rrcf-example", help="where the picture goes")
    args = parser.parse_args()
    taxi()
    frozenlake(args.out)


if __name__ == "__main__":
    main()
