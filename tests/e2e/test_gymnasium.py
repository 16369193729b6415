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
from harness import SKIPPED, check, conditional, flood, in_ci, main, skip  # noqa: E402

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
    if r.returncode == SKIPPED:  # the run under the venv skipped (no ../shared): so does this one, for its reason
        skip(r.stdout.strip().splitlines()[-1] if r.stdout.strip() else f"skipped under {venv}")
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
    umask = os.umask(0)
    os.umask(umask)
    mode = os.stat(os.path.join(tree, "configs", "taxi-v3.yaml")).st_mode & 0o777
    check(mode == 0o666 & ~umask, f"the spec is written {oct(mode)}, not as open() makes a file")
    files = golden.REPORTS + golden.PICTURES  # the reports, and the picture from the map gym_spec reads off the env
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
    region = flood(seed, neighbours, lambda t: t in valid and action[t] == action[seed])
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


@conditional
def the_example_cnns_view_is_minigrids_own():
    """examples/policies/minigrid_cnn.py builds MiniGrid's egocentric 7x7x3 view from the factored state; in
    every state of configs/minigrid-empty-6x6.yaml with the goal at (4, 4) it equals MiniGrid's gen_obs image."""
    if not under_the_venv("the_example_cnns_view_is_minigrids_own"):
        return
    import gymnasium as gym
    import minigrid  # noqa: F401 - registers the MiniGrid environments
    sys.path.insert(0, os.path.join(SRC, "examples", "policies"))
    import minigrid_cnn
    env = gym.make("MiniGrid-Empty-6x6-v0")
    env.reset(seed=0)
    inner, compared = env.unwrapped, 0
    for x in range(1, 5):
        for y in range(1, 5):
            for d, heading in enumerate(["right", "down", "left", "up"]):
                if (x, y) == (4, 4):
                    continue
                inner.agent_pos, inner.agent_dir = (x, y), d
                theirs = inner.gen_obs()["image"].tolist()  # [column][row][channel]
                mine = minigrid_cnn.image(x, y, heading, (4, 4)).permute(2, 1, 0).int().tolist()
                check(theirs == mine, f"({x},{y},{heading}): the example's view differs from MiniGrid's")
                compared += 1
    check(compared == 60, compared)


# The SB3 models tools/train_sb3_models.py trained on real environments: (file, spec, the side-car's encoding).
SB3_FIXTURES = [("dqn-frozenlake", "tests/fixtures/sb3/frozenlake-4x4.yaml", "one_hot_index"),
                ("ppo-taxi-multidiscrete", SPEC, "one_hot_factors"),
                ("a2c-taxi-box", SPEC, "factors")]


@conditional
def sb3_models_of_real_environments_convert_to_what_sb3_predicts():
    """DQN, PPO and A2C, trained by SB3 on FrozenLake and Taxi with Discrete, MultiDiscrete and Box observations:
    SB3's own predict (live, and as recorded at training) equals the converted network's action through rrcf in
    every valid state."""
    if not under_the_venv("sb3_models_of_real_environments_convert_to_what_sb3_predicts"):
        return
    import numpy as np
    from stable_baselines3 import A2C, DQN, PPO
    sys.path.insert(0, os.path.join(SRC, "tools"))
    from train_sb3_models import Decoded
    import gymnasium as gym
    live_observation = {"dqn-frozenlake": lambda s: s,
                        "ppo-taxi-multidiscrete": Decoded(gym.make("Taxi-v3"), box=False).encode,
                        "a2c-taxi-box": Decoded(gym.make("Taxi-v3"), box=True).encode}
    for name, spec, encoding in SB3_FIXTURES:
        model = os.path.join(SRC, "tests", "fixtures", "sb3", name + ".zip")
        recorded = json.load(open(os.path.join(SRC, "tests", "fixtures", "sb3", name + ".predict.json")))["actions"]
        sb3 = {"dqn": DQN, "ppo": PPO, "a2c": A2C}[name.split("-")[0]].load(model, device="cpu")
        live = [int(sb3.predict(live_observation[name](s), deterministic=True)[0]) for s in range(len(recorded))]
        check(live == recorded, f"{name}: SB3's predict now differs from the one recorded at training")
        onnx = os.path.join(TMP, name + ".onnx")
        r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "sb3_to_onnx.py"), model, onnx],
                           capture_output=True, text=True, timeout=300)
        check(r.returncode == 0 and f"encoding: {encoding}" in open(onnx + ".yaml").read(), (name, r.stderr))
        out = os.path.join(TMP, name + "-atlas")
        r = rrcf("atlas", "--spec", spec, "--policy", onnx, "--out", out, "--quiet", "--overwrite")
        check(r.returncode == 0, r.stderr)
        actions = np.load(os.path.join(out, "action.npy")).tolist()
        valid = [s for s, a in enumerate(actions) if a >= 0]
        check(len(valid) >= 11 and all(actions[s] == recorded[s] for s in valid),
              f"{name}: the converted network differs from SB3 in "
              f"{sum(actions[s] != recorded[s] for s in valid)} of {len(valid)} states")
        check(len({recorded[s] for s in valid}) > 1, f"{name}: one action everywhere proves little")


# The thesis' Tables 8.4-8.6, in its labels: region size, visited and opened, and the minimal
# counterfactuals as ((x, y, direction), action).
THESIS_MINIGRID = {
    "s36": (16, 43, 43, {((2, 2, "down"), "right"), ((1, 1, "down"), "right")}),
    "s37": (15, 39, 39, {((3, 3, "left"), "left"), ((3, 2, "down"), "right")}),
    "s38": (2, 10, 10, {((2, 1, "left"), "left"), ((1, 1, "down"), "right"), ((3, 1, "down"), "right"),
                        ((2, 2, "down"), "right")}),
}
THESIS_SPEC = "configs/minigrid-thesis.yaml"


def thesis_model():
    from harness import shared_dir
    model = os.path.join(shared_dir(SRC), "reference", "minigrid-empty-random-6x6", "ppo", "model.zip")
    return model


def imitation(*flags):
    r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "thesis_minigrid_imitation.py"), thesis_model(),
                        "--json", *flags], capture_output=True, text=True, timeout=300)
    check(r.returncode == 0, r.stderr)
    return json.loads(r.stdout)


@conditional
def the_imitation_of_the_thesis_code_reproduces_tables_8_4_to_8_6():
    """tools/thesis_minigrid_imitation.py (the thesis code's search, rebuilt) gives the thesis' numbers exactly;
    with its two quirks switched off it gives rrcf's answer on the spec without the goal constraint."""
    results = imitation()
    for name, (region, visited, opened, minimal) in THESIS_MINIGRID.items():
        r = results[name]
        check(r["action"] == "forward", (name, r["action"]))
        check((r["region"], r["visited"], r["opened"]) == (region, visited, opened), (name, r))
        got = {((m["x"], m["y"], m["direction"]), m["action"]) for m in r["minimal"]}
        check(got == minimal, f"{name}: minimal {sorted(got)}, the thesis {sorted(minimal)}")
    onnx = convert_thesis_model()
    spec = os.path.join(TMP, "thesis-unconstrained.yaml")
    text = open(os.path.join(SRC, THESIS_SPEC)).read()
    open(spec, "w").write(text.replace("forbid:\n  - {x: 4, y: 4}\n", ""))
    check(text != open(spec).read(), "the spec's forbid entry was not found")
    both_off = imitation("--sorted-as-wrapper", "--state-follows-direction")
    for name, (x, y, d) in (("s36", (1, 2, "down")), ("s37", (3, 3, "down")), ("s38", (2, 1, "down"))):
        r = rrcf("explain", "--spec", spec, "--policy", onnx, "--state", f"{x},{y},{d}", "--format", "json")
        check(r.returncode == 0, r.stderr)
        rep = json.loads(r.stdout)
        stats = rep["stats"]
        check((rep["region"]["size"], stats["visited"], stats["opened"]) ==
              (both_off[name]["region"], both_off[name]["visited"], both_off[name]["opened"]),
              (name, rep["region"]["size"], stats, both_off[name]))


def convert_thesis_model():
    onnx = os.path.join(TMP, "thesis-ppo.onnx")
    if not os.path.exists(onnx):
        r = subprocess.run([sys.executable, os.path.join(SRC, "tools", "sb3_to_onnx.py"), thesis_model(), onnx,
                            "--spec", os.path.join(SRC, THESIS_SPEC)], capture_output=True, text=True, timeout=300)
        check(r.returncode == 0, r.stderr)
    return onnx


@conditional
def the_thesis_minigrid_model_is_fed_the_observation_minigrid_and_the_thesis_wrapper_make():
    """For every state of configs/minigrid-thesis.yaml: the vector rrcf feeds the converted network equals what
    MiniGrid's FullyObsWrapper and the thesis' wrapper (rebuilt in tools/thesis_minigrid_imitation.py) make with
    the agent placed there; the network's actions through rrcf equal the model's; s36-s38 explained through the
    binary equal the definitions over those actions."""
    if not under_the_venv("the_thesis_minigrid_model_is_fed_the_observation_minigrid_and_the_thesis_wrapper_make"):
        return
    import gymnasium as gym
    import minigrid  # noqa: F401 - registers the MiniGrid environments
    from minigrid.core.constants import COLOR_TO_IDX, OBJECT_TO_IDX
    from minigrid.wrappers import FullyObsWrapper
    sys.path.insert(0, os.path.join(SRC, "tools"))
    import thesis_minigrid_imitation as thesis
    check({k: OBJECT_TO_IDX[k] for k in thesis.TYPES} == thesis.TYPES and
          {k: COLOR_TO_IDX[k] for k in thesis.COLOURS} == thesis.COLOURS, "the imitation's codes are MiniGrid's")
    onnx = convert_thesis_model()
    r = rrcf("check", "--spec", THESIS_SPEC, "--policy", onnx, "--observation", "all")
    check(r.returncode == 0, r.stderr)
    fed = {}
    for line in r.stdout.splitlines():
        row = json.loads(line)
        values = dict(part.split("=") for part in row["state"].strip("()").split(","))
        fed[(int(values["x"]), int(values["y"]), values["dir"])] = row["observation"]
    check(len(fed) == 60, f"{len(fed)} states, not 60 (4 x 4 x 4, the agent off the goal)")
    env = FullyObsWrapper(gym.make("MiniGrid-Empty-Random-6x6-v0"))
    env.reset(seed=0)
    inner = env.unwrapped
    predict = thesis.load_network(thesis_model())
    actions = {}
    for (x, y, d), vector in fed.items():
        inner.agent_pos, inner.agent_dir = (y, x), thesis.DIRECTIONS.index(d)  # the thesis' x is MiniGrid's row
        obs = env.observation(inner.gen_obs())
        made = thesis.to_array(thesis.wrapper_state(obs["image"], obs["direction"], obs["mission"]))
        check(made == vector, f"({x},{y},{d}): rrcf feeds {vector[:12]}..., the wrappers make {made[:12]}...")
        actions[(x, y, d)] = thesis.ACTIONS[predict(made)]
    atlas = os.path.join(TMP, "thesis-atlas")
    r = rrcf("atlas", "--spec", THESIS_SPEC, "--policy", onnx, "--out", atlas, "--quiet", "--overwrite")
    check(r.returncode == 0, r.stderr)
    import numpy as np
    table = np.load(os.path.join(atlas, "action.npy")).reshape(4, 4, 4)
    for (x, y, d), a in actions.items():
        check(thesis.ACTIONS[table[x - 1][y - 1][thesis.DIRECTIONS.index(d)]] == a, f"({x},{y},{d}): rrcf's action")
    for name, seed in (("s36", (1, 2, "down")), ("s37", (3, 3, "down")), ("s38", (2, 1, "down"))):
        r = rrcf("explain", "--spec", THESIS_SPEC, "--policy", onnx, "--state", ",".join(map(str, seed)),
                 "--format", "json")
        check(r.returncode == 0, r.stderr)
        rep = json.loads(r.stdout)
        check(rep["seed"]["action_label"] == "forward", (name, rep["seed"]))
        region, rho = definitional_cyclic(actions, seed, thesis.DIRECTIONS)
        check({tuple(s) for s in rep["region"]["states"]} == region, f"{name}: rrcf's region differs")
        minimal = {tuple(c["state"]) for c in rep["counterfactuals"]["minimal"]}
        check(minimal == {t for t, a in actions.items() if a != "forward" and
                          definitional_distance(t, seed, thesis.DIRECTIONS) == rho}, f"{name}: minimal differ")
        check(rep["counterfactuals"]["rho"] == rho, f"{name}: rho {rep['counterfactuals']['rho']}, not {rho}")


@conditional
def the_thesis_model_run_by_sb3_itself_answers_as_its_converted_network():
    """The process-policy route (examples/policies/sb3_minigrid_thesis.py: the real environment, the thesis'
    wrapper and SB3's own model.predict) and the network route (sb3_to_onnx.py --spec, the spec's template)
    give the same atlas: every state's action, region and rho."""
    if not under_the_venv("the_thesis_model_run_by_sb3_itself_answers_as_its_converted_network"):
        return
    import numpy as np
    program = f"exec:{sys.executable} examples/policies/sb3_minigrid_thesis.py {thesis_model()}"
    arrays = []
    for name, policy in (("onnx", convert_thesis_model()), ("sb3", program)):
        out = os.path.join(TMP, f"thesis-atlas-{name}")
        r = rrcf("atlas", "--spec", THESIS_SPEC, "--policy", policy, "--out", out, "--quiet", "--overwrite")
        check(r.returncode == 0, r.stderr)
        arrays.append({a: np.load(os.path.join(out, f"{a}.npy")).tolist() for a in ("action", "region", "rho")})
    check(arrays[0] == arrays[1], "SB3's own predict and the converted network disagree somewhere")
    r = rrcf("explain", "--spec", THESIS_SPEC, "--policy", program, "--state", "2,1,down", "--format", "json")
    check(r.returncode == 0 and json.loads(r.stdout)["region"]["size"] == 23, r.stderr)


def definitional_cyclic(action, seed, directions):
    """Region by flood fill over unit moves of x and y and the cyclic direction (states (x, y, name), those in
    `action` valid); the hybrid rho (Manhattan in x and y, the shorter way round in the direction)."""
    def neighbours(p):
        for j in (0, 1):
            for d in (-1, 1):
                yield p[:j] + (p[j] + d,) + p[j + 1:]
        for d in (-1, 1):
            yield p[:2] + (directions[(directions.index(p[2]) + d) % 4],)
    region = flood(seed, neighbours, lambda t: t in action and action[t] == action[seed])
    rho = min(definitional_distance(t, seed, directions) for t in action if action[t] != action[seed])
    return region, rho


def definitional_distance(a, b, directions):
    turn = (directions.index(a[2]) - directions.index(b[2])) % 4
    return abs(a[0] - b[0]) + abs(a[1] - b[1]) + min(turn, 4 - turn)


if __name__ == "__main__":
    main(TMP)
