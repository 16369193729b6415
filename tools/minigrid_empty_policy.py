#!/usr/bin/env python3
"""Writes policies/minigrid-empty-6x6/shortest-path.csv: an optimal policy for
MiniGrid-Empty-6x6 (configs/minigrid-empty-6x6.yaml), for every goal position.

MiniGrid's dynamics on the 4x4 interior (x, y in 1..4, y growing downwards):
`left` and `right` turn the agent a quarter (heading right, down, left, up =
MiniGrid's agent_dir 0..3), `forward` moves one cell the way it faces unless a
wall is there. Breadth-first search backwards from the goal gives each pose's
number of steps to the goal; the policy takes an action that lowers it,
preferring forward, then left, then right. The agent on the goal is not a state
(the episode has ended): the spec's constraint rules it out and it has no row.

Usage: tools/minigrid_empty_policy.py [OUT.csv]   (stdlib only)
"""
import sys
from collections import deque

CELLS = range(1, 5)
HEADINGS = ["right", "down", "left", "up"]
STEP = [(1, 0), (0, 1), (-1, 0), (0, -1)]
ACTIONS = ["left", "right", "forward", "pickup", "drop", "toggle", "done"]
PREFERENCE = ["forward", "left", "right"]


def successor(pose, action):
    x, y, d = pose
    if action == "left":
        return (x, y, (d - 1) % 4)
    if action == "right":
        return (x, y, (d + 1) % 4)
    nx, ny = x + STEP[d][0], y + STEP[d][1]
    return (nx, ny, d) if nx in CELLS and ny in CELLS else pose


def steps_to(goal):
    poses = [(x, y, d) for x in CELLS for y in CELLS for d in range(4)]
    # Backward BFS over the reversed transition graph from every pose on the goal.
    preds = {p: [] for p in poses}
    for p in poses:
        for a in PREFERENCE:
            preds[successor(p, a)].append(p)
    dist = {p: 0 for p in poses if p[:2] == goal}
    queue = deque(dist)
    while queue:
        p = queue.popleft()
        for q in preds[p]:
            if q not in dist:
                dist[q] = dist[p] + 1
                queue.append(q)
    return dist


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "policies/minigrid-empty-6x6/shortest-path.csv"
    rows = ["x,y,dir,goal_x,goal_y,action"]
    for x in CELLS:
        for y in CELLS:
            for d in range(4):
                for gx in CELLS:
                    for gy in CELLS:
                        if (x, y) == (gx, gy):
                            continue
                        dist = steps_to((gx, gy))
                        here = dist[(x, y, d)]
                        best = next(a for a in PREFERENCE if dist[successor((x, y, d), a)] == here - 1)
                        rows.append(f"{x},{y},{HEADINGS[d]},{gx},{gy},{best}")
    with open(out, "w") as f:
        f.write("\n".join(rows) + "\n")
    print(f"{out}: {len(rows) - 1} states")


if __name__ == "__main__":
    main()
