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

RRCF, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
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


def gym_spec(env_id, out, kwargs=None):
    args = [sys.executable, os.path.join(SRC, "tools", "gym_spec.py"), env_id, "-o", out]
    r = subprocess.run(args + (["--kwargs", json.dumps(kwargs)] if kwargs else []), capture_output=True, text=True)
    check(r.returncode == 0, f"gym_spec.py {env_id}: {r.stderr}")
    return out


@conditional
def a_spec_from_gymnasiums_taxi_gives_the_shipped_reports_byte_for_byte():
    if not under_the_venv("a_spec_from_gymnasiums_taxi_gives_the_shipped_reports_byte_for_byte"):
        return
    sys.path.insert(0, os.path.join(SRC, "tests", "e2e"))
    import golden
    tree = os.path.join(TMP, "generated-taxi")
    os.makedirs(os.path.join(tree, "configs"))
    os.symlink(os.path.join(SRC, "policies"), os.path.join(tree, "policies"))
    gym_spec("Taxi-v3", os.path.join(tree, "configs", "taxi-v3.yaml"))
    files = [f for f in golden.REPORTS]  # the JSON, CSV and text reports (the picture needs the map, not in Gymnasium)
    for name, content in golden.produce(RRCF, tree, files):
        expected = open(os.path.join(SRC, golden.DIR, name)).read()
        check(content == expected, f"{name}: the report from the generated spec differs from the shipped one")
    r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "gym_spec.py"), "CartPole-v1"], capture_output=True,
                       text=True)
    check(r.returncode == 2 and "is not a discrete state" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr)
    r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "gym_spec.py"), "NoSuchEnv-v0"], capture_output=True,
                       text=True)
    check(r.returncode == 2 and "cannot be made" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr)


def value_iteration(env, gamma=0.99):
    """Optimal actions over the environment's own P (ties to the lowest action), and where Q ties exactly."""
    import numpy as np
    n, m = env.observation_space.n, env.action_space.n
    values = np.zeros(n)
    for _ in range(100000):
        q = np.array([[sum(p * (r + (0 if done else gamma * values[t])) for p, t, r, done in env.P[s][a])
                       for a in range(m)] for s in range(n)])
        if np.abs(q.max(1) - values).max() < 1e-13:
            break
        values = q.max(1)
    return q.argmax(1), q


def definitional(spec_factors, valid, action, seed):
    """Region by flood fill over unit perturbations between valid states of one action, and the metric rho."""
    sizes = [hi - lo + 1 for _, (lo, hi) in spec_factors]

    def neighbours(pos):
        for j, n in enumerate(sizes):
            for d in (-1, 1):
                if 0 <= pos[j] + d < n:
                    yield pos[:j] + (pos[j] + d,) + pos[j + 1:]
    region, frontier = {seed}, [seed]
    while frontier:
        for t in neighbours(frontier.pop()):
            if t in valid and t not in region and action[t] == action[seed]:
                region.add(t)
                frontier.append(t)
    others = [t for t in valid if action[t] != action[seed]]
    rho = min((sum(abs(a - b) for a, b in zip(t, seed)) for t in others), default=None)
    return region, rho


def grid_world(env_id, kwargs, name):
    """Spec from gym_spec.py, the value-iteration table, and every valid state explained through the binary
    with --cf-search ball, each checked against the definitions."""
    import gymnasium as gym
    env = gym.make(env_id, **kwargs).unwrapped
    spec = gym_spec(env_id, os.path.join(TMP, f"{name}.yaml"), kwargs)
    best, q = value_iteration(env)
    rows, cols = env.desc.shape if hasattr(env, "desc") else env.shape
    names = ["LEFT", "DOWN", "RIGHT", "UP"] if env_id.startswith("FrozenLake") else ["UP", "RIGHT", "DOWN", "LEFT"]
    import yaml
    forbidden = {(f["row"], f["col"]) for f in yaml.safe_load(open(spec)).get("forbid", [])}
    table = os.path.join(TMP, f"{name}.csv")
    with open(table, "w") as f:
        f.write("row,col,action\n" + "".join(f"{s // cols},{s % cols},{names[best[s]]}\n" for s in range(rows * cols)
                                             if (s // cols, s % cols) not in forbidden))
    out = os.path.join(TMP, f"{name}-all")
    r = rrcf("batch", "--spec", spec, "--policy", table, "--seeds", "all", "--out", out, "--cf-search", "ball",
             "--quiet")
    check(r.returncode == 0, r.stderr)
    valid = {(s // cols, s % cols) for s in range(rows * cols)} - forbidden
    action = {(s // cols, s % cols): int(best[s]) for s in range(rows * cols)}
    checked = 0
    for report in os.listdir(os.path.join(out, "reports")):
        rep = json.load(open(os.path.join(out, "reports", report)))
        seed = tuple(rep["seed"]["state"])
        region, rho = definitional([("row", (0, rows - 1)), ("col", (0, cols - 1))], valid, action, seed)
        check({tuple(s) for s in rep["region"]["states"]} == region, f"{name} {seed}: region differs")
        check(rep["counterfactuals"]["rho"] == rho, f"{name} {seed}: rho {rep['counterfactuals']['rho']}, not {rho}")
        checked += 1
    check(checked == len(valid), f"{name}: {checked} reports for {len(valid)} valid states")
    ties = sum(1 for s in range(rows * cols) if (s // cols, s % cols) in valid and
               sorted(q[s])[-1] - sorted(q[s])[-2] < 1e-12)
    return forbidden, ties


@conditional
def frozenlake_and_cliffwalking_from_gymnasium_explained_as_the_definitions_say():
    if not under_the_venv("frozenlake_and_cliffwalking_from_gymnasium_explained_as_the_definitions_say"):
        return
    holes, ties = grid_world("FrozenLake-v1", {"map_name": "8x8"}, "frozenlake-8x8")
    check(len(holes) == 11, f"FrozenLake 8x8: {len(holes)} terminal states forbidden (10 holes and the goal)")
    check(ties > 0, "FrozenLake 8x8's value iteration has exact ties (the decision margin is 0 there)")
    forbidden, _ = grid_world("CliffWalking-v0", {}, "cliffwalking")
    check(not forbidden, f"CliffWalking has no absorbing states, yet {forbidden} were forbidden")


@conditional
def minigrid_full_observations_are_indexed_x_then_y():
    """What a wrapper reading MiniGrid's FullyObsWrapper image must know (the
    thesis' symbolic wrapper reads it as [y, x]; docs/thesis.md, in progress):
    the image is indexed [x][y], and the agent cell holds (agent, red, direction)."""
    if not under_the_venv("minigrid_full_observations_are_indexed_x_then_y"):
        return
    import gymnasium as gym
    import minigrid  # noqa: F401 - registers the MiniGrid environments
    from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
    from minigrid.wrappers import FullyObsWrapper
    env = FullyObsWrapper(gym.make("MiniGrid-Empty-Random-6x6-v0"))
    off_diagonal = 0
    for seed in range(40):
        obs, _ = env.reset(seed=seed)
        x, y = env.unwrapped.agent_pos
        image = obs["image"]
        check(image.shape == (6, 6, 3), image.shape)
        agent = [OBJECT_TO_IDX["agent"], COLOR_TO_IDX["red"], env.unwrapped.agent_dir]
        check(list(image[x][y]) == agent, f"seed {seed}: image[x][y] at the agent is {list(image[x][y])}")
        check(list(image[4][4][:2]) == [OBJECT_TO_IDX["goal"], COLOR_TO_IDX["green"]], "the goal at (4, 4)")
        if x != y:
            off_diagonal += 1
            check(list(image[y][x]) != agent, f"seed {seed}: the image is symmetric at the agent")
    check(off_diagonal > 0, "no seed put the agent off the diagonal: the test proves nothing")


if __name__ == "__main__":
    main(TMP)
