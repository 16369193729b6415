"""An rrcf spec for a Gymnasium environment with a discrete state (Discrete,
MultiDiscrete or a Tuple of Discrete observation spaces): the one source of
tools/gym_spec.py and rrcf.Spec.from_env.

Factors come from the environment's own decoding where it has one: Taxi-v3
(env.unwrapped.decode: taxi row x, column y, passenger P, destination D, as
configs/taxi-v3.yaml), FrozenLake and CliffWalking (state = row * columns +
column: factors row and col over the map), Blackjack (its Tuple: player sum,
dealer card, usable ace). Any other Discrete(n) space is one factor `s`; a
MultiDiscrete or Tuple space one factor per element. The state index rrcf
computes is then the environment's own (checked for every state). Terminal
states, those where every action leads back to the state itself with the
episode over (FrozenLake's holes and goal), become `forbid` entries: no
decision is taken there. Action names are the environment's documented ones
where known, else a0, a1, ... Taxi, FrozenLake and CliffWalking get a render:
block drawn from the environment's own map (Taxi's walls and R, G, Y, B from
env.unwrapped.desc and locs; FrozenLake's S and G).
Needs gymnasium; imports nothing else of rrcf (tools/gym_spec.py loads it by path).
"""
import json

# Per environment: factors [(name, kind, values or (lo, hi))], how a state index
# decodes into their positions, and the action names (Gymnasium's docs, in order).
TAXI_LOCATIONS = ["R", "G", "Y", "B", "InTaxi"]


def taxi_walls(desc):
    """The map's '|' walls as vertical segments [x, y0, x, y1] along cell edges, rows merged, top down."""
    rows = [bytes(b"".join(r)).decode() for r in desc[1:-1]]
    runs = {}  # x edge -> [y0, y1] of the run still open
    segments = []
    for y, line in enumerate(rows + [""]):
        edges = {c // 2 for c in range(2, len(line) - 1, 2) if line[c] == "|"}
        for x in sorted(set(runs) - edges):
            segments.append([x, runs[x][0], x, runs.pop(x)[1]])
        for x in sorted(edges):
            runs.setdefault(x, [y, y])[1] = y + 1
    return sorted(segments, key=lambda w: (w[1], w[0]))


def taxi(env):
    factors = [("x", "numeric", (0, 4)), ("y", "numeric", (0, 4)), ("P", "categorical", TAXI_LOCATIONS),
               ("D", "categorical", TAXI_LOCATIONS[:4])]
    marks = [((col, row), label) for (row, col), label in zip(env.locs, TAXI_LOCATIONS)]
    render = {"grid": "{x: y, y: x, origin: top-left}", "facets": "{rows: P, cols: D}",
              "walls": taxi_walls(env.desc), "landmarks": marks}
    return ("taxi-v3", factors, lambda s: list(env.decode(s)), ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"],
            render)


def grid(actions):
    def make(env):
        rows, cols = (env.desc.shape if hasattr(env, "desc") else env.shape)
        factors = [("row", "numeric", (0, rows - 1)), ("col", "numeric", (0, cols - 1))]
        name = f"{type(env).__name__.removesuffix('Env').lower()}-{rows}x{cols}"
        if hasattr(env, "desc"):  # FrozenLake: its start and goal letters
            marks = [((c, r), env.desc[r][c].decode()) for r in range(rows) for c in range(cols)
                     if env.desc[r][c] in (b"S", b"G")]
        else:  # CliffWalking: start bottom-left, goal bottom-right
            marks = [((0, rows - 1), "S"), ((cols - 1, rows - 1), "G")]
        render = {"grid": "{x: col, y: row, origin: top-left}", "walls": [], "landmarks": marks}
        return name, factors, lambda s: [s // cols, s % cols], actions, render
    return make


def blackjack(env):
    factors = [("player", "numeric", (0, 31)), ("dealer", "numeric", (0, 10)), ("usable_ace", "numeric", (0, 1))]
    return "blackjack-v1", factors, None, ["STICK", "HIT"], None


KNOWN = {
    "Taxi": taxi,
    "FrozenLake": grid(["LEFT", "DOWN", "RIGHT", "UP"]),
    "CliffWalking": grid(["UP", "RIGHT", "DOWN", "LEFT"]),
    "Blackjack": blackjack,
}


class Refused(Exception):
    pass


def generic(env_id, space):
    from gymnasium import spaces
    if isinstance(space, spaces.Discrete):
        return [("s", "numeric", (int(space.start), int(space.start + space.n - 1)))], True
    if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1:
        return [(f"f{i}", "numeric", (0, int(n) - 1)) for i, n in enumerate(space.nvec)], False
    if isinstance(space, spaces.Tuple) and all(isinstance(s, spaces.Discrete) for s in space.spaces):
        return [(f"f{i}", "numeric", (int(s.start), int(s.start + s.n - 1))) for i, s in enumerate(space.spaces)], False
    raise Refused(f"{env_id}: a {type(space).__name__} observation space is not a discrete state "
                  "(Discrete, MultiDiscrete or a Tuple of Discrete); write its spec by hand")


def size_of(factors):
    n = 1
    for _, kind, values in factors:
        n *= len(values) if kind == "categorical" else values[1] - values[0] + 1
    return n


def positions_of(factors, index):
    """The positions rrcf gives state `index` (row-major, the last factor fastest)."""
    out = []
    for _, kind, values in reversed(factors):
        n = len(values) if kind == "categorical" else values[1] - values[0] + 1
        out.append(index % n)
        index //= n
    return out[::-1]


def terminal_states(env, n):
    """States where every action loops back with the episode over (absorbing)."""
    table = getattr(env, "P", None)
    if table is None:
        return []
    return [s for s in range(n) if all(all(t == s and done for _, t, _, done in table[s][a]) for a in table[s])]


def describe(env_id, kwargs):
    """The spec's parts for gym.make(env_id, **kwargs)."""
    import gymnasium as gym
    try:
        env = gym.make(env_id, **kwargs)
    except Exception as e:  # noqa: BLE001 - an unknown id or bad kwargs: one line
        raise Refused(f"{env_id}: cannot be made ({type(e).__name__}: {str(e).splitlines()[0][:200]})")
    return describe_env(env, env_id)


def describe_env(env, env_id):
    """The spec's parts (name, env_id, factors, actions, forbid, render) of a made environment."""
    import gymnasium as gym
    inner = env.unwrapped
    if not isinstance(env.action_space, gym.spaces.Discrete):
        raise Refused(f"{env_id}: a {type(env.action_space).__name__} action space; rrcf explains discrete actions")
    family = next((k for k in KNOWN if env_id.startswith(k)), None)
    if family:
        name, factors, decode, actions, render = KNOWN[family](inner)
    else:
        factors, single = generic(env_id, env.observation_space)
        name, decode, render = env_id.lower(), (lambda s: [s - factors[0][2][0]]) if single else None, None
        meanings = getattr(inner, "get_action_meanings", None)
        actions = list(meanings()) if meanings else [f"a{i}" for i in range(int(env.action_space.n))]
    if len(actions) != int(env.action_space.n):
        raise Refused(f"{env_id}: {env.action_space.n} actions, {len(actions)} names known")
    n = size_of(factors)
    if decode is not None:  # the environment's own index must be rrcf's, state by state
        space_n = int(env.observation_space.n) if hasattr(env.observation_space, "n") else n
        if space_n != n:
            raise Refused(f"{env_id}: {space_n} states, the factors give {n}")
        for s in range(n):
            if list(decode(s)) != positions_of(factors, s):
                raise Refused(f"{env_id}: state {s} decodes to {decode(s)}, not rrcf's {positions_of(factors, s)}")
    forbid = [positions_of(factors, s) for s in terminal_states(inner, n)] if decode is not None else []
    return name, env_id, factors, actions, forbid, render


def render_lines(render):
    """The spec's render: block: the grid, the facets, and the map's walls and landmarks."""
    lines = ["# drawn as the environment draws its map", "render:", f"  grid: {render['grid']}"]
    if "facets" in render:
        lines.append(f"  facets: {render['facets']}")
    lines.append("  overlay:")
    if render["walls"]:
        lines.append(f"    walls: {json.dumps(render['walls'])}")
    marks = ", ".join(f"{{at: [{c}, {r}], label: {label}}}" for (c, r), label in render["landmarks"])
    lines.append(f"    landmarks: [{marks}]")
    return lines


def yaml_text(name, env_id, kwargs, factors, actions, forbid, render):
    def scalar(v):
        return json.dumps(v) if isinstance(v, str) and not v.replace("_", "").isalnum() else str(v)
    lines = [f"# Written by tools/gym_spec.py from Gymnasium's {env_id}" + (f" {json.dumps(kwargs)}" if kwargs else "") +
             "; the state index is the environment's own.", f"name: {name}", "factors:"]
    for fname, kind, values in factors:
        domain = (f"values: [{', '.join(scalar(v) for v in values)}]" if kind == "categorical"
                  else f"range: [{values[0]}, {values[1]}]")
        lines.append(f"  - {{name: {fname}, kind: {kind}, {domain}}}")
    lines.append(f"actions: [{', '.join(scalar(a) for a in actions)}]")
    if forbid:
        lines.append("# terminal states (every action leads back with the episode over): no decision there")
        lines.append("forbid:")
        for pos in forbid:
            cells = []
            for (fname, kind, values), p in zip(factors, pos):
                cells.append(f"{fname}: {scalar(values[p]) if kind == 'categorical' else values[0] + p}")
            lines.append("  - {" + ", ".join(cells) + "}")
    if render:
        lines += render_lines(render)
    return "\n".join(lines) + "\n"


def spec_text(env):
    """The spec's YAML for a made environment (rrcf.Spec.from_env)."""
    env_id = env.spec.id if getattr(env, "spec", None) is not None else type(env.unwrapped).__name__
    kwargs = dict(env.spec.kwargs) if getattr(env, "spec", None) is not None else {}
    name, env_id, factors, actions, forbid, render = describe_env(env, env_id)
    return yaml_text(name, env_id, kwargs, factors, actions, forbid, render)
