#!/usr/bin/env python3
"""The two network runtimes, OpenCV DNN and the native evaluator (--backend),
through the real binary: on every state of every shipped, fixture and
reference network the two choose the same action except where the network's
best two outputs are within NEAR_TIE (docs/policies.md#backends), and both
agree with PyTorch's own forward pass on networks torch.onnx.export wrote. The
report and `rrcf check` say which runtime ran; a graph the native evaluator
cannot run is refused by --backend native naming the node, and run by OpenCV
DNN under auto. Needs Debian's python3-numpy, python3-torch, python3-onnx.
Usage: test_backends.py RRCF_BINARY SOURCE_DIR"""
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import SKIPPED, check, conditional, in_ci, main, require_modules, shared_dir, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-backends-")
TAXI = "configs/taxi-v3.yaml"
NEAR_TIE = 1e-4  # docs/policies.md#backends: where the runtimes' sums may order two outputs differently
AGREE = 1e-4     # the largest difference allowed between the runtimes' margins, relative to 1 + |margin|


def modules():
    numpy, _, torch = require_modules("numpy", "onnx", "torch")
    return numpy, torch


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=600)


def atlas(spec, policy, backend, *extra):
    """(actions, margins) of every state under one runtime."""
    np, _ = modules()
    out = tempfile.mkdtemp(dir=TMP)
    r = rrcf("atlas", "--spec", spec, "--policy", policy, "--backend", backend, "--margins", "--out", out + "/a",
             *extra)
    check(r.returncode == 0, f"{policy} --backend {backend}: {r.stderr}")
    settings = json.load(open(out + "/a/atlas.json"))["policy"]["settings"]
    check({"key": "backend", "value": backend, "from": "flag"} in settings, f"the atlas does not record {backend}")
    return np.load(out + "/a/action.npy"), np.load(out + "/a/margin.npy")


def same_where_not_tied(spec, policy, *extra):
    """The runtimes' actions equal but at near-ties, their margins close; returns the near-tie states that differ."""
    np, _ = modules()
    a_cv, m_cv = atlas(spec, policy, "opencv", *extra)
    a_nat, m_nat = atlas(spec, policy, "native", *extra)
    differ = np.flatnonzero(a_cv != a_nat)
    check(all(m_cv[i] < NEAR_TIE for i in differ),
          f"{policy}: the runtimes choose differently at states {differ[:10].tolist()} that are not near-ties")
    both = ~np.isnan(m_cv) & ~np.isnan(m_nat) & (a_cv == a_nat)
    gap = np.abs(m_cv[both] - m_nat[both]) / (1 + np.abs(m_cv[both]))
    check(gap.size == 0 or gap.max() <= AGREE, f"{policy}: margins differ by {gap.max():.3g} (relative)")
    print(f"  {policy}{' ' + ' '.join(extra) if extra else ''}: {a_cv.size} states, {differ.size} near-ties "
          f"differ, margins within {gap.max() if gap.size else 0:.2g}")
    return differ


@test
def every_shipped_and_fixture_network_runs_alike_on_both_runtimes():
    for model in ("mlp-0", "mlp-50", "mlp-100"):
        same_where_not_tied(TAXI, f"policies/taxi-v3/{model}.onnx")
    for agent in ("predator", "prey"):
        same_where_not_tied("configs/tag-4x4.yaml", "policies/tag-4x4/joint.onnx", "--agent", agent)
    for fixture in ("factors", "one_hot_factors", "one_hot_index", "template"):
        same_where_not_tied(f"tests/fixtures/onnx/{fixture}.yaml", f"tests/fixtures/onnx/{fixture}.onnx")


@conditional
def the_thesis_reference_networks_run_alike_on_both_runtimes():
    shared = shared_dir(SRC)
    for model in ("dqn-0", "dqn-100"):
        same_where_not_tied(TAXI, os.path.join(shared, "reference", "taxi-v3", model + ".onnx"))


def grid_spec(path, factors, size, actions):
    with open(path, "w") as f:
        f.write("name: grid\nfactors:\n")
        for i in range(factors):
            f.write(f"  - {{name: f{i}, kind: numeric, range: [0, {size - 1}]}}\n")
        f.write(f"actions: [{', '.join(f'a{i}' for i in range(actions))}]\nobservation: {{encoding: factors}}\n")
    return path


def export(torch, net, path, width):
    torch.onnx.export(net.eval(), torch.zeros(1, width), path, input_names=["obs"], output_names=["q"],
                      dynamic_axes={"obs": {0: "N"}, "q": {0: "N"}}, opset_version=13)
    return path


class Normalized:
    """A module that normalizes its input as observation wrappers do, (x - mean) / std (or, mirrored,
    (mean - x) * scale): Sub with the state first or second, Div, Mul."""

    def __new__(cls, torch, mean, std, body, mirrored):
        class Module(torch.nn.Module):
            def __init__(self):
                super().__init__()
                self.register_buffer("mean", mean)
                self.register_buffer("std", std)
                self.body = body

            def forward(self, x):
                return self.body((self.mean - x) * self.std if mirrored else (x - self.mean) / self.std)
        return Module()


def random_network(torch, rng, width, actions):
    act = [torch.nn.ReLU, torch.nn.Tanh, torch.nn.Sigmoid, lambda: torch.nn.LeakyReLU(0.1),
           lambda: torch.nn.Hardtanh(-0.5, 0.5)]
    layers, n = [], width
    for _ in range(int(rng.integers(1, 4))):
        h = int(rng.integers(3, 40))
        layers += [torch.nn.Linear(n, h), act[int(rng.integers(len(act)))]()]
        n = h
    layers.append(torch.nn.Linear(n, actions))
    body = torch.nn.Sequential(*layers)
    form = int(rng.integers(3))
    if form:
        return Normalized(torch, torch.rand(width) * 3, torch.rand(width) + 0.5, body, mirrored=form == 2)
    return body


@test
def torch_exported_networks_answer_as_torch_on_both_runtimes():
    np, torch = modules()
    import onnx
    rng = np.random.default_rng(5)
    torch.manual_seed(5)
    ops = set()
    for case in range(12):
        factors, size, actions = int(rng.integers(2, 4)), int(rng.integers(3, 8)), int(rng.integers(2, 6))
        spec = grid_spec(f"{TMP}/grid{case}.yaml", factors, size, actions)
        net = random_network(torch, rng, factors, actions)
        policy = export(torch, net, f"{TMP}/net{case}.onnx", factors)
        ops |= {n.op_type for n in onnx.load(policy).graph.node}
        # every state, in the index order (the last factor fastest), as torch sees it
        grid = np.stack(np.meshgrid(*[np.arange(size)] * factors, indexing="ij"), -1).reshape(-1, factors)
        with torch.no_grad():
            q = net(torch.tensor(grid, dtype=torch.float32)).numpy()
        top = np.sort(q, axis=1)
        near = top[:, -1] - top[:, -2] < NEAR_TIE
        expected = q.argmax(axis=1)
        # OpenCV 4.6 cannot import Clip with its bounds as inputs (opset 11 on): Hardtanh runs natively only
        clipped = "Clip" in open(policy, "rb").read().decode("latin-1")
        for backend in ("native",) if clipped else ("native", "opencv"):
            actions_got, _ = atlas(spec, policy, backend)
            wrong = np.flatnonzero((actions_got != expected) & ~near)
            check(wrong.size == 0, f"case {case} --backend {backend}: states {wrong[:5].tolist()} differ from torch")
        if clipped:
            r = rrcf("check", "--spec", spec, "--policy", policy, "--backend", "opencv")
            check(r.returncode == 2 and "Clip" in r.stderr, f"OpenCV DNN now imports Clip: {r.stderr}")
        else:
            same_where_not_tied(spec, policy)
    wanted = {"Gemm", "Relu", "Tanh", "Sigmoid", "LeakyRelu", "Clip", "Sub", "Div", "Mul"}
    check(wanted <= ops, f"the random networks never had {sorted(wanted - ops)}")


@test
def the_report_and_check_say_which_runtime_ran():
    r = rrcf("explain", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-100.onnx", "--state", "0,1,2,1",
             "--format", "json")
    check(r.returncode == 0, r.stderr)
    settings = json.loads(r.stdout)["policy"]["settings"]
    check({"key": "backend", "value": "native", "from": "default"} in settings, f"auto is not native: {settings}")
    r = rrcf("check", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-100.onnx", "--backend", "opencv")
    check(r.returncode == 0 and "backend opencv\n" in r.stdout, r.stdout + r.stderr)
    r = rrcf("explain", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-100.onnx", "--state", "0,1,2,1",
             "--backend", "natve")
    check(r.returncode == 2 and "did you mean 'native'" in r.stderr, r.stderr)


@test
def verify_checks_a_report_on_the_runtime_that_wrote_it():
    base = ["--spec", TAXI, "--policy", "policies/taxi-v3/mlp-100.onnx"]
    reports = {}
    for backend in ("opencv", "native"):
        r = rrcf("explain", *base, "--state", "0,1,2,1", "--backend", backend, "--format", "json")
        check(r.returncode == 0, r.stderr)
        reports[backend] = json.loads(r.stdout)
        with open(f"{TMP}/{backend}.json", "w") as f:
            f.write(r.stdout)
        r = rrcf("verify", f"{TMP}/{backend}.json", *base)
        check(r.returncode == 0, f"a report of --backend {backend} fails verify: {r.stdout}{r.stderr}")
    check(reports["opencv"]["seed"]["margin"] != reports["native"]["seed"]["margin"],
          "the runtimes' margins are equal to the last digit: this check shows nothing")
    r = rrcf("verify", f"{TMP}/opencv.json", *base, "--backend", "native")  # asked for: the other runtime
    check(r.returncode == 1 and "margin" in r.stdout and "the report's network ran on opencv, this check on native"
          in r.stdout, r.stdout + r.stderr)
    older = dict(reports["opencv"])  # a report of a writer before runtimes were chosen: OpenCV DNN's
    older["policy"] = dict(older["policy"], settings=[x for x in older["policy"]["settings"] if x["key"] != "backend"])
    with open(f"{TMP}/older.json", "w") as f:
        json.dump(older, f)
    r = rrcf("verify", f"{TMP}/older.json", *base)
    check(r.returncode == 0, r.stdout + r.stderr)


@test
def a_batch_resumes_only_on_the_runtime_it_began_with():
    seeds = f"{TMP}/seeds.txt"
    with open(seeds, "w") as f:
        f.write("0,1,2,1\n4,4,B,R\n")
    out = f"{TMP}/batch"
    base = ["batch", "--spec", TAXI, "--policy", "policies/taxi-v3/mlp-100.onnx", "--seeds", seeds, "--out", out]
    r = rrcf(*base, "--backend", "opencv", "--quiet")
    check(r.returncode == 0, r.stderr)
    check(json.load(open(out + "/batch.json"))["policy"]["backend"] == "opencv", "batch.json lacks the backend")
    r = rrcf(*base, "--resume", "--quiet")  # auto is native for this network
    check(r.returncode == 2 and "its network ran on opencv, this run's on native" in r.stderr
          and "--backend" in r.stderr, r.stderr)
    r = rrcf(*base, "--resume", "--backend", "opencv", "--quiet")
    check(r.returncode == 0, r.stderr)


@test
def a_graph_that_is_not_dense_is_refused_by_native_and_run_by_opencv():
    np, torch = modules()
    torch.manual_seed(3)
    spec = grid_spec(f"{TMP}/soft.yaml", 2, 4, 3)
    net = torch.nn.Sequential(torch.nn.Linear(2, 8), torch.nn.ReLU(), torch.nn.Linear(8, 3), torch.nn.Softmax(-1))
    policy = export(torch, net, f"{TMP}/soft.onnx", 2)
    r = rrcf("explain", "--spec", spec, "--policy", policy, "--state", "0,0", "--backend", "native")
    check(r.returncode == 2 and r.stderr.count("\n") == 1 and "(Softmax) is not a dense layer" in r.stderr
          and "--backend opencv" in r.stderr, r.stderr)
    r = rrcf("check", "--spec", spec, "--policy", policy)
    check(r.returncode == 0 and "backend opencv (not native: node" in r.stdout and "Softmax" in r.stdout, r.stdout)
    # c / (x + 1) is not affine in the state: refused natively, run by OpenCV DNN under auto
    class Reciprocal(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.register_buffer("c", torch.tensor([2.0, 3.0]))

        def forward(self, x):
            return self.c / (x + 1.0)
    reciprocal = export(torch, torch.nn.Sequential(Reciprocal(), torch.nn.Linear(2, 3)), f"{TMP}/recip.onnx", 2)
    r = rrcf("explain", "--spec", spec, "--policy", reciprocal, "--state", "0,0", "--backend", "native")
    check(r.returncode == 2 and "(Div) divides a constant by the state" in r.stderr, r.stderr)
    r = rrcf("check", "--spec", spec, "--policy", reciprocal)
    check(r.returncode == 0 and "backend opencv (not native" in r.stdout, r.stdout + r.stderr)
    actions_got, _ = atlas(spec, policy, "opencv")
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(4), indexing="ij"), -1).reshape(-1, 2)
    with torch.no_grad():
        expected = net(torch.tensor(grid, dtype=torch.float32)).numpy().argmax(axis=1)
    check((actions_got == expected).all(), "OpenCV DNN's answers differ from torch on the softmax network")


if __name__ == "__main__":
    try:
        modules()
    except Exception as e:  # the skip of a missing module: the whole entry skips, in CI it fails
        print(f"SKIP {e}" if not in_ci() else f"FAIL {e}")
        sys.exit(SKIPPED if not in_ci() else 1)
    main(TMP)
