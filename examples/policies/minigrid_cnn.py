"""A PyTorch policy that builds its own observation: MiniGrid's egocentric 7x7x3
image (object, colour, state per cell) from the factored state, fed to the small
CNN of the MiniGrid starter files. No fixed encoding could feed this network;
a process policy can.

    rrcf explain --spec configs/minigrid-empty-6x6.yaml \
      --policy 'exec:python3 examples/policies/minigrid_cnn.py' --state 1,1,right,4,4

Options: --weights FILE loads a state dict (torch.load(..., weights_only=True));
without it the weights come from torch.manual_seed(2), so the answers are fixed.
--table FILE writes the policy's action for every valid state as a CSV table
instead of serving (the tests compare the two).
"""
import argparse
import os
import sys

import torch
from torch import nn

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python"))
from rrcf_policy import serve  # noqa: E402

EMPTY, WALL, GOAL = (1, 0, 0), (2, 5, 0), (8, 1, 0)
SIZE = 6  # the room, outer ring included
FORWARD = {"right": (1, 0), "down": (0, 1), "left": (-1, 0), "up": (0, -1)}


def cell(x, y, goal):
    # Outside the room MiniGrid's view (Grid.slice) holds walls too, not unseen cells.
    if not (0 <= x < SIZE and 0 <= y < SIZE) or x in (0, SIZE - 1) or y in (0, SIZE - 1):
        return WALL
    return GOAL if (x, y) == goal else EMPTY


def image(x, y, heading, goal):
    """The 7x7x3 view: the agent at the bottom middle, looking up the image."""
    fx, fy = FORWARD[heading]
    rx, ry = -fy, fx  # to the agent's right
    view = torch.zeros(3, 7, 7)
    for row in range(7):
        for col in range(7):
            ahead, right = 6 - row, col - 3
            view[:, row, col] = torch.tensor(cell(x + ahead * fx + right * rx, y + ahead * fy + right * ry, goal))
    return view


class Cnn(nn.Module):
    def __init__(self, actions):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(3, 16, 2), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(16, 32, 2), nn.ReLU(),
            nn.Conv2d(32, 64, 2), nn.ReLU(), nn.Flatten(),
            nn.Linear(64, actions))

    def forward(self, obs):
        return self.net(obs)


def load(weights, actions):
    torch.manual_seed(2)
    model = Cnn(actions)
    if weights:
        model.load_state_dict(torch.load(weights, weights_only=True))
    return model.eval()


def observations(states, space):
    rows = []
    for s in states:
        v = space.values(s)
        rows.append(image(v["x"], v["y"], v["dir"], (v["goal_x"], v["goal_y"])))
    return torch.stack(rows)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights")
    parser.add_argument("--table")
    args = parser.parse_args()
    torch.set_num_threads(1)
    models = {}

    def act(states, space):
        if len(space.actions) not in models:
            models[len(space.actions)] = load(args.weights, len(space.actions))
        with torch.no_grad():
            return models[len(space.actions)](observations(states, space)).argmax(dim=1).tolist()

    if args.table:
        write_table(args.table, act)
    else:
        serve(act, name="minigrid cnn" + (" " + os.path.basename(args.weights) if args.weights else " (seed 2)"))


def write_table(path, act):
    """Every valid state of configs/minigrid-empty-6x6.yaml, as rrcf's CSV table."""
    from rrcf_policy import Space
    headings = ["right", "down", "left", "up"]
    factors = [{"name": n, "kind": "numeric", "size": 4, "stride": 0, "lo": 1} for n in ("x", "y")]
    factors.insert(2, {"name": "dir", "kind": "cyclic", "size": 4, "stride": 0, "labels": headings})
    factors += [{"name": n, "kind": "numeric", "size": 4, "stride": 0, "lo": 1} for n in ("goal_x", "goal_y")]
    actions = ["left", "right", "forward", "pickup", "drop", "toggle", "done"]
    space = Space({"states": 1024, "factors": factors, "actions": actions})
    states = [(x, y, d, gx, gy) for x in range(4) for y in range(4) for d in range(4) for gx in range(4)
              for gy in range(4) if (x, y) != (gx, gy)]
    chosen = act(states, space)
    with open(path, "w") as out:
        out.write("x,y,dir,goal_x,goal_y,action\n")
        for (x, y, d, gx, gy), a in zip(states, chosen):
            out.write(f"{x + 1},{y + 1},{headings[d]},{gx + 1},{gy + 1},{actions[a]}\n")


if __name__ == "__main__":
    main()
