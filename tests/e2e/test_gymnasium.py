#!/usr/bin/env python3
"""rrcf against the real environments (Gymnasium, MiniGrid), as a user has them:
installed from the package registry, pinned, into .venv/ by
`scripts/install-deps.sh --with-tests`. Each check runs under that environment's
python (it re-runs itself there); without .venv/ it is skipped, and in CI
(CI=true) it fails.
Usage: test_gymnasium.py RRCF_BINARY SOURCE_DIR [--only=NAME]"""
import csv
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, conditional, in_ci, main, skip  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-gym-")
SPEC, OPTIMAL = "configs/taxi-v3.yaml", "policies/taxi-v3/optimal.csv"
LOCATIONS, DESTINATIONS = ["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"]


def under_the_venv(name):
    """True when this process has gymnasium; else re-runs test `name` under .venv/'s python and checks it."""
    try:
        import gymnasium  # noqa: F401
        return True
    except ImportError:
        pass
    venv = os.path.join(SRC, ".venv", "bin", "python3")
    if not os.path.exists(venv):
        if in_ci():
            raise AssertionError(f"{venv} is absent, and CI must run this check (scripts/install-deps.sh --with-tests)")
        skip(f"{venv} is absent (scripts/install-deps.sh --with-tests makes it)")
    r = subprocess.run([venv, os.path.abspath(__file__), RRCF, SRC, f"--only={name}"], capture_output=True, text=True,
                       timeout=600)
    check(r.returncode == 0, f"under {venv}: {r.stdout}{r.stderr}")
    return False


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=300)


def taxi_reports():
    out = os.path.join(TMP, "taxi-all")
    if not os.path.isdir(out):
        r = rrcf("batch", "--spec", SPEC, "--policy", OPTIMAL, "--seeds", "all", "--out", out, "--quiet")
        check(r.returncode == 0, r.stderr)
    for name in sorted(os.listdir(os.path.join(out, "reports"))):
        yield json.load(open(os.path.join(out, "reports", name)))


@conditional
def taxi_state_index_actions_and_map_are_gymnasiums():
    if not under_the_venv("taxi_state_index_actions_and_map_are_gymnasiums"):
        return
    import gymnasium as gym
    env = gym.make("Taxi-v3").unwrapped
    seen = 0
    for rep in taxi_reports():  # every state, through the binary
        x, y, p, d = rep["seed"]["state"]
        encoded = env.encode(x, y, LOCATIONS.index(p), DESTINATIONS.index(d))
        check(rep["seed"]["index"] == encoded, f"{rep['seed']}: Gymnasium's encode gives {encoded}")
        check(list(env.decode(encoded)) == [x, y, LOCATIONS.index(p), DESTINATIONS.index(d)], rep["seed"])
        seen += 1
    check(seen == env.observation_space.n == 500, f"{seen} states, Gymnasium has {env.observation_space.n}")
    spec = rrcf("check", "--spec", SPEC).stdout
    actions = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]  # Gymnasium's Taxi docs, actions 0..5
    check(f"actions: {' '.join(actions)}" in spec and env.action_space.n == 6, spec)
    # The spec's landmarks sit where Gymnasium's locations are: label L at [column, row] is locs[L].
    import yaml  # Debian's python3-yaml, seen through the site packages
    landmarks = yaml.safe_load(open(os.path.join(SRC, SPEC)))["render"]["overlay"]["landmarks"]
    for mark in landmarks:
        column, row = mark["at"]
        check(env.locs[LOCATIONS.index(mark["label"])] == (row, column), f"landmark {mark}: locs {env.locs}")


@conditional
def the_shipped_optimal_taxi_table_is_optimal_under_gymnasiums_dynamics():
    if not under_the_venv("the_shipped_optimal_taxi_table_is_optimal_under_gymnasiums_dynamics"):
        return
    import gymnasium as gym
    import numpy as np
    env = gym.make("Taxi-v3").unwrapped
    for gamma in (0.9, 0.99):  # value iteration over the environment's own transition table P
        values = np.zeros(500)
        for _ in range(10000):
            q = np.array([[sum(p * (r + (0 if done else gamma * values[t])) for p, t, r, done in env.P[s][a])
                           for a in range(6)] for s in range(500)])
            if np.abs(q.max(1) - values).max() < 1e-12:
                break
            values = q.max(1)
        actions = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]
        rows = list(csv.DictReader(open(os.path.join(SRC, OPTIMAL))))
        check(len(rows) == 500, f"{len(rows)} rows")
        worse = []
        for row in rows:
            s = env.encode(int(row["x"]), int(row["y"]), LOCATIONS.index(row["P"]), DESTINATIONS.index(row["D"]))
            a = actions.index(row["action"])
            if q[s, a] < q[s].max() - 1e-9:
                worse.append((row, actions[int(q[s].argmax())]))
        check(not worse, f"gamma {gamma}: {len(worse)} states where the table is not optimal, e.g. {worse[:3]}")


if __name__ == "__main__":
    main(TMP)
