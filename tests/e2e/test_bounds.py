#!/usr/bin/env python3
"""--engine bounds through the real binary, on networks torch.onnx.export wrote:
on random MLPs (relu, tanh, sigmoid, leaky relu; factors, one_hot_factors and
template encodings; numeric, categorical and cyclic factors; with and without
--min-margin) its report's region, counterfactuals, completeness and seed equal
the queue's; on the corner networks of tools/corner_network.py (10^9 and 10^12
states) the region is given as boxes whose sizes, boundary, rho and minimal
counterfactual are the analytic ones, the report reads back and `rrcf verify`
re-proves every box; what it cannot answer is a one-line error, and auto
passes it by. Needs Debian's python3-torch and python3-onnx.
Usage: test_bounds.py RRCF_BINARY SOURCE_DIR"""
import json
import os
import random
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, main, require_modules, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-bounds-")
sys.path.insert(0, os.path.join(SRC, "tools"))
SECTIONS = ("seed", "region", "counterfactuals", "complete", "stopped")


def torch_module():
    _, torch = require_modules("onnx", "torch")
    return torch


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=600)


def explain(spec, policy, state, engine, *extra):
    out = os.path.join(TMP, f"r-{random.random()}.json")
    r = rrcf("explain", "--spec", spec, "--policy", policy, "--state", state, "--engine", engine, "--output", out,
             "--materialize", "never", *extra)
    check(r.returncode == 0, f"{spec} --engine {engine}: {r.stderr}")
    return json.load(open(out)), out


FACTOR_KINDS = ("numeric", "categorical", "cyclic")


def random_case(rng, torch, i):
    """A spec and a network over it; returns (spec path, onnx path, a seed text)."""
    k = rng.randint(2, 4)  # 16 to 20,736 states: most past the 64 a box is asked below
    factors, sizes = [], []
    for j in range(k):
        kind, size = rng.choice(FACTOR_KINDS), rng.randint(4, 12)
        sizes.append(size)
        weight = rng.choice([1, 1, 2, 3])
        if kind == "numeric":
            factors.append(f"  - {{name: f{j}, kind: numeric, range: [0, {size - 1}], weight: {weight}}}")
        else:
            labels = ", ".join(f"v{v}" for v in range(size))
            factors.append(f"  - {{name: f{j}, kind: {kind}, values: [{labels}], weight: {weight}}}")
    encoding = rng.choice(["factors", "one_hot_factors", "template"])
    width = {"factors": k, "one_hot_factors": sum(sizes), "template": k + 2}[encoding]
    obs = [f"  encoding: {encoding}"]
    if encoding != "one_hot_factors":
        obs += [f"  scale: [{', '.join(str(rng.choice([0.5, 1, -0.25, 2])) for _ in range(k))}]",
                f"  offset: [{', '.join(str(rng.choice([0, -1, 0.5])) for _ in range(k))}]"]
    if encoding == "template":
        obs += ["  base: [" + ", ".join(["0.5"] * width) + "]",
                "  slots: {" + ", ".join(f"f{j}: {j + 1}" for j in range(k)) + "}"]
    actions = rng.randint(2, 4)
    spec = os.path.join(TMP, f"case{i}.yaml")
    with open(spec, "w") as f:
        f.write("\n".join([f"name: case{i}", "factors:", *factors,
                           "actions: [" + ", ".join(f"a{a}" for a in range(actions)) + "]",
                           "observation:", *obs, "  input: obs", "  output: q"]) + "\n")
    torch.manual_seed(i)
    act = rng.choice([torch.nn.ReLU, torch.nn.Tanh, torch.nn.Sigmoid, lambda: torch.nn.LeakyReLU(0.1)])
    hidden = rng.choice([4, 8, 16])
    net = torch.nn.Sequential(torch.nn.Linear(width, hidden), act(), torch.nn.Linear(hidden, hidden), act(),
                              torch.nn.Linear(hidden, actions))
    with torch.no_grad():  # smooth decisions over the grid, so that boxes can be proved
        for p in net.parameters():
            p.mul_(rng.choice([0.3, 1.0, 2.0]))
    model = os.path.join(TMP, f"case{i}.onnx")
    torch.onnx.export(net, torch.zeros(1, width), model, input_names=["obs"], output_names=["q"],
                      dynamic_axes={"obs": {0: "n"}, "q": {0: "n"}})
    seed = ",".join(str(rng.randrange(s)) if kind == "numeric" else f"v{rng.randrange(s)}"
                    for s, kind in zip(sizes, [f.split("kind: ")[1].split(",")[0] for f in factors]))
    return spec, model, seed


@test
def random_networks_get_the_queues_report():
    torch = torch_module()
    rng = random.Random(33)
    proved = 0
    for i in range(100):
        spec, model, seed = random_case(rng, torch, i)
        extra = ["--region-output", "list"]
        if i % 5 == 4:
            extra += ["--min-margin", str(rng.choice([0.01, 0.1]))]
        queue, _ = explain(spec, model, seed, "queue", *extra)
        bounds, path = explain(spec, model, seed, "bounds", *extra)
        for key in SECTIONS:
            check(queue[key] == bounds[key], f"case {i} ({spec}, seed {seed}): {key} differs:\n{queue[key]}\n{bounds[key]}")
        proved += bounds["stats"]["policy_queries"] < queue["stats"]["policy_queries"]
    check(proved >= 12, f"only {proved} of 100 cases asked fewer states with bounds: the boxes prove too little")


@test
def larger_spaces_get_the_queues_report_with_fewer_states_asked():
    """10^5 to 10^6 states, smooth networks (small weights): boxes prove most of the space."""
    torch = torch_module()
    rng = random.Random(34)
    for i, sizes in enumerate([(60, 50, 40), (100, 100, 30), (20, 20, 20, 20)]):
        k = len(sizes)
        spec = os.path.join(TMP, f"large{i}.yaml")
        with open(spec, "w") as f:
            f.write(f"name: large{i}\nfactors:\n" +
                    "".join(f"  - {{name: f{j}, kind: numeric, range: [0, {s - 1}]}}\n" for j, s in enumerate(sizes)) +
                    "actions: [a, b, c]\nobservation:\n  encoding: factors\n"
                    f"  scale: [{', '.join(str(2 / s) for s in sizes)}]\n  offset: [{', '.join(['-1'] * k)}]\n"
                    "  input: obs\n  output: q\n")
        torch.manual_seed(100 + i)
        net = torch.nn.Sequential(torch.nn.Linear(k, 32), torch.nn.Tanh(), torch.nn.Linear(32, 3))
        with torch.no_grad():  # action a over most of the space, its edge a smooth surface
            net[2].bias[0] += 0.5
        model = os.path.join(TMP, f"large{i}.onnx")
        torch.onnx.export(net, torch.zeros(1, k), model, input_names=["obs"], output_names=["q"],
                          dynamic_axes={"obs": {0: "n"}, "q": {0: "n"}})
        seed = ",".join(str(rng.randrange(s)) for s in sizes)
        queue, _ = explain(spec, model, seed, "queue")
        bounds, _ = explain(spec, model, seed, "bounds")
        for key in SECTIONS:
            check(queue[key] == bounds[key], f"{spec}, seed {seed}: {key} differs")
        asked, opened = bounds["stats"]["policy_queries"], queue["stats"]["policy_queries"]
        check(asked * 2 < opened, f"{spec}: the boxes asked {asked} states, the queue {opened}")


@test
def a_one_hot_box_over_several_values_proves_nothing_about_one_of_them():
    """One-hot entry f0=0 drives the action: a box over f0 in 0..3 has that entry in [0, 1], not 1."""
    torch = torch_module()
    spec = os.path.join(TMP, "onehot.yaml")
    with open(spec, "w") as f:
        f.write("name: onehot\nfactors:\n  - {name: f0, kind: categorical, values: [a, b, c, d, e, f, g, h]}\n"
                "  - {name: f1, kind: numeric, range: [0, 15]}\nactions: [other, first]\nobservation:\n"
                "  encoding: one_hot_factors\n  input: obs\n  output: q\n")
    net = torch.nn.Linear(24, 2)
    with torch.no_grad():
        net.weight.zero_()
        net.bias.copy_(torch.tensor([1.0, 0.0]))
        net.weight[1, 0] = 2.0  # q1 = 2 where f0 = a, else 0; q0 = 1
    model = os.path.join(TMP, "onehot.onnx")
    torch.onnx.export(net, torch.zeros(1, 24), model, input_names=["obs"], output_names=["q"],
                      dynamic_axes={"obs": {0: "n"}, "q": {0: "n"}})
    for seed in ("b,7", "a,3"):
        queue, _ = explain(spec, model, seed, "queue", "--region-output", "list")
        bounds, _ = explain(spec, model, seed, "bounds", "--region-output", "list")
        for key in SECTIONS:
            check(queue[key] == bounds[key], f"seed {seed}: {key} differs")
    check(queue["region"]["size"] == 16, f"region {queue['region']['size']}")


def corner(factors, width, act):
    torch_module()
    import corner_network
    out = os.path.join(TMP, f"corner{factors}-{act}")
    corner_network.write(out, factors, 10, width, act)
    return os.path.join(out, "corner.yaml"), os.path.join(out, "corner.onnx")


@test
def a_region_of_10_to_the_12_states_comes_as_boxes_with_the_analytic_answer():
    spec, model = corner(12, 64, "relu")
    report, path = explain(spec, model, "3," + ",".join(["1"] * 11), "auto")  # auto takes bounds at 10^12
    region, cf = report["region"], report["counterfactuals"]
    check(region["size"] == 10**12 - 2**12, f"region size {region['size']}")
    check(region["states"] is None and len(region["boxes"]) > 0, "the region is not given as boxes")
    check(cf["boundary_size"] == 2**12 - 1, f"boundary {cf['boundary_size']}")  # the corner but its (0,...,0)
    check(cf["rho"] == 2 and cf["minimal_count"] == 1, f"rho {cf['rho']}, {cf['minimal_count']} minimal")
    check(cf["minimal"][0]["state"] == [1] * 12, f"minimal {cf['minimal']}")
    check(all(report["complete"].values()), f"complete {report['complete']}")
    r = rrcf("verify", "--spec", spec, "--policy", model, path)
    check(r.returncode == 0 and "boxes, each proved" in r.stdout, f"verify: {r.returncode} {r.stdout} {r.stderr}")
    # a picture of it is refused in one line, naming the boxes
    r = rrcf("render", path, "--spec", spec, "-o", os.path.join(TMP, "corner.svg"))
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2 and len(lines) == 1 and "boxes, far more cells than a picture draws" in lines[0], r.stderr)
    # a box moved onto the corner (same size, still disjoint, still in order) is caught by the re-proof
    damaged = json.load(open(path))
    box = next(b for b in damaged["region"]["boxes"] if b["lo"][:11] == [0] * 11 and b["hi"][:11] == [1] * 11)
    box["lo"][11] = box["hi"][11] = 1
    with open(path + ".bad.json", "w") as f:
        json.dump(damaged, f)
    r = rrcf("verify", "--spec", spec, "--policy", model, path + ".bad.json")
    check(r.returncode == 1 and "region.boxes: the box" in r.stdout + r.stderr and "takes corner" in r.stdout + r.stderr,
          f"a damaged box verified: {r.returncode} {r.stdout} {r.stderr}")
    # a boundary state that touches no box: the corner's far end (its own neighbours all in the corner)
    damaged = json.load(open(path))
    far = damaged["counterfactuals"]["boundary"][-1]
    seed = damaged["seed"]["state"]
    far.update(state=[0] * 12, index=0, distance=sum(seed),
               changes=[{"factor": f"x{i}", "from": v, "to": 0} for i, v in enumerate(seed) if v])
    with open(path + ".far.json", "w") as f:
        json.dump(damaged, f)
    r = rrcf("verify", "--spec", spec, "--policy", model, path + ".far.json")
    check(r.returncode == 1 and "is not adjacent to the region" in r.stdout + r.stderr,
          f"a boundary state off the boxes verified: {r.returncode} {r.stdout} {r.stderr}")
    # a report that lost a box is refused by its reader, in one line
    damaged = json.load(open(path))
    damaged["region"]["boxes"].pop()
    with open(path + ".short.json", "w") as f:
        json.dump(damaged, f)
    r = rrcf("verify", "--spec", spec, "--policy", model, path + ".short.json")
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2 and len(lines) == 1 and "states in the boxes, region.size says" in lines[0], r.stderr)


@test
def a_tanh_network_of_10_to_the_9_states_is_answered_and_the_text_says_boxes():
    spec, model = corner(9, 256, "tanh")
    r = rrcf("explain", "--spec", spec, "--policy", model, "--state", ",".join(["5"] * 9), "--format", "text")
    check(r.returncode == 0, r.stderr)
    check(f"region {10**9 - 2**9} states in " in r.stdout and "ρ=36; 1 minimal" in r.stdout, r.stdout)


@test
def what_bounds_cannot_answer_is_one_line_and_auto_passes_it_by():
    spec, model = corner(3, 8, "relu")
    taxi = ["--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/mlp-0.onnx", "--state", "0,1,2,1"]
    for args, why in [(["--spec", spec, "--policy", model, "--state", "0,0,0", "--mode", "cutoff"], "mode cutoff"),
                      (["--spec", spec, "--policy", model, "--state", "0,0,0", "--max-distance", "3"],
                       "a maximum distance"),
                      (taxi, "one_hot_index encoding")]:
        r = rrcf("explain", *args, "--engine", "bounds")
        lines = r.stderr.strip().splitlines()
        check(r.returncode == 2 and len(lines) == 1 and why in lines[0] and lines[0].startswith("rrcf: error: --engine"),
              f"{args}: {r.returncode} {r.stderr}")
    r = rrcf("explain", *taxi, "--format", "json")  # auto: the Taxi network as before
    check(r.returncode == 0 and json.loads(r.stdout)["region"]["states"] is not None, r.stderr)
    r = rrcf("explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--state",
             "0,1,2,1", "--engine", "bounds")
    check(r.returncode == 2 and "answers state by state" in r.stderr, r.stderr)


if __name__ == "__main__":
    main()
