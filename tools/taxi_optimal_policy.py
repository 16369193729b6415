#!/usr/bin/env python3
"""Writes policies/taxi-v3/optimal.csv: an optimal Taxi-v3 policy by value iteration.

Implements Gymnasium's Taxi-v3 map and deterministic dynamics (rewards -1 per
step, -10 for an illegal PICKUP/DROPOFF, +20 and episode end for delivering the
passenger). Undiscounted value iteration in integers, so ties are exact; ties
between equally good actions break toward the lowest action index. States with
P = D (passenger already delivered) are covered by the same dynamics.

Usage: tools/taxi_optimal_policy.py [OUT.csv]   (stdlib only)
"""
import sys

MAP = [
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
]
LOCS = [(0, 0), (0, 4), (4, 0), (4, 3)]  # R, G, Y, B as (row, col)
PLABELS = ["R", "G", "Y", "B", "InTaxi"]
DLABELS = ["R", "G", "Y", "B"]
ACTIONS = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]


def index(x, y, p, d):
    return ((x * 5 + y) * 5 + p) * 4 + d


def step(x, y, p, d, a):
    """Returns (reward, next_state or None when the episode ends)."""
    reward = -1
    if a == 0:
        x = min(x + 1, 4)
    elif a == 1:
        x = max(x - 1, 0)
    elif a == 2 and MAP[1 + x][2 * y + 2] == ":":
        y = min(y + 1, 4)
    elif a == 3 and MAP[1 + x][2 * y] == ":":
        y = max(y - 1, 0)
    elif a == 4:
        if p < 4 and (x, y) == LOCS[p]:
            p = 4
        else:
            reward = -10
    elif a == 5:
        if (x, y) == LOCS[d] and p == 4:
            return 20, None
        if (x, y) in LOCS and p == 4:
            p = LOCS.index((x, y))
        else:
            reward = -10
    return reward, (x, y, p, d)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "policies/taxi-v3/optimal.csv"
    states = [(x, y, p, d) for x in range(5) for y in range(5) for p in range(5) for d in range(4)]
    value = {s: 0 for s in states}
    while True:
        changed = False
        for s in states:
            best = None
            for a in range(6):
                r, n = step(*s, a)
                q = r + (value[n] if n is not None else 0)
                best = q if best is None else max(best, q)
            if best != value[s]:
                value[s], changed = best, True
        if not changed:
            break
    with open(out, "w") as f:
        f.write("x,y,P,D,action\n")
        for s in states:
            qs = []
            for a in range(6):
                r, n = step(*s, a)
                qs.append(r + (value[n] if n is not None else 0))
            best = qs.index(max(qs))  # first maximum: lowest action index
            x, y, p, d = s
            f.write(f"{x},{y},{PLABELS[p]},{DLABELS[d]},{ACTIONS[best]}\n")


if __name__ == "__main__":
    main()
