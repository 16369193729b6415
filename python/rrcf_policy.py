"""Serve a policy to rrcf over stdin/stdout (protocol rrcf.policy/1).

    from rrcf_policy import serve

    def act(states, space):          # states: a list of tuples of factor positions
        return [0 for s in states]   # one action per state: an index or a label

    serve(act)

and run  rrcf explain --spec S --policy 'exec:python3 my_policy.py' --state ...

`space` describes the spec rrcf sent in its handshake: space.factors (each with
name, kind, size, lo, labels, stride), space.actions, space.agent, and helpers
space.index(state) (the state index) and space.values(state) ({factor: label
or number}). With numpy=True, `states` is an (n, factors) uint32 numpy array.
Standard library only (numpy only when asked). Print logs to stderr, never to
stdout: stdout carries the protocol. docs/policies.md describes the protocol.
"""
import array
import json
import sys

PROTOCOL = "rrcf.policy/1"


class Factor:
    def __init__(self, d):
        self.name = d["name"]
        self.kind = d["kind"]
        self.size = d["size"]
        self.stride = d["stride"]
        self.lo = d.get("lo", 0)
        self.labels = d.get("labels")
        self.frozen = d.get("frozen", False)

    def value(self, position):
        """A numeric factor's value, a labelled factor's label, else the position."""
        if self.kind == "numeric":
            return self.lo + position
        return self.labels[position] if self.labels else position


class Space:
    def __init__(self, hello):
        self.name = hello.get("spec")
        self.states = hello["states"]
        self.factors = [Factor(f) for f in hello["factors"]]
        self.actions = hello["actions"]
        self.agent = hello.get("agent")  # None, or {"index": i, "name": ...}

    def index(self, state):
        return sum(p * f.stride for p, f in zip(state, self.factors))

    def values(self, state):
        return {f.name: f.value(p) for p, f in zip(state, self.factors)}


def _read_exactly(stream, n):
    data = bytearray()
    while len(data) < n:
        chunk = stream.read(n - len(data))
        if not chunk:
            return None
        data += chunk
    return bytes(data)


def serve(act, name=None, numpy=False):
    """Answers rrcf until it closes stdin. act(states, space) -> one action per state."""
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    line = stdin.readline()
    if not line:
        return
    hello = json.loads(line)
    if hello.get("protocol") != PROTOCOL:
        sys.exit(f"rrcf_policy: rrcf speaks {hello.get('protocol')}, this helper {PROTOCOL}")
    space = Space(hello)
    reply = {"protocol": PROTOCOL, "framing": "binary"}
    if name:
        reply["name"] = name
    stdout.write((json.dumps(reply) + "\n").encode())
    stdout.flush()
    k = len(space.factors)
    label_of = {a: i for i, a in enumerate(space.actions)}
    swap = sys.byteorder != "little"
    if numpy:
        import numpy as np
    while True:
        head = _read_exactly(stdin, 8)  # the request's id, then its number of states
        if head is None:
            return
        n = int.from_bytes(head[4:], "little")
        body = _read_exactly(stdin, 4 * n * k)
        if body is None:
            return
        if numpy:
            states = np.frombuffer(body, dtype="<u4").reshape(n, k)
        else:
            positions = array.array("I", body)
            if swap:
                positions.byteswap()
            it = iter(positions)
            states = list(zip(*[it] * k)) if k else [()] * n
        actions = act(states, space)
        out = array.array("i", (label_of[a] if isinstance(a, str) else int(a) for a in actions))
        if len(out) != n:
            sys.exit(f"rrcf_policy: act() gave {len(out)} actions for {n} states")
        if swap:
            out.byteswap()
        stdout.write(head[:4] + out.tobytes())  # the id back, then one action per state
        stdout.flush()
