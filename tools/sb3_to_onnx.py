#!/usr/bin/python3
"""Converts a Stable-Baselines3 model file (.zip) to ONNX plus the side-car
rrcf reads beside it, with PyTorch alone (no stable-baselines3 package).

    /usr/bin/python3 tools/sb3_to_onnx.py dqn.zip dqn.onnx
    rrcf explain --spec SPEC --policy dqn.onnx --state ...

Supported: DQN (q_net) and PPO/A2C (mlp_extractor.policy_net + action_net) MLP
policies with a Discrete action space, on Discrete, MultiDiscrete or flat Box
observations. The side-car's encoding follows the observation space, as SB3
preprocesses it: Discrete(n) -> one_hot_index; MultiDiscrete -> one_hot_factors;
a Box in [0, 1] -> one_hot_index (the one-hot state, as the thesis' Taxi-v3
models); any other flat Box -> factors, with scale 1 and offset 0 written out
(the raw values). --encoding overrides the choice; rrcf checks the width against
the spec when it loads the network. --spec SPEC instead leaves the spec's own
`observation:` block in force (the side-car then names only the tensors and
how an action is read): for observations no generic encoding describes, such as
the thesis' MiniGrid vector (configs/minigrid-thesis.yaml); the network's input
width and action count must match the spec's. Anything else (CNN policies, image or Dict
observations, shared actor-critic layers) is refused: such a model is run as a
process policy instead (docs/policies.md#process-policies).

Model files are untrusted. The weights are read with
torch.load(..., weights_only=True); of `data`, only plain JSON fields are read,
and the one pickled field consulted (the policy class's name) is disassembled
with pickletools, never unpickled. A zip with an entry twice, or an entry an SB3
file does not have, is refused (which copy would be converted is not clear).
Every failure (usage, refusal, a damaged or malformed file) exits 2 with one line
on stderr and writes nothing. OUT.onnx and OUT.onnx.yaml are written to
temporary files beside them and renamed into place together (the first put back
when the second cannot be); existing files are replaced, symbolic links refused.
"""
import argparse
import base64
import hashlib
import io
import json
import os
import pickletools
import re
import sys
import tempfile
import zipfile

MAX_DATA = 64 << 20      # the `data` JSON
MAX_WEIGHTS = 4 << 30    # policy.pth
ACTIVATIONS = {"ReLU", "Tanh", "ELU", "LeakyReLU", "Sigmoid", "SiLU", "GELU", "Softplus", "Identity"}
PROCESS_HINT = "run it as a process policy instead (docs/policies.md#process-policies)"
# What Stable-Baselines3 2.x writes into a model file; anything else is refused.
SB3_ENTRIES = {"data", "policy.pth", "pytorch_variables.pth", "policy.optimizer.pth", "_stable_baselines3_version",
               "system_info.txt"}


class Refused(Exception):
    pass


def pickled_globals(field):
    """The module.name pairs a pickled SB3 field refers to, without unpickling it."""
    if not isinstance(field, dict) or not isinstance(field.get(":serialized:"), str):
        return []
    try:
        raw = base64.b64decode(field[":serialized:"], validate=True)
        strings, found = [], []
        for op, arg, _ in pickletools.genops(raw):
            if op.name in ("SHORT_BINUNICODE", "BINUNICODE", "UNICODE", "BINUNICODE8"):
                strings.append(arg)
            elif op.name == "STACK_GLOBAL" and len(strings) >= 2:
                found.append(f"{strings[-2]}.{strings[-1]}")
            elif op.name in ("GLOBAL", "INST"):
                found.append(str(arg).replace(" ", "."))
        return found
    except Exception:  # noqa: BLE001 - a damaged field names nothing
        return []


def read_zip(path):
    if not os.path.isfile(path):
        raise Refused(f"{path}: no such file")
    try:
        z = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as e:
        raise Refused(f"{path}: not a Stable-Baselines3 model file ({e})")
    listed = z.namelist()
    names = set(listed)
    if len(names) != len(listed):
        twice = sorted({n for n in listed if listed.count(n) > 1})
        raise Refused(f"{path}: the entry '{twice[0]}' is in the zip twice; which one is the model is not clear")
    unexpected = sorted(names - SB3_ENTRIES)
    if unexpected:
        raise Refused(f"{path}: the entry '{unexpected[0]}' is not in Stable-Baselines3 model files "
                      f"(they hold {', '.join(sorted(SB3_ENTRIES))})")
    for needed in ("data", "policy.pth"):
        if needed not in names:
            raise Refused(f"{path}: no '{needed}' entry; an SB3 .zip holds data and policy.pth")
    for name, limit in (("data", MAX_DATA), ("policy.pth", MAX_WEIGHTS)):
        if z.getinfo(name).file_size > limit:
            raise Refused(f"{path}: '{name}' is {z.getinfo(name).file_size} bytes, more than {limit}")
    try:
        data = json.loads(read_entry(z, "data", path))
    except RecursionError:
        raise Refused(f"{path}: 'data' is nested too deeply to be an SB3 file")
    except ValueError as e:
        raise Refused(f"{path}: 'data' is not JSON ({str(e)[:200]})")
    if not isinstance(data, dict):
        raise Refused(f"{path}: 'data' is not a JSON object")
    return z, data


def read_entry(z, name, path):
    """The bytes of one entry; a damaged or encrypted entry is a refusal."""
    try:
        return z.read(name)
    except RuntimeError as e:  # zipfile: "File ... is encrypted, password required"
        raise Refused(f"{path}: '{name}' cannot be read ({str(e)[:200]})")
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as e:
        raise Refused(f"{path}: '{name}' is damaged ({str(e)[:200]})")
    except Exception as e:  # noqa: BLE001 - zlib.error and the like, from a damaged deflate stream
        raise Refused(f"{path}: '{name}' is damaged ({type(e).__name__}: {str(e)[:200]})")


def whole_number(value, what, path):
    """A non-negative integer read from `data`, or a refusal naming it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        if isinstance(value, str) and value.isdigit():
            return int(value)
        raise Refused(f"{path}: {what} is {json.dumps(value)[:60]}, not a whole number")
    return value


def space_kind(space):
    kind = space.get(":type:", "") if isinstance(space, dict) else ""
    m = re.search(r"spaces\.(\w+)\.(\w+)'", kind)
    return m.group(2) if m else kind


def observation_encoding(space, path):
    """(encoding, width or None) as SB3 preprocesses the observation space."""
    kind = space_kind(space)
    if kind == "Discrete":
        return "one_hot_index", whole_number(space.get("n"), "the observation space's n", path)
    if kind == "MultiDiscrete":
        return "one_hot_factors", None
    if kind == "Box":
        shape = space.get("_shape")
        if not isinstance(shape, list) or len(shape) != 1:
            raise Refused(f"{path}: a Box observation of shape {json.dumps(shape)[:60]}, not a flat vector "
                          f"(an image?); {PROCESS_HINT}")
        width = whole_number(shape[0], "the Box observation's width", path)
        if space.get("low_repr") == "0.0" and space.get("high_repr") == "1.0":
            return "one_hot_index", width
        return "factors", width
    raise Refused(f"{path}: a {kind or 'unknown'} observation space is not supported; {PROCESS_HINT}")


def activation(data, default, path):
    kwargs = data.get("policy_kwargs") or {}
    if not isinstance(kwargs, dict):
        raise Refused(f"{path}: policy_kwargs is not a JSON object")
    if "activation_fn" not in kwargs:  # SB3 lists every key, also when it pickles the whole dict
        return default
    names = pickled_globals(kwargs["activation_fn"])
    if not names and kwargs.get(":serialized:"):
        # The whole dict pickled (A2C's optimizer_class among its names): the activation's among them.
        names = [n for n in pickled_globals(kwargs) if n.startswith("torch.nn.modules.activation.")]
    if len(names) == 1 and names[0].startswith("torch.nn.modules.activation.") and \
            names[0].rsplit(".", 1)[1] in ACTIVATIONS:
        return names[0].rsplit(".", 1)[1]
    raise Refused(f"{path}: activation_fn refers to {', '.join(names) or 'nothing readable'}, which is not "
                  f"supported (one of torch.nn.{', torch.nn.'.join(sorted(ACTIVATIONS))})")


def linear_layers(weights, prefix, path):
    """[(weight, bias)] of prefix.<i>.weight in index order."""
    index = sorted({int(m.group(1)) for k in weights if (m := re.fullmatch(re.escape(prefix) + r"\.(\d+)\.weight", k))})
    layers = []
    for i in index:
        w, b = weights[f"{prefix}.{i}.weight"], weights.get(f"{prefix}.{i}.bias")
        check_linear(w, b, f"{prefix}.{i}", path)
        layers.append((w, b))
    return layers


def check_linear(w, b, name, path):
    if b is None or w.dim() != 2 or b.dim() != 1:
        raise Refused(f"{path}: {name} is not a linear layer with a bias")
    if b.shape[0] != w.shape[0]:
        raise Refused(f"{path}: {name}'s bias has {b.shape[0]} values for {w.shape[0]} outputs")
    if not w.is_floating_point() or not b.is_floating_point():
        raise Refused(f"{path}: {name} holds {w.dtype} weights, not floating-point ones")


def check_chain(layers, path):
    """Each linear layer takes what the one before it gives."""
    for (name_a, a), (name_b, b) in zip(layers, layers[1:]):
        if b.in_features != a.out_features:
            raise Refused(f"{path}: {name_b} takes {b.in_features} inputs but {name_a} gives {a.out_features}; "
                          "the layers do not chain")


def build(weights, data, path):
    """(torch module, algorithm, output name)."""
    import torch
    from torch import nn
    keys = list(weights)
    if any("cnn" in k for k in keys):
        raise Refused(f"{path}: a CNN policy ({[k for k in keys if 'cnn' in k][0]}); {PROCESS_HINT}")
    if any(k.startswith("mlp_extractor.shared_net") for k in keys):
        raise Refused(f"{path}: an actor-critic with shared layers (mlp_extractor.shared_net); {PROCESS_HINT}")
    extractors = [k for k in keys if "features_extractor" in k]
    if extractors:
        raise Refused(f"{path}: a features extractor with weights ({extractors[0]}); {PROCESS_HINT}")

    def act(name):
        return getattr(nn, name)()

    modules = []
    if any(k.startswith("q_net.q_net.") for k in keys):
        algo, output = "DQN", "q_values"
        layers = linear_layers(weights, "q_net.q_net", path)
        fn = activation(data, "ReLU", path)
        for i, (w, b) in enumerate(layers):
            modules.append(linear(w, b))
            if i + 1 < len(layers):
                modules.append(act(fn))
    elif "action_net.weight" in keys:
        algo, output = "PPO/A2C", "logits"
        fn = activation(data, "Tanh", path)
        for w, b in linear_layers(weights, "mlp_extractor.policy_net", path):
            modules += [linear(w, b), act(fn)]
        check_linear(weights["action_net.weight"], weights.get("action_net.bias"), "action_net", path)
        modules.append(linear(weights["action_net.weight"], weights["action_net.bias"]))
    else:
        raise Refused(f"{path}: neither a DQN q_net nor an actor-critic action_net in policy.pth")
    if not any(isinstance(m, nn.Linear) for m in modules):
        raise Refused(f"{path}: no linear layers in policy.pth")
    check_chain([(f"layer {i}", m) for i, m in enumerate(m for m in modules if isinstance(m, nn.Linear))], path)
    return nn.Sequential(*modules).eval().to(torch.float32), algo, output


def linear(w, b):
    import torch
    from torch import nn
    layer = nn.Linear(w.shape[1], w.shape[0])
    with torch.no_grad():
        layer.weight.copy_(w.to(torch.float32))
        layer.bias.copy_(b.to(torch.float32))
    return layer


def policy_class_name(data):
    names = pickled_globals(data.get("policy_class"))
    return names[0] if names else str((data.get("policy_class") or {}).get("__module__", "?"))


def load_spec_yaml(path):
    """The spec's YAML as plain data; a key given twice is refused, as rrcf refuses it."""
    import yaml

    class Loader(yaml.SafeLoader):
        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                if key in seen:
                    raise Refused(f"{path}:{key_node.start_mark.line + 1}: the key '{key}' is given twice")
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    if not os.path.isfile(path):
        raise Refused(f"{path}: no such file")
    try:
        with open(path, "rb") as f:
            data = yaml.load(f.read(1 << 24), Loader=Loader)
    except yaml.YAMLError as e:
        raise Refused(f"{path}: not a YAML spec ({str(e).splitlines()[0][:200]})")
    if not isinstance(data, dict):
        raise Refused(f"{path}: not an rrcf spec (a mapping with factors, actions and observation)")
    return data


def factor_size(f, path):
    if not isinstance(f, dict):
        raise Refused(f"{path}: a factor that is not a mapping")
    if isinstance(f.get("range"), list) and len(f["range"]) == 2 and all(isinstance(v, int) for v in f["range"]):
        return f["range"][1] - f["range"][0] + 1
    if isinstance(f.get("values"), list):
        return len(f["values"])
    if isinstance(f.get("size"), int):
        return f["size"]
    raise Refused(f"{path}: factor {f.get('name')!r} has no range, values or size")


def spec_observation(path):
    """(encoding, width, actions) of the spec's observation block, as rrcf encodes it."""
    spec = load_spec_yaml(path)
    obs = spec.get("observation")
    if not isinstance(obs, dict) or not isinstance(obs.get("encoding"), str):
        raise Refused(f"{path}: has no observation block with an encoding; drop --spec to take the encoding "
                      "from the model's observation space")
    factors, actions = spec.get("factors"), spec.get("actions")
    if not isinstance(factors, list) or not isinstance(actions, list):
        raise Refused(f"{path}: not an rrcf spec (no factors or actions list)")
    sizes = [factor_size(f, path) for f in factors]
    encoding = obs["encoding"]
    if encoding == "template":
        width = len(obs["base"]) if isinstance(obs.get("base"), list) else obs.get("size")
    elif encoding == "factors":
        width = len(sizes)
    elif encoding == "one_hot_factors":
        width = sum(sizes)
    elif encoding == "one_hot_index":
        width = 1
        for n in sizes:
            width *= n
    else:
        raise Refused(f"{path}: unknown encoding {encoding!r}")
    if not isinstance(width, int):
        raise Refused(f"{path}: the template has no base or size")
    return encoding, width, len(actions)


def convert(zip_path, out, encoding_override=None, spec_path=None):
    try:
        import torch
    except ImportError:
        raise Refused("PyTorch is not importable by this python; install Debian's python3-torch and run "
                      "/usr/bin/python3 tools/sb3_to_onnx.py")
    out_dir = check_outputs(out)
    z, data = read_zip(zip_path)
    cls = policy_class_name(data)
    if re.search(r"Cnn|MultiInput", cls):
        raise Refused(f"{zip_path}: policy class {cls} is not an MLP policy; {PROCESS_HINT}")
    if space_kind(data.get("action_space")) != "Discrete":
        raise Refused(f"{zip_path}: a {space_kind(data.get('action_space')) or 'unknown'} action space; "
                      "rrcf explains discrete actions")
    n_actions = whole_number(data["action_space"].get("n"), "the action space's n", zip_path)
    encoding, width = observation_encoding(data.get("observation_space"), zip_path)
    try:
        weights = torch.load(io.BytesIO(read_entry(z, "policy.pth", zip_path)), map_location="cpu", weights_only=True)
    except Refused:
        raise
    except Exception as e:  # noqa: BLE001 - any failure of an untrusted file is a refusal
        raise Refused(f"{zip_path}: policy.pth is not a plain state dict ({str(e).splitlines()[0][:200]})")
    if not isinstance(weights, dict) or not all(torch.is_tensor(v) for v in weights.values()):
        raise Refused(f"{zip_path}: policy.pth is not a state dict of tensors")
    model, algo, output = build(weights, data, zip_path)
    first = next(m for m in model if isinstance(m, torch.nn.Linear))
    last = [m for m in model if isinstance(m, torch.nn.Linear)][-1]
    if width is not None and first.in_features != width:
        raise Refused(f"{zip_path}: the network takes {first.in_features} inputs, the observation space gives {width}")
    if last.out_features != n_actions:
        raise Refused(f"{zip_path}: the network gives {last.out_features} outputs for {n_actions} actions")
    encoding = encoding_override or encoding
    if spec_path:
        encoding, spec_width, spec_actions = spec_observation(spec_path)
        if first.in_features != spec_width:
            raise Refused(f"{zip_path}: the network takes {first.in_features} inputs; {spec_path}'s observation "
                          f"block ({encoding}) gives {spec_width}")
        if n_actions != spec_actions:
            raise Refused(f"{zip_path}: the network gives {n_actions} actions; {spec_path} declares {spec_actions}")
    digest = hashlib.sha256(open(zip_path, "rb").read()).hexdigest()
    lines = [f"# Converted by tools/sb3_to_onnx.py from {os.path.basename(zip_path)} (sha256 {digest[:16]}),",
             f"# {algo} {cls}; observation {space_kind(data['observation_space'])}, {n_actions} actions.",
             "input: obs", f"output: {output}", f"encoding: {encoding}", "action_from: argmax"]
    if spec_path:  # no encoding key: the spec's observation block stays in force
        lines[2:] = [f"# The observation: {os.path.basename(spec_path)}'s observation block ({encoding}, "
                     f"{first.in_features} numbers), left in force.", "input: obs", f"output: {output}",
                     "action_from: argmax"]
    elif encoding in ("factors", "template"):
        lines += ["# SB3 feeds the raw observation: one number per factor, as given; check scale and offset.",
                  "scale: 1", "offset: 0"]
    dummy = torch.zeros(2, first.in_features)
    with staged(out, out_dir) as onnx_tmp, staged(out + ".yaml", out_dir) as yaml_tmp:
        torch.onnx.export(model, dummy, onnx_tmp, input_names=["obs"], output_names=[output],
                          dynamic_axes={"obs": {0: "N"}, output: {0: "N"}}, opset_version=13)
        with open(yaml_tmp, "w") as f:
            f.write("\n".join(lines) + "\n")
        put_in_place([(onnx_tmp, out), (yaml_tmp, out + ".yaml")])
    return algo, cls, encoding, first.in_features, n_actions


def check_outputs(out):
    """The directory OUT goes in; refuses a directory, a link or a missing directory at OUT or OUT.yaml."""
    out_dir = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(out_dir):
        raise Refused(f"{out}: the directory {out_dir} does not exist")
    for target in (out, out + ".yaml"):
        if os.path.islink(target):
            raise Refused(f"{target}: is a symbolic link; remove it, or give the path of the file it names")
        if os.path.exists(target) and not os.path.isfile(target):
            raise Refused(f"{target}: exists and is not a file")
    return out_dir


def current_umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


class staged:
    """A temporary file beside `target`, removed on leaving unless put in place."""
    def __init__(self, target, out_dir):
        fd, self.path = tempfile.mkstemp(prefix="." + os.path.basename(target) + ".", suffix=".tmp", dir=out_dir)
        os.fchmod(fd, 0o666 & ~current_umask())  # as open() would make it, not mkstemp's 0600
        os.close(fd)

    def __enter__(self):
        return self.path

    def __exit__(self, *exc):
        if os.path.exists(self.path):
            os.unlink(self.path)


def put_in_place(pairs):
    """Renames each (temporary, target); when one fails, those renamed before are undone."""
    done = []
    try:
        for tmp, target in pairs:
            backup = None
            if os.path.isfile(target) and not os.path.islink(target):
                backup = tmp + ".old"
                os.link(target, backup)
            try:
                os.replace(tmp, target)
            except OSError:
                if backup:
                    os.unlink(backup)
                raise
            done.append((target, backup))
    except OSError as e:
        for target, backup in reversed(done):
            os.replace(backup, target) if backup else os.unlink(target)
        raise Refused(f"{e.filename or pairs[0][1]}: cannot be written ({e.strerror})")
    for _, backup in done:
        if backup:
            os.unlink(backup)


def fail(message):
    """One line on stderr (control characters shown as escapes), exit 2."""
    shown = "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in message)
    print(f"sb3_to_onnx: error: {shown}", file=sys.stderr)
    sys.exit(2)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", help="an SB3 model file (.zip)")
    parser.add_argument("out", help="the ONNX file to write; its side-car is OUT.yaml")
    parser.add_argument("--encoding", choices=["one_hot_index", "factors", "one_hot_factors"],
                        help="override the encoding chosen from the observation space")
    parser.add_argument("--spec", help="keep this spec's observation block (the side-car sets no encoding); "
                                       "the network's width and actions must match it")
    args = parser.parse_args()
    if args.spec and args.encoding:
        fail("--spec and --encoding: give one (the spec's observation block sets the encoding)")
    try:
        algo, cls, encoding, width, actions = convert(args.model, args.out, args.encoding, args.spec)
    except Refused as e:
        fail(str(e))
    except RecursionError:
        fail(f"{args.model}: nested too deeply to be an SB3 model file")
    except Exception as e:  # noqa: BLE001 - a malformed file must not end in a traceback
        fail(f"{args.model}: cannot be converted ({type(e).__name__}: {str(e).splitlines()[0][:200] if str(e) else ''})")
    print(f"{args.out}: {algo} ({cls}), {width} inputs -> {actions} actions, encoding {encoding}; "
          f"side-car {args.out}.yaml")


if __name__ == "__main__":
    main()
