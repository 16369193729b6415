#!/usr/bin/env python3
"""rrcf compare through the binary: per seed it gives exactly each policy's
explain report (action, region size, rho, status, minimal counterfactuals) in
text, Markdown, CSV and JSON; --all agrees with the policies' atlases; --render
draws every seed under every policy; the thesis' Tables 8.1-8.3 from the
reference networks; bad setups are one-line errors.
Usage: test_compare.py RRCF_BINARY SOURCE_DIR [--only=NAME]"""
import csv
import io
import json
import os
import struct
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, conditional, main, shared_dir, test  # noqa: E402

RRCF, SRC = os.path.abspath(sys.argv[1]), sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-compare-")
TAXI = "configs/taxi-v3.yaml"
POLICIES = ["policies/taxi-v3/optimal.csv", "policies/taxi-v3/mlp-50.onnx", "policies/taxi-v3/mlp-100.onnx"]
SEEDS = ["0,0,0,2", "0,1,2,1", "1,1,1,2"]


def physical_mib():
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGESIZE") / 2 ** 20


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=600)


def compare(*extra, policies=POLICIES, seeds=SEEDS):
    args = ["compare", "--spec", TAXI]
    for p in policies:
        args += ["--policy", p]
    for s in seeds:
        args += ["--state", s]
    r = rrcf(*args, *extra)
    check(r.returncode == 0, r.stderr)
    return r.stdout


def explain(policy, state):
    r = rrcf("explain", "--spec", TAXI, "--policy", policy, "--state", state, "--format", "json")
    check(r.returncode == 0, r.stderr)
    return json.loads(r.stdout)


@test
def each_seed_and_policy_is_its_explain_report():
    j = json.loads(compare("--format", "json"))
    check(j["schema"] == "rrcf.compare/1" and [p["name"] for p in j["policies"]] ==
          ["optimal.csv", "mlp-50.onnx", "mlp-100.onnx"], j["policies"])
    check(j["all"] is None and len(j["seeds"]) == 3, "seeds only")
    for seed, state in zip(j["seeds"], SEEDS):
        for result, policy in zip(seed["results"], POLICIES):
            rep = explain(policy, state)
            check(seed["index"] == rep["seed"]["index"], "seed index")
            check(result["action_label"] == rep["seed"]["action_label"], (state, policy, "action"))
            check(result["region_size"] == rep["region"]["size"], (state, policy, "region"))
            check(result["rho"] == rep["counterfactuals"]["rho"], (state, policy, "rho"))
            check(result["status"] == rep["counterfactuals"]["status"], (state, policy, "status"))
            check(result["minimal"] == rep["counterfactuals"]["minimal"], (state, policy, "minimal"))
    rows = list(csv.DictReader(io.StringIO(compare("--format", "csv"))))
    check(len(rows) == 9 and rows[0]["policy"] == "optimal.csv" and rows[0]["seed"] == "(x=0,y=0,P=R,D=Y)", rows[0])
    for row in rows:
        seed = j["seeds"][SEEDS.index(next(s for s in SEEDS if explain_index(s) == int(row["seed_index"])))]
        result = next(r for r in seed["results"] if r["policy"] == row["policy"])
        check(int(row["region_size"]) == result["region_size"] and int(row["minimal_count"]) == len(result["minimal"]),
              row)
    md = compare("--format", "markdown")
    check(md.count("| policy | action | region | ρ | status | minimal counterfactuals |") == 3, md)
    text = compare()
    check("optimal.csv" in text and "PICKUP, region 4, rho 1 (found): P R→G ⇒ SOUTH;" in text, text)
    named = json.loads(compare("--format", "json", "--name", "best", "--name", "fifty", "--name", "hundred"))
    check([p["name"] for p in named["policies"]] == ["best", "fifty", "hundred"], named["policies"])
    out = os.path.join(TMP, "c.md")
    compare("-o", out)
    check(open(out).read() == md, "-o c.md writes Markdown")


INDEX = {}


def explain_index(state):
    if state not in INDEX:
        INDEX[state] = explain(POLICIES[0], state)["seed"]["index"]
    return INDEX[state]


@test
def all_agrees_with_the_atlases():
    j = json.loads(compare("--format", "json", "--all", policies=POLICIES[:2], seeds=[]))
    actions = []
    for p in POLICIES[:2]:
        out = os.path.join(TMP, "atlas-" + os.path.basename(p))
        r = rrcf("atlas", "--spec", TAXI, "--policy", p, "--out", out, "--quiet")
        check(r.returncode == 0, r.stderr)
        data = open(os.path.join(out, "action.npy"), "rb").read()
        actions.append(data[-500:])  # int8, one byte a state
    differ = [s for s in range(500) if actions[0][s] != actions[1][s]]
    a = j["all"]
    check(a["valid_states"] == 500 and a["differ"] == len(differ) and a["agree"] == 500 - len(differ), a)
    check([c["index"] for c in a["changed"]] == differ[:100], "the changed states, in index order")
    for p, name in zip(a["policies"], POLICIES[:2]):
        atlas = json.load(open(os.path.join(TMP, "atlas-" + os.path.basename(name), "atlas.json")))
        check(p["regions"] == atlas["regions"]["count"], (name, p["regions"]))
        check(p["metric_rho"] == atlas["rho"]["histogram"] and p["no_rho"] == atlas["rho"]["none"], name)
    text = compare("--all", policies=POLICIES[:2], seeds=[])
    check(f"all 500 valid states: the policies agree on {500 - len(differ)}" in text, text)
    check(text.count("\n  (x=") == min(20, len(differ)), "a screenful of changed states in text")


@test
def render_draws_every_seed_under_every_policy():
    html = os.path.join(TMP, "c.html")
    compare("--render", html)
    page = open(html).read()
    check(page.startswith("<!DOCTYPE html>") and page.count("<svg") == 9 and page.count("<h2>") == 3, "9 pictures")
    for chunk in page.split("<svg")[1:]:
        ET.fromstring("<svg" + chunk.split("</svg>")[0] + "</svg>")


@test
def render_side_by_side_as_one_svg_or_png():
    svg_path, png_path = os.path.join(TMP, "c.svg"), os.path.join(TMP, "c.png")
    compare("--render", svg_path)
    root = ET.parse(svg_path).getroot()
    nested = [e for e in root if e.tag.endswith("svg")]
    check(len(nested) == 9, f"{len(nested)} nested pictures, not 9 (3 seeds x 3 policies)")
    # Rows are seeds, columns policies: three distinct x and three distinct y, none past the canvas.
    xs = sorted({float(e.get("x")) for e in nested})
    ys = sorted({float(e.get("y")) for e in nested})
    check(len(xs) == 3 and len(ys) == 3, (xs, ys))
    for e in nested:
        check(float(e.get("x")) + float(e.get("width")) <= float(root.get("width")) and
              float(e.get("y")) + float(e.get("height")) <= float(root.get("height")), "a picture past the canvas")
    names = [t.text for t in root if t.tag.endswith("text") and t.get("class") == "policy-name"]
    check(names == [os.path.basename(p) for p in POLICIES] * 3, names)
    compare("--render", png_path)
    png = open(png_path, "rb").read()
    check(png[:8] == b"\x89PNG\r\n\x1a\n", "a PNG")
    check(struct.unpack(">II", png[16:24]) == (int(root.get("width")), int(root.get("height"))), "the SVG's size")


@test
def bad_comparisons_are_one_line_errors():
    base = ["compare", "--spec", TAXI, "--state", "0,0,0,2"]
    for args, fragment in (
        (["--policy", POLICIES[0]], "compare needs two or more policies"),
        (["--policy", POLICIES[0], "--policy", POLICIES[0]], "two policies are named 'optimal.csv'"),
        (["--policy", POLICIES[0], "--policy", POLICIES[1], "--name", "a"], "1 names for 2 policies"),
        (["--policy", POLICIES[0], "--policy", POLICIES[1], "-o", "c.pdf"], "has the extension .pdf"),
        (["--policy", POLICIES[0], "--policy", POLICIES[1], "--render", "c.pdf"], "has the extension .pdf"),
        (["--policy", POLICIES[0], "--policy", "policies/tag-4x4/greedy.csv"], "policies/tag-4x4/greedy.csv"),
        (["--policy", POLICIES[0], "--policy", POLICIES[1], "-o", "c.csv", "--format", "json"],
         "json contradicts the extension of --output c.csv"),
    ):
        r = rrcf(*base, *args)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (args, r.stderr))
    r = rrcf("compare", "--spec", TAXI, "--policy", POLICIES[0], "--policy", POLICIES[1])
    check(r.returncode == 2 and "nothing to compare (give --state, --seeds or --all)" in r.stderr, r.stderr)
    # --all on a space whose atlases cannot be held: refused before any policy is loaded.
    for side, fragment in ((1000, "--all: the space has 1000000000000 states; an atlas holds at most 4294967295"),
                           (250, "--all: 3 atlases of 3906250000 states need 171363 MiB, more than 80% of")):
        spec = os.path.join(TMP, f"huge{side}.yaml")
        with open(spec, "w") as f:
            f.write("name: huge\nfactors:\n" + "".join(f"  - {{name: f{i}, kind: numeric, range: [0, {side - 1}]}}\n"
                                                        for i in range(4)) + "actions: [a, b]\n")
        if side == 250 and physical_mib() * 0.8 >= 171363:
            continue  # this machine could hold them
        r = rrcf("compare", "--spec", spec, "--policy", POLICIES[0], "--policy", POLICIES[1], "--policy", POLICIES[2],
                 "--all", "--quiet")
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr)
    check(not os.path.exists(os.path.join(SRC, "c.pdf")), "a refused output was written")
    # An interrupt while the atlases are computed: exit 130, nothing written.
    out = os.path.join(TMP, "interrupted.json")
    r = subprocess.run([RRCF, "compare", "--spec", TAXI, "--policy", POLICIES[1], "--policy", POLICIES[2], "--all",
                        "-o", out, "--quiet", "--batch-size", "50"], cwd=SRC, capture_output=True, text=True,
                       timeout=120, env=dict(os.environ, RRCF_TEST_SIGNAL_AFTER="300"))
    check(r.returncode == 130 and "compare: interrupted; nothing written" in r.stderr and not os.path.exists(out),
          (r.returncode, r.stderr))


@conditional
def the_thesis_tables_from_the_reference_networks():
    """Tables 8.1-8.3: dqn-0 and dqn-100 at three seeds, as the reference regions give them."""
    import yaml  # python3-yaml (scripts/install-deps.sh --with-tests)
    ref = os.path.join(shared_dir(SRC), "reference", "taxi-v3")
    nets = [os.path.join(ref, "dqn-0.onnx"), os.path.join(ref, "dqn-100.onnx")]
    j = json.loads(compare("--format", "json", policies=nets))
    for seed, state in zip(j["seeds"], SEEDS):
        for result, name in zip(seed["results"], ("dqn-0", "dqn-100")):
            expected = yaml.safe_load(open(os.path.join(ref, "regions", name, state.replace(",", "_") + ".yaml")))
            meta = expected["metadata"]
            check(result["action"] == meta["initial_action"], (name, state, result["action"]))
            check(result["region_size"] == meta["region_size"], (name, state, result["region_size"]))
            found = expected["counterfactuals_found"]
            nearest = min(c["depth"] for c in found)
            minimal = sorted(tuple(c["state"]) for c in found if c["depth"] == nearest)
            mine = sorted(tuple(explain_values(m["state"])) for m in result["minimal"])
            check(mine == minimal and result["rho"] == nearest, (name, state, mine, minimal))


def explain_values(values):
    """A JSON state ([x, y, "R", "Y"]) as the reference writes it (positions)."""
    labels = [None, None, ["R", "G", "Y", "B", "InTaxi"], ["R", "G", "Y", "B"]]
    return [v if labels[j] is None else labels[j].index(v) for j, v in enumerate(values)]


if __name__ == "__main__":
    main(TMP)
