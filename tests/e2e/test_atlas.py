#!/usr/bin/env python3
"""rrcf atlas through the binary: for every Taxi-v3 state (the shipped table and
networks, a constrained spec, the thesis' reference networks) the atlas' region
label, rho and nearest state equal one explain per state (batch --seeds all;
--cf-search ball under constraints); its files and their bad cases.
Usage: test_atlas.py RRCF_BINARY SOURCE_DIR [--only=NAME]"""
import csv
import json
import os
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, conditional, main, shared_dir, test  # noqa: E402
from picture_check import picture_problems, png_pixels  # noqa: E402

RRCF, SRC = os.path.abspath(sys.argv[1]), sys.argv[2]
TMP = tempfile.mkdtemp(prefix="rrcf-atlas-")
TAXI = "configs/taxi-v3.yaml"


def rrcf(*args):
    return subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=600)


def load_npy(path):
    """A 1-D little-endian integer .npy, read with the standard library."""
    data = open(path, "rb").read()
    check(data[:8] == b"\x93NUMPY\x01\x00", f"{path}: not NPY 1.0")
    length = int.from_bytes(data[8:10], "little")
    header = data[10:10 + length].decode()
    descr = header.split("'descr': '")[1].split("'")[0]
    n = int(header.split("'shape': (")[1].split(",")[0])
    size = {"|i1": 1, "<i2": 2, "<i4": 4, "<i8": 8}[descr]
    code = {1: "b", 2: "h", 4: "i", 8: "q"}[size]
    body = data[10 + length:]
    check(len(body) == n * size, f"{path}: {len(body)} bytes for {n} values")
    return list(struct.unpack(f"<{n}{code}", body)), descr


def atlas(spec, policy, out, *extra):
    r = rrcf("atlas", "--spec", spec, "--policy", policy, "--out", out, "--quiet", *extra)
    check(r.returncode == 0, r.stderr)
    return {name: load_npy(os.path.join(out, f"{name}.npy"))[0] for name in ("action", "region", "rho", "nearest")}


def batch_reports(spec, policy, out, *extra):
    r = rrcf("batch", "--spec", spec, "--policy", policy, "--seeds", "all", "--out", out, "--quiet",
             "--region-output", "list", *extra)
    check(r.returncode == 0, r.stderr)
    reports = {}
    for line in open(os.path.join(out, "summary.jsonl")):
        row = json.loads(line)
        rep = json.load(open(os.path.join(out, "reports", row["id"] + ".json")))
        reports[rep["seed"]["index"]] = rep
    return reports


def index_of(spec, values):
    """A state's index from its values, by the report's own spec section (row-major, last factor fastest)."""
    index = 0
    for f, v in zip(spec["factors"], values):
        if "values" in f:
            size, pos = len(f["values"]), f["values"].index(v)
        else:
            size, pos = f["range"][1] - f["range"][0] + 1, v - f["range"][0]
        index = index * size + pos
    return index


def same_as_explain(a, reports, name):
    """Every state: the atlas' label induces the report's region; rho and the nearest state agree."""
    members = {}
    for s, label in enumerate(a["region"]):
        members.setdefault(label, set()).add(s)
    for s, rep in reports.items():
        region = {index_of(rep["spec"], st) for st in rep["region"]["states"]}
        check(members[a["region"][s]] == region, f"{name}: state {s}: the atlas' region differs from explain's")
        check(a["action"][s] == rep["seed"]["action"], f"{name}: state {s}: action")
        cf = rep["counterfactuals"]
        if cf["status"] == "proven_absent":
            check(a["rho"][s] == -2 and a["nearest"][s] == -1, f"{name}: state {s}: rho {a['rho'][s]}, none expected")
        else:
            check(a["rho"][s] == cf["rho"], f"{name}: state {s}: rho {a['rho'][s]}, explain {cf['rho']}")
            check(a["nearest"][s] == min(m["index"] for m in cf["minimal"]), f"{name}: state {s}: nearest")
    for s in range(len(a["action"])):
        if s not in reports:
            check(a["action"][s] == a["region"][s] == a["rho"][s] == a["nearest"][s] == -1, f"invalid state {s}")


@test
def taxi_atlases_equal_one_explain_per_state():
    for policy in ("policies/taxi-v3/optimal.csv", "policies/taxi-v3/mlp-0.onnx", "policies/taxi-v3/mlp-50.onnx",
                   "policies/taxi-v3/mlp-100.onnx"):
        name = os.path.basename(policy)
        a = atlas(TAXI, policy, os.path.join(TMP, f"atlas-{name}"), "--jobs", "2")
        same_as_explain(a, batch_reports(TAXI, policy, os.path.join(TMP, f"batch-{name}")), name)


@test
def constrained_atlas_equals_explain_ball():
    spec = "configs/taxi-v3-valid.yaml"
    a = atlas(spec, "policies/taxi-v3/optimal.csv", os.path.join(TMP, "atlas-valid"))
    reports = batch_reports(spec, "policies/taxi-v3/optimal.csv", os.path.join(TMP, "batch-valid"), "--cf-search",
                            "ball")
    check(len(reports) < 500, "the constrained spec rules some states out")
    same_as_explain(a, reports, "taxi-v3-valid")


@test
def atlas_files_are_consistent():
    out = os.path.join(TMP, "atlas-files")
    a = atlas(TAXI, "policies/taxi-v3/optimal.csv", out)
    j = json.load(open(os.path.join(out, "atlas.json")))
    check(j["schema"] == "rrcf.atlas/1" and j["states"] == 500 and j["valid_states"] == 500, j["schema"])
    check(j["policy"]["path"] == "policies/taxi-v3/optimal.csv" and len(j["policy"]["sha256"]) == 64, j["policy"])
    check(sum(x["states"] for x in j["actions"]) == 500, j["actions"])
    rows = list(csv.DictReader(open(os.path.join(out, "regions.csv"))))
    check(len(rows) == j["regions"]["count"] == len(set(a["region"])), "region count")
    for label, row in enumerate(rows):
        states = [s for s, r in enumerate(a["region"]) if r == label]
        check(int(row["size"]) == len(states) and int(row["representative_index"]) == states[0], row)
        check(int(row["min_rho"]) == min(a["rho"][s] for s in states), row)
    check(sum(b["regions"] for b in j["regions"]["sizes"]) == len(rows), j["regions"])
    check(sum(h["states"] for h in j["rho"]["histogram"]) + j["rho"]["none"] == 500, j["rho"])
    fragile = j["fragile"]
    check(len(fragile) == 10 and fragile[0]["min_rho"] <= fragile[-1]["min_rho"], fragile[:2])
    check(all((x["min_rho"], x["size"]) <= (y["min_rho"], y["size"]) for x, y in zip(fragile, fragile[1:])),
          "fragile order")
    # byte-stable: a second run writes the same files
    again = os.path.join(TMP, "atlas-again")
    atlas(TAXI, "policies/taxi-v3/optimal.csv", again)
    for name in ("action.npy", "region.npy", "rho.npy", "nearest.npy", "regions.csv", "atlas.json"):
        check(open(os.path.join(out, name), "rb").read() == open(os.path.join(again, name), "rb").read(), name)
    # "DIR/" names DIR: written, then replaced with --overwrite, nothing left beside it
    parent = os.path.join(TMP, "slash")
    os.makedirs(parent)
    for extra in ([], ["--overwrite"]):
        atlas(TAXI, "policies/taxi-v3/optimal.csv", os.path.join(parent, "atlas") + "/", *extra)
        check(os.listdir(parent) == ["atlas"] and len(os.listdir(os.path.join(parent, "atlas"))) == 6,
              (extra, os.listdir(parent)))
    # --render keeps the arrays in memory instead of streaming them: the same bytes
    kept = os.path.join(TMP, "atlas-kept")
    atlas(TAXI, "policies/taxi-v3/optimal.csv", kept, "--render", os.path.join(TMP, "atlas-kept.svg"))
    check(sorted(os.listdir(kept)) == sorted(os.listdir(out)), os.listdir(kept))
    for name in os.listdir(out):
        check(open(os.path.join(out, name), "rb").read() == open(os.path.join(kept, name), "rb").read(), name)


def limited_file_size(limit):
    """For subprocess' preexec_fn: files of at most `limit` bytes (a full disk, as
    write(2) sees it: EFBIG), SIGXFSZ ignored so that the write fails, not the process."""
    def apply():
        import resource
        import signal
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


@test
def a_full_disk_writes_nothing():
    """Each file of the atlas in turn cannot be written whole: one line naming
    --out, exit 2, no DIR and no staging directory beside it. With --render the
    picture, staged first, is what fails (and names itself)."""
    parent = os.path.join(TMP, "full")
    os.makedirs(parent)
    # Taxi-v3's files: action.npy 628 bytes, nearest.npy 1128, rho's scratch 2000 (all three
    # written as the atlas is computed), region.npy, rho.npy and regions.csv under 700, atlas.json
    # about 4800 (written last). Each limit cuts the first of them it is below: action.npy's
    # header and body, nearest.npy, the scratch, atlas.json (the three under 700 are never the
    # first; they are written as atlas.json is). The message names --out whichever it is.
    for limit in (100, 600, 1100, 1500, 4000):
        for extra in ([], ["--render", os.path.join(TMP, f"full-{limit}.svg")]):
            out = os.path.join(parent, "atlas")
            r = subprocess.run([RRCF, "atlas", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", "--out",
                                out, "--quiet", *extra], cwd=SRC, capture_output=True, text=True, timeout=60,
                               preexec_fn=limited_file_size(limit))
            named = extra[1] if extra else out
            check(r.returncode == 2 and r.stderr.startswith(f"rrcf: error: {named}: cannot write: File too large")
                  and len(r.stderr.splitlines()) == 1, (limit, extra, r.returncode, r.stderr))
            check(os.listdir(parent) == [], (limit, extra, os.listdir(parent)))


@test
def bad_atlas_setups_write_nothing():
    out = os.path.join(TMP, "atlas-existing")
    atlas(TAXI, "policies/taxi-v3/optimal.csv", out)
    before = {n: open(os.path.join(out, n), "rb").read() for n in os.listdir(out)}
    huge = os.path.join(TMP, "huge.yaml")
    with open(huge, "w") as f:
        f.write("name: huge\nfactors:\n" + "".join(f"  - {{name: f{i}, kind: numeric, range: [0, 999]}}\n"
                                                    for i in range(4)) + "actions: [a, b]\n")
    for args, fragment in (
        (["--out", out], "already exists (pass --overwrite to replace it"),
        (["--out", os.path.join(TMP, "no", "such", "dir")], "its parent directory does not exist"),
        (["--out", os.path.join(TMP, "file.txt")], "exists and is not a directory"),
        (["--spec", huge, "--out", os.path.join(TMP, "huge")], "an atlas holds at most 4294967295"),
    ):
        open(os.path.join(TMP, "file.txt"), "w").write("x")
        spec = [] if "--spec" in args else ["--spec", TAXI]
        r = rrcf("atlas", *spec, "--policy", "policies/taxi-v3/optimal.csv", *args, "--overwrite"
                 if "file.txt" in args[-1] else "--quiet")
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (args, r.stderr))
    check(not os.path.exists(os.path.join(TMP, "huge")), "a refused atlas left a directory")
    # 2^32 - 1 states fit the arrays but not this machine: one factor cannot be
    # split into slabs, so the transform holds its 20 bytes a state at once.
    physical_mib = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGESIZE") / 2 ** 20
    if physical_mib * 0.8 < 86015:
        big = os.path.join(TMP, "big.yaml")
        with open(big, "w") as f:
            f.write("name: big\nfactors:\n  - {name: f0, kind: numeric, range: [0, 4294967294]}\nactions: [a, b]\n")
        r = rrcf("atlas", "--spec", big, "--policy", "policies/taxi-v3/optimal.csv", "--out", os.path.join(TMP, "big"))
        check(r.returncode == 2 and "--spec: an atlas of 4294967295 states needs 86015 MiB, more than 80% of" in r.stderr
              and len(r.stderr.splitlines()) == 1 and not os.path.exists(os.path.join(TMP, "big")), r.stderr)
    check({n: open(os.path.join(out, n), "rb").read() for n in os.listdir(out)} == before, "the existing atlas changed")
    for args, fragment in ((["--out", out, "--overwrite", "--render", os.path.join(out, "pic.svg")],
                            "is inside --out"),
                           (["--out", os.path.join(TMP, "x1"), "--colour", "region"], "--colour: only says what --render"),
                           (["--out", os.path.join(TMP, "x2"), "--render", os.path.join(TMP, "p.svg"), "--at", "9,0,0,0"],
                            "--at: value 9 is out of domain")):
        r = rrcf("atlas", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", *args)
        check(r.returncode == 2 and fragment in r.stderr, (args, r.stderr))
    r = rrcf("atlas", "--spec", "configs/taxi-v3-valid.yaml", "--policy", "policies/taxi-v3/optimal.csv", "--out",
             os.path.join(TMP, "x3"), "--render", os.path.join(TMP, "p.svg"), "--at", "0,0,R,R")
    check(r.returncode == 2 and "--at: the state" in r.stderr, r.stderr)
    leftovers = [n for n in os.listdir(TMP) if ".rrcf-" in n]
    check(leftovers == [], f"staging directories left: {leftovers}")
    atlas(TAXI, "policies/taxi-v3/mlp-50.onnx", out, "--overwrite")
    check(open(os.path.join(out, "action.npy"), "rb").read() != before["action.npy"], "--overwrite replaced it")


def files_of(d):
    return {n: open(os.path.join(d, n), "rb").read() for n in sorted(os.listdir(d))}


def shards(spec, policy, count, name, *extra):
    dirs = []
    for k in range(count):
        d = os.path.join(TMP, f"{name}-shard-{k}")
        r = rrcf("atlas", "--spec", spec, "--policy", policy, "--shard", f"{k}/{count}", "--out", d, "--quiet", *extra)
        check(r.returncode == 0, r.stderr)
        dirs.append(d)
    return dirs


def merged(spec, dirs, out, *extra):
    r = rrcf("merge", *dirs, "--spec", spec, "--out", out, "--quiet", *extra)
    check(r.returncode == 0, r.stderr)
    return files_of(out)


@test
def atlas_shards_merge_to_the_single_machine_atlas():
    """rrcf atlas --shard K/N on N machines, rrcf merge --spec: the single machine's files byte for byte, for a
    table, a network and a constrained spec, shards given in any order, N from 1 to the state count."""
    cases = ((TAXI, "policies/taxi-v3/optimal.csv", (1, 3, 7)), (TAXI, "policies/taxi-v3/mlp-100.onnx", (4,)),
             ("configs/taxi-v3-valid.yaml", "policies/taxi-v3/mlp-0.onnx", (2, 5)),
             (TAXI, "policies/taxi-v3/optimal.csv", (500,)))
    for spec, policy, counts in cases:
        single = os.path.join(TMP, "single-" + os.path.basename(spec) + os.path.basename(policy))
        if not os.path.exists(single):
            atlas(spec, policy, single)
        for count in counts:
            name = f"{os.path.basename(spec)}-{os.path.basename(policy)}-{count}"
            dirs = shards(spec, policy, count, name)
            sizes = [json.load(open(os.path.join(d, "atlas-shard.json")))["end"] -
                     json.load(open(os.path.join(d, "atlas-shard.json")))["first"] for d in dirs]
            check(sum(sizes) == 500 and max(sizes) - min(sizes) <= 1, sizes)
            out = os.path.join(TMP, f"{name}-merged")
            check(merged(spec, dirs[::-1], out, "--jobs", "2") == files_of(single), (spec, policy, count))
    # --shard auto under a Slurm array of 3 tasks, rerun-safe with --shard-count
    dirs = []
    for task in range(3):
        d = os.path.join(TMP, f"auto-{task}")
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_COUNT="1", SLURM_ARRAY_TASK_MIN=str(task),
                   SLURM_ARRAY_TASK_MAX=str(task))
        r = subprocess.run([RRCF, "atlas", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", "--shard",
                            "auto", "--shard-count", "3", "--out", d], cwd=SRC, env=env, capture_output=True,
                           text=True)
        check(r.returncode == 0, r.stderr)
        dirs.append(d)
    single = os.path.join(TMP, "single-taxi-v3.yamloptimal.csv")
    check(merged(TAXI, dirs, os.path.join(TMP, "auto-merged")) == files_of(single), "--shard auto")


@test
def bad_atlas_shards_are_refused_and_write_nothing():
    table, net = "policies/taxi-v3/optimal.csv", "policies/taxi-v3/mlp-50.onnx"
    good = shards(TAXI, table, 3, "bad-base")
    other_policy = shards(TAXI, net, 3, "bad-net")
    other_count = shards(TAXI, table, 2, "bad-count")
    out = os.path.join(TMP, "bad-merged")

    def damaged(name, edit):
        d = os.path.join(TMP, "bad-" + name)
        subprocess.run(["cp", "-r", good[1], d], check=True)
        edit(d)
        return d

    def flip_byte(d):
        path = os.path.join(d, "action.npy")
        data = bytearray(open(path, "rb").read())
        data[-1] ^= 1
        open(path, "wb").write(bytes(data))

    def edit_json(key, value):
        def edit(d):
            path = os.path.join(d, "atlas-shard.json")
            j = json.load(open(path))
            j[key] = value
            json.dump(j, open(path, "w"))
        return edit

    def resealed(value):
        """An entry of action.npy changed and its sha256 recorded anew: only the reader's own checks can tell."""
        def edit(d):
            import hashlib
            path = os.path.join(d, "action.npy")
            data = bytearray(open(path, "rb").read())
            data[-1] = value
            open(path, "wb").write(bytes(data))
            j = json.load(open(os.path.join(d, "atlas-shard.json")))
            j["files"]["action"]["sha256"] = hashlib.sha256(bytes(data)).hexdigest()
            json.dump(j, open(os.path.join(d, "atlas-shard.json"), "w"))
        return edit

    def truncate(d):
        path = os.path.join(d, "action.npy")
        data = open(path, "rb").read()
        open(path, "wb").write(data[:-3])
    cases = [
        ([good[0], good[2]], "shard 1 of 3 is missing"),
        ([good[0], good[1], good[1], good[2]], "is shard 1, as"),
        ([good[0], other_policy[1], good[2]], "was made with another policy"),
        ([good[0], other_count[1], good[2]], "of 2, "),
        ([good[0], damaged("flipped", flip_byte), good[2]], "its bytes are not the ones atlas-shard.json records"),
        ([good[0], damaged("truncated", truncate), good[2]], "its bytes are not the ones"),
        ([good[0], damaged("no-action", resealed(0xFF)), good[2]], "has no action, yet the spec allows it"),
        ([good[0], damaged("action-9", resealed(9)), good[2]], "is action 9, not one of the spec's"),
        ([good[0], damaged("range", edit_json("first", 0)), good[2]], "the range is not shard 1 of 3"),
        ([good[0], damaged("index", edit_json("shard", {"index": 3, "count": 3})), good[2]], "is no shard"),
        ([good[0], damaged("schema", edit_json("schema", "rrcf.atlas/1")), good[2]], "not an rrcf atlas shard"),
        ([good[0], os.path.join(TMP, "no-such-shard"), good[2]], "no-such-shard"),
    ]
    for dirs, fragment in cases:
        r = rrcf("merge", *dirs, "--spec", TAXI, "--out", out)
        check(r.returncode == 2 and fragment in r.stderr and len(r.stderr.splitlines()) == 1, (fragment, r.stderr))
        check(not os.path.exists(out), f"{fragment}: a refused merge wrote {out}")
    edited = os.path.join(TMP, "edited.csv")  # one path, two versions of the file: two policies
    lines = open(os.path.join(SRC, table)).read().splitlines(keepends=True)
    open(edited, "w").write("".join(lines))
    before_edit = shards(TAXI, edited, 2, "bad-edited")
    open(edited, "w").write("".join(lines[:1] + [lines[1].replace("PICKUP", "SOUTH")] + lines[2:]))
    after_edit = shards(TAXI, edited, 2, "bad-edited-after")
    r = rrcf("merge", before_edit[0], after_edit[1], "--spec", TAXI, "--out", out)
    check(r.returncode == 2 and "was made with another policy" in r.stderr and not os.path.exists(out), r.stderr)
    r = rrcf("merge", *good, "--spec", "configs/taxi-v3-valid.yaml", "--out", out)
    check(r.returncode == 2 and "made with another spec" in r.stderr and not os.path.exists(out), r.stderr)
    r = rrcf("merge", *good, "--out", out)
    check(r.returncode == 2 and "--spec" in r.stderr and not os.path.exists(out), r.stderr)
    batch = os.path.join(TMP, "a-batch")
    r = rrcf("batch", "--spec", TAXI, "--policy", table, "--seeds", "all", "--out", batch, "--quiet",
             "--max-expanded", "1")
    r = rrcf("merge", batch, "--spec", TAXI, "--out", out)
    check(r.returncode == 2 and "--spec: is for atlas shards" in r.stderr, r.stderr)
    for flags, fragment in ((["--render", os.path.join(TMP, "s.svg")], "--render: is not for a shard"),
                            (["--margins"], "--margins: is not for a shard"), (["--shard", "3/3"], "--shard"),
                            (["--shard", "auto"], "--shard: auto found neither")):
        d = os.path.join(TMP, "bad-shard-out")
        r = rrcf("atlas", "--spec", TAXI, "--policy", net, "--out", d, *(["--shard", "0/2"] if "--shard" not in flags
                                                                        else []), *flags)
        check(r.returncode == 2 and fragment in r.stderr and not os.path.exists(d), (flags, r.stderr))
    r = rrcf("atlas", "--spec", TAXI, "--policy", table, "--shard", "1/3", "--out", good[1])
    check(r.returncode == 2 and "already exists" in r.stderr, r.stderr)
    before = files_of(good[1])
    r = rrcf("atlas", "--spec", TAXI, "--policy", table, "--shard", "1/3", "--out", good[1], "--overwrite")
    check(r.returncode == 0 and files_of(good[1]) == before, r.stderr)  # the same shard again, the same bytes
    r = rrcf("atlas", "--spec", TAXI, "--policy", table, "--shard", "1/3", "--out", batch, "--overwrite")
    check(r.returncode == 2 and "is not an atlas rrcf wrote" in r.stderr, r.stderr)
    check([n for n in os.listdir(TMP) if ".rrcf-" in n] == [], "staging directories left")


@test
def atlas_pictures_lay_out_and_colour_every_cell():
    for spec, policy, extra in ((TAXI, "policies/taxi-v3/optimal.csv", []),
                                ("configs/taxi-v3-valid.yaml", "policies/taxi-v3/optimal.csv", ["--at", "0,0,0,1"]),
                                ("configs/minigrid-empty-6x6.yaml", "policies/minigrid-empty-6x6/shortest-path.csv",
                                 ["--at", "x=1,y=1,dir=up,goal_x=4,goal_y=4"])):
        for colour in ("rho", "region"):
            svg = os.path.join(TMP, "atlas.svg")
            r = rrcf("atlas", "--spec", spec, "--policy", policy, "--out", os.path.join(TMP, "pic"), "--overwrite",
                     "--quiet", "--render", svg, "--colour", colour, *extra)
            check(r.returncode == 0, r.stderr)
            text = open(svg).read()
            check(picture_problems(text) == [], (spec, colour, picture_problems(text)))
            check(text.count('class="cell"') + text.count('class="invalid"') > 0, "cells")
            if colour == "region":
                check('class="border"' in text, "region borders")
            # The spec's landmarks on every panel, as the explanation draws them, and the axes' values.
            panels, marks = text.count('class="panel"'), text.count('class="landmark"')
            expected = {TAXI: 4, "configs/taxi-v3-valid.yaml": 4, "configs/minigrid-empty-6x6.yaml": 1}[spec]
            check(marks == panels * expected and text.count('class="tick"') > 0, (spec, panels, marks))
    png = os.path.join(TMP, "atlas.png")
    r = rrcf("atlas", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", "--out", os.path.join(TMP, "pic"),
             "--overwrite", "--quiet", "--render", png)
    w, h, colours = png_pixels(open(png, "rb").read())
    check(r.returncode == 0 and w > 500 and h > 500 and len(colours) > 5, (w, h, len(colours)))
    r = rrcf("atlas", "--spec", TAXI, "--policy", "policies/taxi-v3/optimal.csv", "--out", os.path.join(TMP, "pic2"),
             "--render", os.path.join(TMP, "atlas.gif"))
    check(r.returncode == 2 and "not a picture's" in r.stderr and not os.path.exists(os.path.join(TMP, "pic2")),
          r.stderr)


@conditional
def reference_network_atlases_equal_their_maps():
    ref = os.path.join(shared_dir(SRC), "reference", "taxi-v3")
    for name in ("dqn-0", "dqn-100"):
        net = os.path.join(ref, f"{name}.onnx")
        a = atlas(TAXI, net, os.path.join(TMP, f"ref-{name}"))
        same_as_explain(a, batch_reports(TAXI, net, os.path.join(TMP, f"ref-batch-{name}")), name)


if __name__ == "__main__":
    main(TMP)
