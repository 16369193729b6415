#!/usr/bin/env python3
"""End-to-end tests of the real rrcf binary: reports, golden files, exit codes,
one-line errors, atomic output. Usage: test_cli.py RRCF_BINARY SOURCE_DIR [--only=NAME]
The golden files change only through `make update-golden` (tests/e2e/golden.py)."""
import json
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import golden  # noqa: E402
from harness import check, conditional, main, shared_dir, test  # noqa: E402

RRCF, SRC = sys.argv[1], sys.argv[2]
SPEC = os.path.join(SRC, "configs/taxi-v3.yaml")
OPTIMAL = os.path.join(SRC, "policies/taxi-v3/optimal.csv")


def rrcf(*args, cwd=SRC, stdin=None):
    return subprocess.run([RRCF, *args], cwd=cwd, capture_output=True, text=True, input=stdin, timeout=120)


def explain(*extra):
    return rrcf("explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv", *extra)


def check_error(result, fragment, code=2):
    lines = result.stderr.splitlines()
    check(result.returncode == code, f"exit code {result.returncode} != {code}; stderr: {result.stderr!r}")
    check(len(lines) == 1, f"expected one line on stderr, got {lines!r}")
    check(lines[0].startswith("rrcf: error: "), f"not an rrcf error line: {lines[0]!r}")
    check(fragment in lines[0], f"{fragment!r} not in {lines[0]!r}")
    check(result.stdout == "", f"stdout not empty on error: {result.stdout[:200]!r}")


@test
def golden_json_csv_text():
    for name, content in golden.produce(RRCF, SRC, only=golden.REPORTS):
        with open(os.path.join(SRC, golden.DIR, name)) as f:
            check(f.read() == content, f"{name} differs from the golden file (make update-golden rewrites it)")


@test
def json_report_fields():
    r = explain("--state", "x=0,y=0,P=R,D=Y", "--format", "json")
    rep = json.loads(r.stdout)
    check(rep["schema"] == "rrcf.report/1", "schema")
    check(list(rep)[:4] == ["schema", "tool", "spec", "policy"], "key order")
    check(rep["seed"] == {"state": [0, 0, "R", "Y"], "index": 2, "action": 4, "action_label": "PICKUP",
                          "margin": None, "tied_with": None}, rep["seed"])
    check(rep["mode"] == "exact" and rep["stopped"] is None, "mode")
    check(all(rep["complete"].values()), rep["complete"])
    cf = rep["counterfactuals"]
    check(cf["status"] == "found" and cf["rho"] == 1, cf["status"])
    for c in cf["minimal"]:
        check(c["distance"] == 1 and len(c["changes"]) == 1, c)
    check(rep["region"]["size"] == len(rep["region"]["states"]), "region size")
    check(rep["stats"]["visited"] == rep["region"]["size"] + len(cf["boundary"]), "visited")
    check(len(rep["policy"]["sha256"]) == 64 and rep["policy"]["format"] == "csv", rep["policy"])


@test
def byte_identical_reruns():
    a = explain("--state", "1,1,1,2", "--format", "json").stdout
    b = explain("--state", "1,1,1,2", "--format", "json").stdout
    check(golden.normalized(a) == golden.normalized(b), "two runs differ")


@test
def default_format_is_json_when_piped():
    r = explain("--state", "0,1,2,1")
    json.loads(r.stdout)


@test
def modes_and_budgets():
    rep = json.loads(explain("--state", "1,1,1,2", "--mode", "cutoff").stdout)
    check(rep["mode"] == "cutoff" and rep["counterfactuals"]["rho"] == 1, "cutoff")
    seed = rep["seed"]["state"]

    def taxi_distance(s):  # x, y numeric; P, D categorical
        return abs(s[0] - seed[0]) + abs(s[1] - seed[1]) + (s[2] != seed[2]) + (s[3] != seed[3])
    check(all(taxi_distance(s) <= 1 for s in rep["region"]["states"]), "cutoff region within rho")
    check(rep["region"]["size"] < 180, "cutoff opens less than the exact region")
    rep = json.loads(explain("--state", "1,1,1,2", "--mode", "radius", "--max-distance", "2").stdout)
    check(rep["mode"] == "radius" and rep["limits"]["max_distance"] == 2, "radius")
    rep = json.loads(explain("--state", "1,1,1,2", "--max-expanded", "5").stdout)
    check(rep["stopped"] == "max_expanded" and rep["stats"]["opened"] == 5, rep["stats"])
    check(rep["complete"]["region"] is False, "budget stop keeps region incomplete")
    rep = json.loads(explain("--state", "1,1,1,2", "--max-policy-queries", "3").stdout)
    check(rep["stopped"] == "max_policy_queries" and rep["stats"]["policy_queries"] == 3, rep["stats"])
    rep = json.loads(explain("--state", "1,1,1,2", "--max-depth", "1").stdout)
    check(rep["stopped"] == "max_depth", rep["stopped"])


@test
def policy_formats_agree():
    """The shipped CSV, re-expressed as a YAML map, a JSON map and an NPY array, gives the same report."""
    rows = open(OPTIMAL).read().split("\n")[1:]
    acts = ["SOUTH", "NORTH", "EAST", "WEST", "PICKUP", "DROPOFF"]
    table = [acts.index(r.split(",")[4]) for r in rows if r]
    with tempfile.TemporaryDirectory() as d:
        with open(f"{d}/p.yaml", "w") as f:
            f.write("".join(f"{i}: {a}\n" for i, a in enumerate(table)))
        with open(f"{d}/p.json", "w") as f:
            json.dump({str(i): a for i, a in enumerate(table)}, f)
        header = "{'descr': '|u1', 'fortran_order': False, 'shape': (500,), }"
        header += " " * (63 - (10 + len(header)) % 64) + "\n"
        with open(f"{d}/p.npy", "wb") as f:
            f.write(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + bytes(table))
        base = json.loads(explain("--state", "0,1,2,1").stdout)
        for ext in ("yaml", "json", "npy"):
            r = rrcf("explain", "--spec", SPEC, "--policy", f"{d}/p.{ext}", "--state", "0,1,2,1", "--format", "json")
            rep = json.loads(r.stdout)
            check(rep["policy"]["format"] == ext, ext)
            for key in ("seed", "region", "counterfactuals", "complete"):
                check(rep[key] == base[key], f"{ext}: {key} differs")


@test
def output_file_atomic_and_refuses_overwrite():
    with tempfile.TemporaryDirectory() as d:
        out = f"{d}/r.json"
        r = explain("--state", "0,1,2,1", "--output", out)
        check(r.returncode == 0 and r.stdout == "", r.stderr)
        json.load(open(out))
        before = open(out).read()
        check_error(explain("--state", "0,0,0,2", "--output", out), "already exists (pass --overwrite")
        check(open(out).read() == before, "refused output was modified")
        r = explain("--state", "0,0,0,2", "--output", out, "--overwrite")
        check(r.returncode == 0 and open(out).read() != before, "overwrite")
        check(sorted(os.listdir(d)) == ["r.json"], f"leftover files: {os.listdir(d)}")
        r = explain("--state", "0,0,0,2", "--output", f"{d}/r.csv")
        check(open(f"{d}/r.csv").readline().startswith("role,index,distance"), "csv from extension")
        check_error(explain("--state", "0,0,0,2", "--output", d), "is a directory")
        check_error(explain("--state", "0,0,0,2", "--output", f"{d}/no/such/dir/r.json"), "cannot write")
        check(sorted(os.listdir(d)) == ["r.csv", "r.json"], f"leftover files: {os.listdir(d)}")


@test
def bad_inputs_one_line_exit_2():
    with tempfile.TemporaryDirectory() as d:
        bad_spec = f"{d}/bad.yaml"
        open(bad_spec, "w").write("name: t\nfactors:\n  - {name: x, kind: numeric, range: [3, 1]}\nactions: [a]\n")
        cases = [
            (explain("--state", "0,1,2"), "--state: state has 3 values, the spec has 4 factors"),
            (explain("--state", "9,1,2,1"), "value 9 is out of domain for factor 'x'"),
            (explain("--state", "0,1,Q,1"), "'Q' is not a value of factor 'P'"),
            (explain("--state", "x=0,y=1,P=Y,E=G"), "unknown factor 'E'"),
            (rrcf("explain", "--spec", "nope.yaml", "--policy", OPTIMAL, "--state", "0,0,0,0"), "nope.yaml: no such file"),
            (rrcf("explain", "--spec", bad_spec, "--policy", OPTIMAL, "--state", "0"), "bad.yaml:3: factor 'x' range [3, 1]"),
            (rrcf("explain", "--spec", SPEC, "--policy", "nope.csv", "--state", "0,0,0,0"), "nope.csv: no such file"),
            (rrcf("explain", "--spec", SPEC, "--policy", bad_spec, "--state", "0,0,0,0"), "bad.yaml:1: a state index key must be an integer"),
            (rrcf("explain", "--spec", SPEC, "--policy", SPEC, "--policy-format", "pickle", "--state", "0,0,0,0"),
             "unknown policy format 'pickle'"),
            (explain("--state", "0,1,2,1", "--mode", "fast"), "--mode: unknown mode 'fast'"),
            (explain("--state", "0,1,2,1", "--mode", "radius"), "radius mode needs --max-distance"),
            (explain("--state", "0,1,2,1", "--format", "xml"), "--format: unknown format 'xml'"),
            (explain("--state", "0,1,2,1", "--max-expanded", "0"), "--max-expanded: must be at least 1"),
            (explain("--state", "0,1,2,1", "--max-depth", "-1"), "command line"),
            (explain("--state", "0,1,2,1", "--frobnicate"), "command line"),
            (rrcf("explain", "--spec", SPEC), "command line"),
            (rrcf(), "command line"),
        ]
        open(f"{d}/partial.csv", "w").write("x,y,P,D,action\n0,1,Y,G,SOUTH\n")
        cases.append((rrcf("explain", "--spec", SPEC, "--policy", f"{d}/partial.csv", "--state", "0,1,2,1"),
                      "is not in the table"))
        for result, fragment in cases:
            check_error(result, fragment)


@conditional
def reference_map_through_the_cli():
    path = os.path.join(shared_dir(SRC), "reference/taxi-v3/dqn-100.state_action_mapping.yaml")
    r = rrcf("explain", "--spec", SPEC, "--policy", path, "--state", "0,0,0,2", "--format", "json")
    rep = json.loads(r.stdout)
    check(rep["seed"]["action_label"] == "PICKUP" and rep["region"]["size"] == 3, rep["seed"])
    check(rep["stats"]["visited"] == 22 and len(rep["counterfactuals"]["minimal"]) == 7, rep["stats"])


def content(report):
    """A report without the parts that name the policy or time the run, or that only a network has (the margin)."""
    rep = json.loads(report)
    rep.pop("policy")
    rep.pop("stats")
    rep["seed"] = {k: v for k, v in rep["seed"].items() if k not in ("margin", "tied_with")}
    return rep


@test
def onnx_policies_match_tables():
    base = content(explain("--state", "0,1,2,1").stdout)
    for extra in ([], ["--batch-size", "1"], ["--batch-size", "7", "--materialize", "never"],
                  ["--batch-size", "4096", "--materialize", "always"],
                  # two jobs: layers opened in parallel on two network instances; eight: as many as cores
                  ["--batch-size", "7", "--materialize", "never", "--jobs", "2"],
                  ["--batch-size", "16", "--materialize", "always", "--jobs", "8"]):
        r = rrcf("explain", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-100.onnx", "--state", "0,1,2,1",
                 "--format", "json", *extra)
        check(r.returncode == 0, r.stderr)
        check(content(r.stdout) == base, f"mlp-100 {extra} differs from optimal.csv")
        check("Warning" not in r.stderr, f"mlp-100 {extra} warned: {r.stderr}")  # oneTBB's, for more jobs than cores


@conditional
def reference_networks_match_their_maps():
    shared = os.path.join(shared_dir(SRC), "reference/taxi-v3")
    for model in ("dqn-0", "dqn-100"):
        for seed in ("0,0,0,2", "0,1,2,1", "1,1,1,2"):
            a = rrcf("explain", "--spec", SPEC, "--policy", f"{shared}/{model}.onnx", "--state", seed, "--format", "json")
            b = rrcf("explain", "--spec", SPEC, "--policy", f"{shared}/{model}.state_action_mapping.yaml", "--state", seed,
                     "--format", "json")
            check(a.returncode == 0, a.stderr)
            check(content(a.stdout) == content(b.stdout), f"{model} {seed}: ONNX and map reports differ")


@test
def check_command():
    r = rrcf("check", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-50.onnx")
    check(r.returncode == 0, r.stderr)
    for fragment in ("500 states", "encoding one_hot_index: 500 values per state", "input  obs float32 [N,500]",
                     "output logits float32 [N,6]", "actions over all 500 states"):
        check(fragment in r.stdout, f"{fragment!r} not in check output")
    r = rrcf("check", "--spec", SPEC, "--policy", OPTIMAL)
    check(r.returncode == 0 and re.search(r"^  PICKUP +16$", r.stdout, re.M), r.stdout)
    fx = "tests/fixtures/onnx"
    check_error(rrcf("check", "--spec", f"{fx}/failing.yaml", "--policy", f"{fx}/wide.onnx"),
                "has 6 values per state, the spec declares 4 actions")


@test
def onnx_errors_one_line_exit_2():
    fx = "tests/fixtures/onnx"
    with tempfile.TemporaryDirectory() as d:
        open(f"{d}/empty.onnx", "wb").close()
        open(f"{d}/trunc.onnx", "wb").write(open(f"{SRC}/{fx}/factors.onnx", "rb").read()[:100])
        open(f"{d}/text.onnx", "w").write("not a network\n")
        cases = [
            (f"{fx}/failing.yaml", f"{fx}/nan.onnx", "is NaN"),
            (f"{fx}/failing.yaml", f"{fx}/wide.onnx", "output 'q' has 6 values per state, the spec declares 4 actions"),
            (f"{fx}/failing.yaml", f"{fx}/unsupported.onnx", "does not support operator com.example.FrobnicateOp"),
            (f"{fx}/failing.yaml", f"{fx}/threed.onnx", "has shape [N,2,2]"),
            (f"{fx}/factors.yaml", f"{fx}/one_hot_index.onnx", "takes 48 values per state, the factors encoding gives 3"),
            (f"{fx}/factors.yaml", f"{d}/empty.onnx", "the ONNX file is empty"),
            (f"{fx}/factors.yaml", f"{d}/trunc.onnx", "not an ONNX model"),
            (f"{fx}/factors.yaml", f"{d}/text.onnx", "not an ONNX model"),
            (f"{fx}/factors.yaml", f"{d}/missing.onnx", "no such file"),
        ]
        for spec, model, fragment in cases:
            check_error(rrcf("explain", "--spec", spec, "--policy", model, "--state", "0,r,1"), fragment)
        check_error(rrcf("explain", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-0.onnx", "--state", "0,1,2,1",
                         "--encoding", "pixels"), "--encoding: unknown encoding 'pixels'")
        check_error(rrcf("explain", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-0.onnx", "--state", "0,1,2,1",
                         "--encoding", "factors"), "takes 500 values per state, the factors encoding gives 4")
        check_error(rrcf("explain", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-0.onnx", "--state", "0,1,2,1",
                         "--materialize", "sometimes"), "--materialize: unknown value 'sometimes'")
        check_error(rrcf("explain", "--spec", SPEC, "--policy", "policies/taxi-v3/mlp-0.onnx", "--state", "0,1,2,1",
                         "--batch-size", "0"), "--batch-size: must be at least 1")


@test
def region_mask_bytes_are_the_region():
    with tempfile.TemporaryDirectory() as d:
        r = explain("--state", "0,1,2,1", "--region-output", "mask", "--output", f"{d}/r.json")
        check(r.returncode == 0, r.stderr)
        rep = json.load(open(f"{d}/r.json"))
        check(rep["region"]["states"] is None and f"region mask in {d}/r.region.npy" in rep["notes"], rep["notes"])
        data = open(f"{d}/r.region.npy", "rb").read()
        check(data[:8] == b"\x93NUMPY\x01\x00", "magic and version 1.0")
        header_len = int.from_bytes(data[8:10], "little")
        header = data[10:10 + header_len].decode()
        check((10 + header_len) % 64 == 0 and header.endswith("\n"), "header padded to 64 bytes")
        check("'descr': '|u1'" in header and "'fortran_order': False" in header and "'shape': (500,)" in header, header)
        mask = data[10 + header_len:]
        check(len(mask) == 500 and set(mask) <= {0, 1}, f"{len(mask)} bytes")
        listed = json.loads(explain("--state", "0,1,2,1", "--format", "json").stdout)
        index = {tuple(c["state"]): c["index"] for c in listed["counterfactuals"]["boundary"]}
        check(sum(mask) == listed["region"]["size"] == 180, f"{sum(mask)} ones")
        check(all(mask[i] == 0 for i in index.values()), "a boundary state is marked")
        check(mask[listed["seed"]["index"]] == 1, "the seed is not marked")
        r = explain("--state", "0,1,2,1", "--region-output", "mask", "--output", f"{d}/r.json")
        check(r.returncode == 2 and "already exists" in r.stderr, r.stderr)


@test
def version_and_help():
    check(rrcf("--version").stdout.startswith("rrcf "), "version")
    r = rrcf("explain", "--help")
    check(r.returncode == 0 and "--max-policy-queries" in r.stdout, "help")
    r = rrcf("help")
    for command in ("explain", "batch", "check", "render", "verify", "diff", "merge", "help"):
        check(f"\n  {command} " in r.stdout, f"rrcf help does not list {command}: {r.stdout}")
    r = rrcf("help", "verify")
    check(r.returncode == 0 and "Usage: rrcf verify" in r.stdout and "--policy" in r.stdout, r.stdout)
    check_error(rrcf("help", "explian"), "unknown command 'explian' (did you mean 'explain'?")


NETWORK = os.path.join(SRC, "policies/taxi-v3/mlp-100.onnx")


def libraries_started(*args):
    """The shared objects whose initializers ran (LD_DEBUG=libs), after a successful run."""
    r = subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, LD_DEBUG="libs"))
    check(r.returncode == 0, f"rrcf {' '.join(args)}: exit {r.returncode}: {r.stderr[-2000:]}")
    return re.findall(r"calling init: (\S+)", r.stderr)


@test
def a_start_loads_no_opencv_nor_librsvg():
    """ONNX and PNG are modules loaded on first use (src/util/plugin.hpp): a table
    explain starts neither OpenCV nor librsvg; a network starts a module (loaded
    by its descriptor, /proc/self/fd/N) and OpenCV, a PNG a module and librsvg."""
    heavy = ("libopencv", "librsvg", "libcairo", "/proc/self/fd/")
    for args in (("--version",), ("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1")):
        started = libraries_started(*args)
        check(started and not [p for p in started if any(h in p for h in heavy)],
              f"rrcf {args[0]} started {started}")
    started = libraries_started("explain", "--spec", SPEC, "--policy", NETWORK, "--state", "0,1,2,1")
    check(any(p.startswith("/proc/self/fd/") for p in started) and any("libopencv_dnn" in p for p in started),
          f"a network started {started}")
    with tempfile.TemporaryDirectory() as d:
        with open(f"{d}/r.json", "w") as f:
            f.write(explain("--state", "0,1,2,1", "--format", "json").stdout)
        started = libraries_started("render", "--spec", SPEC, f"{d}/r.json", "-o", f"{d}/r.png")
        check(any(p.startswith("/proc/self/fd/") for p in started) and any("librsvg" in p for p in started),
              f"a PNG started {started}")


def stub_module(path, header=None, marker=None):
    """A shared object at `path`: rrcf_png_api returning {version, build, size} when
    `header` is given, and a constructor that creates `marker` when it is."""
    code = ""
    if marker:
        code += ('#include <stdio.h>\n__attribute__((constructor)) static void loaded(void) '
                 f'{{ fclose(fopen("{marker}", "w")); }}\n')
    if header:
        version, build, size = header
        code += ('struct h { const char* v; const char* b; unsigned long n; };\n'
                 f'static const struct h api = {{"{version}", "{build}", {size}}};\n'
                 'const void* rrcf_png_api(void) { return &api; }\n')
    with open(path + ".c", "w") as f:
        f.write(code or "int nothing;\n")
    subprocess.run(["cc", "-shared", "-fPIC", "-o", path, path + ".c"], check=True)
    os.remove(path + ".c")


@test
def a_binary_without_its_modules_says_so():
    """The binary looks for lib/rrcf/ beside it and one directory up; missing, broken,
    foreign or unsafe modules are one-line errors, checked before any is loaded, and
    nothing is written."""
    modules = os.path.join(os.path.dirname(os.path.abspath(RRCF)), "lib", "rrcf")
    version = rrcf("--version").stdout.split()[1]
    with tempfile.TemporaryDirectory() as d:
        os.makedirs(f"{d}/bin")
        binary = f"{d}/bin/rrcf"
        subprocess.run(["cp", RRCF, binary], check=True)
        with open(f"{d}/r.json", "w") as f:
            f.write(explain("--state", "0,1,2,1", "--format", "json").stdout)

        def run(*args):
            return subprocess.run([binary, *args], cwd=SRC, capture_output=True, text=True, timeout=120)
        network = ("explain", "--spec", SPEC, "--policy", NETWORK, "--state", "0,1,2,1", "--format", "text")
        png = ("render", "--spec", SPEC, f"{d}/r.json", "-o", f"{d}/r.png")
        r = run("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--format", "text")
        check(r.returncode == 0 and r.stdout.startswith("SOUTH at "), f"a table needs no module: {r.stderr}")
        check_error(run(*network), f"{d}/bin/lib/rrcf/rrcf-onnx.so: not found, nor {d}/lib/rrcf/rrcf-onnx.so")
        check_error(run(*png), "rrcf-png.so: not found")
        # Before the work: the module is loaded as the picture's name is checked.
        check_error(run("atlas", "--spec", SPEC, "--policy", OPTIMAL, "--out", f"{d}/atlas", "--render", f"{d}/a.png"),
                    "rrcf-png.so: not found")
        check_error(run("explain", "--spec", SPEC, "--policy", OPTIMAL, "--state", "0,1,2,1", "--render", f"{d}/e.png"),
                    "rrcf-png.so: not found")
        check(not [f for f in os.listdir(d) if f not in ("bin", "r.json")], f"written: {os.listdir(d)}")
        os.makedirs(f"{d}/lib/rrcf")
        onnx, module = f"{d}/lib/rrcf/rrcf-onnx.so", f"{d}/lib/rrcf/rrcf-png.so"
        with open(onnx, "w") as f:
            f.write("not a shared object\n")
        check_error(run(*network), f"{onnx}: is damaged: shorter than an ELF header")
        os.mkfifo(module)  # opened without waiting for a writer
        check_error(run(*png), f"{module}: is not a regular file")
        os.remove(module)
        marker = f"{d}/loaded"
        for header, message in (
                (None, "is not rrcf's module: it has no rrcf_png_api"),
                (("0.0.0-other", "x", 24), f"comes from rrcf 0.0.0-other, the binary is rrcf {version}"),
                ((version, "0000000000000000", 24), f"comes from another build of rrcf {version}")):
            stub_module(module, header, marker)
            check_error(run(*png), f"{module}: {message}")
            check(os.path.exists(marker), f"the stub was not loaded: the test proves nothing ({message})")
            os.remove(marker)
        # Writable by everyone, the module or its directory: refused before it is loaded.
        for path, which in ((module, "this module"), (f"{d}/lib/rrcf", "its directory rrcf"),
                            (f"{d}/lib", "its directory lib")):
            mode = os.stat(path).st_mode
            os.chmod(path, mode | 0o002)
            check_error(run(*png), f"{module}: {which} is writable by everyone: rrcf does not load it")
            check(not os.path.exists(marker), f"a world-writable {which} was loaded")
            os.chmod(path, mode)
        # Owned by another user (only root can give a file away: CI runs as root).
        if os.geteuid() == 0:
            os.chown(module, 12345, -1)
            check_error(run(*png), f"{module}: this module is owned by a user other than root and rrcf's owner")
            check(not os.path.exists(marker), "a module of another user was loaded")
            os.chown(module, 0, -1)
        check(not os.path.exists(f"{d}/r.png"), "a PNG was written without its module")
        # The build's own modules, one directory up from the binary.
        for name in ("rrcf-onnx.so", "rrcf-png.so"):
            subprocess.run(["cp", os.path.join(modules, name), f"{d}/lib/rrcf/{name}"], check=True)
        r = run(*network)
        check(r.returncode == 0 and r.stdout.startswith("SOUTH at "), f"with its modules: {r.stderr}")
        r = run(*png)
        check(r.returncode == 0 and open(f"{d}/r.png", "rb").read(8) == b"\x89PNG\r\n\x1a\n", r.stderr)
        # Both modules in one process: a network explained and drawn as PNG (the second
        # module once got the first's /proc/self/fd/N name and was taken for it).
        for both in (network + ("-o", f"{d}/n.txt", "--render", f"{d}/n.png"),
                     ("render", "--spec", SPEC, f"{d}/r.json", "-o", f"{d}/n2.png", "--policy", NETWORK),
                     ("atlas", "--spec", SPEC, "--policy", NETWORK, "--out", f"{d}/n-atlas", "--render", f"{d}/n3.png")):
            r = run(*both)
            check(r.returncode == 0, f"ONNX and PNG in one process: {both[0]}: {r.stderr}")
        for png_file in ("n.png", "n2.png", "n3.png"):
            check(open(f"{d}/{png_file}", "rb").read(8) == b"\x89PNG\r\n\x1a\n", f"{png_file} is no PNG")
        # A truncated module (a half-copied install) is refused before it is mapped (it was SIGBUS).
        whole = open(onnx, "rb").read()
        for cut in (len(whole) // 2, len(whole) - 1, 4096):
            open(onnx, "wb").write(whole[:cut])
            r = run(*network)
            check(r.returncode == 2 and f"{onnx}: is damaged: " in r.stderr and len(r.stderr.splitlines()) == 1,
                  f"a module cut at {cut} bytes: exit {r.returncode}: {r.stderr}")
        open(onnx, "wb").write(whole)


@test
def command_line_mistakes_are_named():
    check_error(rrcf("explian"), "command line: unknown command 'explian' (did you mean 'explain'?")
    check_error(explain("--state", "0,0,0,0", "--polcy", "x"),
                "command line: unknown option '--polcy' for explain (did you mean '--policy'? see rrcf explain --help)")
    check_error(rrcf("explain", "--spec", SPEC), "command line: explain needs --policy and --state (see rrcf explain --help)")
    check_error(rrcf("verify"), "command line: verify needs report, --spec and --policy")
    check_error(rrcf(), "command line: a command is needed (commands: explain, batch,")
    check_error(explain("--state", "0,0,0,0", "--mode", "exct"), "--mode: unknown mode 'exct' (did you mean 'exact'?")


LABEL_SPEC = """name: labels
factors:
  - {name: x, kind: numeric, range: [-2, 2]}
  - {name: c, kind: categorical, values: ["a,b", "=HYPERLINK(1)", "say \\"hi\\"", "two\\nlines"]}
actions: ["go,left", "@SUM(1)"]
"""


def label_space(d):
    spec = os.path.join(d, "labels.yaml")
    open(spec, "w").write(LABEL_SPEC)
    table = os.path.join(d, "labels.json")  # action 1 where x >= 1
    json.dump({str(i): int(i // 4 >= 3) for i in range(20)}, open(table, "w"))
    return spec, table


@test
def csv_reports_are_quoted_and_neutralised():
    """Labels holding commas, quotes and line breaks keep every row at the
    header's width (RFC 4180); labels a spreadsheet would run as formulas get a
    leading ', negative numbers do not."""
    import csv
    import io
    with tempfile.TemporaryDirectory() as d:
        spec, table = label_space(d)
        r = rrcf("explain", "--spec", spec, "--policy", table, "--state=-2,3", "--format", "csv")
        check(r.returncode == 0, r.stderr)
        rows = list(csv.reader(io.StringIO(r.stdout)))
        check({len(row) for row in rows} == {7}, f"row widths {sorted({len(row) for row in rows})}")
        cells = {c for row in rows for c in row}
        check({"go,left", "a,b", 'say "hi"', "two\nlines", "'@SUM(1)", "'=HYPERLINK(1)", "-2"} <= cells, cells)
        check(not [c for c in cells if c[:1] in "=+@" or (c[:1] == "-" and not re.fullmatch(r"-\d+", c))],
              "a formula-like cell was written as is")
        seeds = os.path.join(d, "seeds.txt")
        # labels holding ',' and '=' name their values in a seed list too
        open(seeds, "w").write('{"id": "s", "x": -2, "c": "=HYPERLINK(1)"}\n[-1, "a,b"]\n')
        out = os.path.join(d, "out")
        r = rrcf("batch", "--spec", spec, "--policy", table, "--seeds", seeds, "--out", out)
        check(r.returncode == 0, r.stderr)
        rows = list(csv.reader(open(os.path.join(out, "summary.csv"), newline="")))
        check(len(rows) == 3 and len({len(row) for row in rows}) == 1, f"summary rows {rows}")
        row = dict(zip(rows[0], rows[1]))
        check(row["action"] == "go,left" and row["state"] == "'-2,=HYPERLINK(1)" and row["status"] == "ok", row)
        row = dict(zip(rows[0], rows[2]))
        check(row["state"] == "'-1,a,b" and row["status"] == "ok", row)


@test
def a_byte_order_mark_starts_a_csv_table_or_seed_list():
    bom = b"\xef\xbb\xbf"
    with tempfile.TemporaryDirectory() as d:
        table = os.path.join(d, "t.csv")
        open(table, "wb").write(bom + open(OPTIMAL, "rb").read())
        r = rrcf("explain", "--spec", SPEC, "--policy", table, "--state", "0,1,2,1", "--format", "json")
        check(r.returncode == 0, r.stderr)
        seeds = os.path.join(d, "s.csv")
        open(seeds, "wb").write(bom + b"id,x,y,P,D\nfirst,0,1,Y,G\n")
        r = rrcf("batch", "--spec", SPEC, "--policy", OPTIMAL, "--seeds", seeds, "--out", os.path.join(d, "out"))
        check(r.returncode == 0, r.stderr)
        check(os.path.exists(os.path.join(d, "out", "reports", "first.json")), os.listdir(os.path.join(d, "out")))



@test
def engines_give_one_report():
    """--engine queue and fill (one and two threads) write the same report, counts included."""
    def report(state, engine, jobs, *extra):
        r = explain("--state", state, "--format", "json", "--region-output", "list", "--engine", engine,
                    "--jobs", str(jobs), *extra)
        check(r.returncode == 0, r.stderr)
        rep = json.loads(r.stdout)
        def untimed(d):  # stats and the metric walk's stats, without their seconds
            return {k: untimed(v) if isinstance(v, dict) else v for k, v in d.items() if not k.endswith("_s")}
        rep["stats"] = untimed(rep["stats"])
        return rep
    for state in ("0,1,2,1", "0,0,0,2", "4,4,4,3", "2,2,1,0"):
        for extra in ((), ("--cf-search", "ball"), ("--target", "PICKUP")):
            queue = report(state, "queue", 1, *extra)
            for jobs in (1, 2):
                check(report(state, "fill", jobs, *extra) == queue, f"fill --jobs {jobs} differs at {state} {extra}")
    check_error(explain("--state", "0,1,2,1", "--engine", "fill", "--mode", "cutoff"),
                "fill cannot answer with a mode other than exact")

if __name__ == "__main__":
    main()
