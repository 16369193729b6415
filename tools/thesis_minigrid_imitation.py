#!/usr/bin/python3
"""AN IMITATION OF THE THESIS CODE, NOT RRCF'S METHOD.

Rebuilds, step by step, how the thesis' reference implementation (aelashkin/STACHE:
explainability/rr_bfs.py `bfs_rr`, explainability/minigrid/minigrid_neighbor_generation.py
`get_neighbors_empty`, envs/minigrid/state_utils.py `symbolic_to_array`, `state_to_key`,
envs/minigrid/wrappers.py) searched MiniGrid-Empty-Random-6x6-v0 for its Tables 8.4-8.6,
from the behaviour of that code as read (no line of it is copied here):

- a state is the symbolic dict the wrapper makes: the direction; the objects as
  [type, colour, state, x, y], sorted by type, largest first (the agent, type 10,
  red, its state the direction; then the goal, type 8, green, at (4, 4)); the 20
  outer wall cells; the goal's (type, colour);
- neighbours: the direction +-1 (mod 4), written to the direction only (the
  agent's own state number keeps the seed's direction); or the agent's x or y +-1
  inside 1..4, after which the objects are sorted by (type, x, y), smallest first,
  so the goal comes before the agent;
- the model is fed symbolic_to_array(state, 10 objects, 32 walls) and answers
  its argmax (SB3's deterministic predict);
- BFS from the seed: a dequeued state is opened; one taking the seed's action
  joins the region and its unvisited neighbours are queued. States are told apart
  by (direction, goal, objects in their order, walls): the same agent pose with
  the objects in another order is another state.

Options switch the two quirks off one at a time, to show which one moves which
number; with both off the search is over the observations the environment
really produces, and its region equals rrcf's (configs/minigrid-thesis.yaml).

Usage: /usr/bin/python3 tools/thesis_minigrid_imitation.py MODEL.zip [--json]
       [--sorted-as-wrapper] [--state-follows-direction]
Prints, for the thesis' seeds s36, s37, s38, the action, region size,
visited/opened, and the minimal counterfactuals (boundary states of least BFS
depth) in the thesis' (x, y) labels."""
import argparse
import io
import json
import os
import sys
from collections import deque

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sb3_to_onnx  # noqa: E402  (reads the model file; PyTorch alone)

AGENT, GOAL, RED, GREEN = 10, 8, 0, 1
ACTIONS = ["left", "right", "forward", "pickup", "drop", "toggle", "done"]
DIRECTIONS = ["right", "down", "left", "up"]
# The thesis' seeds (Tables 8.4-8.6), in its labels: (x, y, direction).
SEEDS = {"s36": (1, 2, 1), "s37": (3, 3, 1), "s38": (2, 1, 1)}
WIDTH = HEIGHT = 6
MAX_OBJECTS, MAX_WALLS = 10, 32


def outer_walls():
    """The wrapper's order: its 'top row', 'bottom row', then the two side columns."""
    return ([(x, 0) for x in range(WIDTH)] + [(x, HEIGHT - 1) for x in range(WIDTH)] +
            [(0, y) for y in range(1, HEIGHT - 1)] + [(WIDTH - 1, y) for y in range(1, HEIGHT - 1)])


def seed_state(x, y, direction):
    """The symbolic state the wrapper produces: objects by type, largest first."""
    return {"direction": direction, "objects": [[AGENT, RED, direction, x, y], [GOAL, GREEN, 0, 4, 4]],
            "outer_walls": outer_walls(), "goal": [GOAL, GREEN]}


# MiniGrid's OBJECT_TO_IDX and COLOR_TO_IDX codes the wrapper uses (the test checks them against minigrid's).
UNSEEN, EMPTY, WALL = 0, 1, 2
COLOURS = {"red": 0, "green": 1, "blue": 2, "purple": 3, "yellow": 4, "grey": 5}
TYPES = {"unseen": 0, "empty": 1, "wall": 2, "floor": 3, "door": 4, "key": 5, "ball": 6, "box": 7, "goal": 8,
         "lava": 9, "agent": 10}


def wrapper_state(image, direction, mission):
    """The symbolic state the thesis' wrapper makes of a FullyObsWrapper observation. It reads the
    image, which MiniGrid indexes [column][row], as [row][column]: an object in image[a][b] gets
    x = b and y = a, so the thesis' x is MiniGrid's row and its y MiniGrid's column."""
    n_a, n_b = len(image), len(image[0])
    objects = []
    for a in range(1, n_a - 1):
        for b in range(1, n_b - 1):
            t, c, st = (int(v) for v in image[a][b])
            if t not in (UNSEEN, EMPTY):
                objects.append([t, c, st, b, a])
    objects.sort(key=lambda o: (-o[0], o[4], o[3]))
    def wall(a, b):
        return int(image[a][b][0]) == WALL
    walls = ([(b, 0) for b in range(n_b) if wall(0, b)] + [(b, n_a - 1) for b in range(n_b) if wall(n_a - 1, b)] +
             [(0, a) for a in range(1, n_a - 1) if wall(a, 0)] + [(n_b - 1, a) for a in range(1, n_a - 1)
                                                                   if wall(a, n_b - 1)])
    tokens = mission.lower().split()  # "get to the green goal square": colour and type three and two from the end
    goal = [TYPES.get(tokens[-2].strip(",.!?"), TYPES["unseen"]), COLOURS.get(tokens[-3].strip(",.!?"), COLOURS["grey"])]
    return {"direction": int(direction), "objects": objects, "outer_walls": walls, "goal": goal}


def to_array(state):
    row = [0.0] * (1 + 5 * MAX_OBJECTS + 2 * MAX_WALLS + 2)
    row[0] = float(state["direction"])
    for i, obj in enumerate(state["objects"][:MAX_OBJECTS]):
        row[1 + 5 * i:6 + 5 * i] = [float(v) for v in obj]
    for i, wall in enumerate(state["outer_walls"][:MAX_WALLS]):
        row[1 + 5 * MAX_OBJECTS + 2 * i:3 + 5 * MAX_OBJECTS + 2 * i] = [float(v) for v in wall]
    row[-2:] = [float(v) for v in state["goal"]]
    return row


def key(state):
    return (state["direction"], tuple(state["goal"]), tuple(tuple(o) for o in state["objects"]),
            tuple(sorted(state["outer_walls"])))


def neighbours(state, sorted_as_wrapper, state_follows_direction):
    out = []
    agent = next(i for i, o in enumerate(state["objects"]) if o[0] == AGENT)
    for d in ((state["direction"] - 1) % 4, (state["direction"] + 1) % 4):
        n = {**state, "objects": [list(o) for o in state["objects"]], "direction": d}
        if state_follows_direction:
            n["objects"][agent][2] = d
        out.append(n)
    x, y = state["objects"][agent][3], state["objects"][agent][4]
    for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        nx, ny = x + dx, y + dy
        if 1 <= nx <= WIDTH - 2 and 1 <= ny <= HEIGHT - 2 and (nx, ny) not in state["outer_walls"]:
            n = {**state, "objects": [list(o) for o in state["objects"]]}
            n["objects"][agent][3:5] = [nx, ny]
            if sorted_as_wrapper:
                n["objects"].sort(key=lambda o: (-o[0], o[4], o[3]))
            else:
                n["objects"].sort(key=lambda o: (o[0], o[3], o[4]))
            out.append(n)
    return out


def search(act, seed, sorted_as_wrapper, state_follows_direction):
    a0 = act(seed)
    visited, queue = {key(seed)}, deque([(seed, 0)])
    region, boundary, opened = [], [], 0
    while queue:
        state, depth = queue.popleft()
        opened += 1
        a = act(state)
        if a != a0:
            boundary.append((depth, state, a))
            continue
        region.append(state)
        for n in neighbours(state, sorted_as_wrapper, state_follows_direction):
            if key(n) not in visited:
                visited.add(key(n))
                queue.append((n, depth + 1))
    least = min((d for d, _, _ in boundary), default=None)
    minimal = [(s, a) for d, s, a in boundary if d == least]
    return a0, region, len(visited), opened, least, minimal


def describe(state):
    agent = next(o for o in state["objects"] if o[0] == AGENT)
    order = "agent first" if state["objects"][0][0] == AGENT else "goal first"
    return {"x": agent[3], "y": agent[4], "direction": DIRECTIONS[state["direction"]],
            "agent_state": agent[2], "objects": order}


def load_network(path):
    """The model's action for a 117-number vector: the argmax of its logits, as SB3's deterministic predict."""
    import torch
    z, data = sb3_to_onnx.read_zip(path)
    weights = torch.load(io.BytesIO(sb3_to_onnx.read_entry(z, "policy.pth", path)), map_location="cpu",
                         weights_only=True)
    model, _, _ = sb3_to_onnx.build(weights, data, path)

    def predict(vector):
        with torch.no_grad():
            return int(model(torch.tensor([vector], dtype=torch.float32)).argmax(dim=1)[0])
    return predict


def load_model(path):
    predict = load_network(path)
    return lambda state: predict(to_array(state))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model")
    parser.add_argument("--json", action="store_true", help="one JSON object on standard output")
    parser.add_argument("--sorted-as-wrapper", action="store_true",
                        help="quirk off: after a move, sort the objects as the wrapper does (agent first)")
    parser.add_argument("--state-follows-direction", action="store_true",
                        help="quirk off: a direction change also changes the agent's state number")
    args = parser.parse_args()
    try:
        act = load_model(args.model)
    except sb3_to_onnx.Refused as e:
        sys.exit(f"thesis_minigrid_imitation: error: {e}")
    results = {}
    for name, (x, y, d) in SEEDS.items():
        a0, region, visited, opened, least, minimal = search(act, seed_state(x, y, d), args.sorted_as_wrapper,
                                                             args.state_follows_direction)
        results[name] = {"seed": describe(seed_state(x, y, d)), "action": ACTIONS[a0], "region": len(region),
                         "visited": visited, "opened": opened, "minimal_depth": least,
                         "minimal": [{**describe(s), "action": ACTIONS[a]} for s, a in minimal]}
    if args.json:
        print(json.dumps(results, indent=1))
        return
    print("An imitation of the thesis code's search (not rrcf's method); labels as the thesis prints them.")
    for name, r in results.items():
        s = r["seed"]
        print(f"{name} agent ({s['x']},{s['y']}) facing {s['direction']}: {r['action']}; region {r['region']}, "
              f"visited/opened {r['visited']}/{r['opened']}; minimal counterfactuals at depth {r['minimal_depth']}:")
        for m in r["minimal"]:
            print(f"    ({m['x']},{m['y']}) facing {m['direction']} (agent state {m['agent_state']}, "
                  f"{m['objects']}) => {m['action']}")


if __name__ == "__main__":
    main()
