"""rrcf from Python: exact robustness regions and minimal counterfactuals of a
policy's decisions, computed by the same C++ core as the `rrcf` command.

    import rrcf
    spec = rrcf.Spec.load("configs/taxi-v3.yaml")
    report = rrcf.explain(spec, "policies/taxi-v3/optimal.csv", {"x": 0, "y": 1, "P": "Y", "D": "G"})
    report["counterfactuals"]["rho"]

A report is the dict `rrcf explain --format json` writes (docs/reports.md). A
policy is a file path (every format the CLI takes) or a callable
f(positions) -> actions, positions an (n, factors) int64 NumPy array. Every
error the CLI reports is an rrcf.Error (a ValueError) with the same message.
See docs/python.md."""
import csv
import json
import os
import tempfile

from ._rrcf import Error, atlas_dir, compare_json, explain_json, spec_info, verify_json
from ._rrcf import version as __version__

__all__ = ["Error", "Spec", "explain", "batch", "atlas", "verify", "compare", "torch_policy", "sb3_policy",
           "__version__"]
ATLAS_ARRAYS = ("action", "region", "rho", "nearest")


class Spec:
    """A state-space spec: from its YAML file (Spec.load) or from a dict of the YAML's structure (Spec.from_dict)."""

    def __init__(self, path, yaml=""):
        self.path, self._yaml = path, yaml
        self.name, self.factors, self.actions, self.states, self.sizes = spec_info(path, yaml)

    @classmethod
    def load(cls, path):
        return cls(os.fspath(path))

    @classmethod
    def from_dict(cls, spec, source="<dict>"):
        return cls(source, json.dumps(spec))  # JSON is YAML's flow style: the spec reader reads it as written

    @classmethod
    def from_env(cls, env):
        """The spec of a made Gymnasium environment with a discrete state, as tools/gym_spec.py writes it (its
        factors decode the environment's own state index; terminal states forbidden). Needs gymnasium."""
        from . import gym_spec
        try:
            text = gym_spec.spec_text(env)
        except gym_spec.Refused as e:
            raise Error(f"env: {e}") from None
        return cls(f"<{env.spec.id if getattr(env, 'spec', None) else type(env.unwrapped).__name__}>", text)

    def __repr__(self):
        return f"rrcf.Spec({self.path!r}: {len(self.factors)} factors, {self.states} states, {len(self.actions)} actions)"


def _spec(spec):
    return spec if isinstance(spec, Spec) else Spec.load(spec)


def _policy(policy):
    if isinstance(policy, (str, os.PathLike)):
        return os.fspath(policy)
    if callable(policy):
        return policy
    raise TypeError(f"a policy is a file path or a callable, not {type(policy).__name__}")


def _state(spec, state):
    """A dict of factor values becomes the CLI's text (values in factor order); indices and positions pass as they are."""
    if isinstance(state, dict):
        unknown = sorted(set(state) - set(spec.factors))
        if unknown or len(state) != len(spec.factors):
            raise Error(f"state: {state!r} does not give each factor of {spec.factors} one value")
        return ",".join(str(state[f]) for f in spec.factors)
    if isinstance(state, (list, tuple)) or hasattr(state, "tolist"):
        return [int(p) for p in (state.tolist() if hasattr(state, "tolist") else state)]
    return state  # an index (int) or the CLI's text


def _options(options):
    """The CLI's flags in snake case, as (name, text) pairs; a list gives the flag once per item (target)."""
    pairs = []
    for name, value in options.items():
        for v in (value if isinstance(value, (list, tuple)) else [value]):
            if v is not None:
                pairs.append((name, str(v)))
    return pairs


def batch(spec, policy, states, **options):
    """One report (a dict) per state, one policy and one answer cache for all of them."""
    spec = _spec(spec)
    texts = explain_json(spec.path, spec._yaml, _policy(policy), [_state(spec, s) for s in states], _options(options))
    return [json.loads(t) for t in texts]


def explain(spec, policy, state, **options):
    """The report of one decision: state as a dict of factor values, a tuple of positions, an index or the CLI's text."""
    return batch(spec, policy, [state], **options)[0]


def verify(report, spec, policy, **options):
    """Every claim of a report (a dict, or JSON text) checked against the policy: a dict with holds, false_claim,
    checked and unchecked, as `rrcf verify` prints them."""
    spec = _spec(spec)
    text = report if isinstance(report, str) else json.dumps(report)
    holds, false_claim, checked, unchecked = verify_json(text, spec.path, spec._yaml, _policy(policy),
                                                         _options(options))
    return {"holds": holds, "false_claim": false_claim or None, "checked": checked, "unchecked": unchecked}


def atlas(spec, policy, out=None, margins=False, **options):
    """Every valid state at once, as `rrcf atlas --out` writes it: a dict of NumPy arrays over the state index
    (action, region, rho, nearest: the .npy files; with margins=True also `margin`, a network's decision margin
    per state, NaN where none), `regions` (regions.csv's columns as arrays) and `summary` (atlas.json). The files are written by the CLI's own writer, into `out` (a directory that must not exist)
    when given, else into a temporary directory removed before returning."""
    import numpy
    spec = _spec(spec)
    with tempfile.TemporaryDirectory(prefix="rrcf-atlas-") as scratch:
        where = os.fspath(out) if out is not None else os.path.join(scratch, "atlas")
        atlas_dir(spec.path, spec._yaml, _policy(policy), where, bool(margins), _options(options))
        result = {name: numpy.load(os.path.join(where, name + ".npy")) for name in ATLAS_ARRAYS}
        if margins:
            result["margin"] = numpy.load(os.path.join(where, "margin.npy"))
        with open(os.path.join(where, "atlas.json")) as f:
            result["summary"] = json.load(f)
        with open(os.path.join(where, "regions.csv"), newline="") as f:
            rows = list(csv.reader(f))
    columns = {name: [row[i] for row in rows[1:]] for i, name in enumerate(rows[0])}
    result["regions"] = {name: (numpy.array(values, dtype=object) if name in ("action_label", "representative")
                                else numpy.array([int(v) if v else -1 for v in values], dtype=numpy.int64))
                         for name, values in columns.items()}
    return result


def compare(spec, policies, states=(), all=False, **options):
    """Policies side by side, as `rrcf compare --format json`: `policies` a list (named by their file names) or a
    dict name -> policy; per state of `states` each policy's action, region size, rho and minimal
    counterfactuals, and with all=True where they agree over every valid state."""
    spec = _spec(spec)
    if isinstance(policies, dict):
        named = [(str(name), _policy(p)) for name, p in policies.items()]
    else:
        named = [(os.path.basename(os.fspath(p)) if isinstance(p, (str, os.PathLike)) else f"policy {i}", _policy(p))
                 for i, p in enumerate(policies)]
    text = compare_json(spec.path, spec._yaml, named, [_state(spec, s) for s in states], bool(all),
                        _options(options))
    return json.loads(text)


def torch_policy(module, encode=None):
    """A callable policy over a torch.nn.Module: encode(positions) (default: the positions as float32) is its
    input, the argmax of its output's last dimension the action. Run without gradients."""
    import torch

    def act(positions):
        x = encode(positions) if encode is not None else positions.astype("float32")
        with torch.no_grad():
            out = module(torch.as_tensor(x))
        return out.argmax(dim=-1).cpu().numpy()
    return act


def sb3_policy(model, spec, encode=None):
    """A callable policy over a Stable-Baselines3 model: its own predict(obs, deterministic=True), obs =
    encode(positions); by default the state index (a Discrete observation space: the spec's index is the
    environment's, as Spec.from_env's is) or the positions (MultiDiscrete)."""
    import numpy
    spec = _spec(spec)
    space = model.observation_space
    if encode is None:
        kind = type(space).__name__
        if kind == "Discrete":
            sizes = numpy.array(spec.sizes, dtype=numpy.int64)
            strides = numpy.concatenate([numpy.cumprod(sizes[::-1])[::-1][1:], [1]])
            def encode(positions):  # noqa: E306 - the row-major index, the last factor fastest
                return positions @ strides + int(getattr(space, "start", 0))
        elif kind == "MultiDiscrete":
            def encode(positions):  # noqa: E306
                return positions
        else:
            raise Error(f"policy: an SB3 model observing a {kind} space needs encode= "
                        "(positions -> its observations)")

    def act(positions):
        actions, _ = model.predict(encode(positions), deterministic=True)
        return numpy.asarray(actions).reshape(-1)
    return act
