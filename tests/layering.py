#!/usr/bin/env python3
"""The layers' dependencies point one way (docs/design.md): every #include of
src/, include/rrcf/ and apps/ is checked against the layer it is in. A header
of a higher layer, or a package a layer must not use (YAML, ONNX, files in the
search core), fails the test with the file and line.
Usage: layering.py SOURCE_DIR"""
import glob
import os
import re
import sys
import tempfile

SRC = sys.argv[1]

# Public headers by layer.
HEADERS = {
    "core": "space box state_set state_array policy state_filter search names atlas",
    "util": "error output spelling version",
    "spec": "spec state validity observation render_layout",
    "policy": "policy_file policy_options cached_policy inference network check decision_margin clear_winner",
    "report": "report report_reader region_output atlas_files atlas_shard comparison",
    "render": "render",
    "batch": "batch seeds diff checkpoint batch_status atlas_merge",
    "verify": "verify",
}
LAYER_OF_HEADER = {f"rrcf/{h}.hpp": layer for layer, hs in HEADERS.items() for h in hs.split()}

# What each layer may include: layers (public headers and private src/<layer>/), and packages.
BELOW = {
    "core": {"core"},
    "util": {"util"},
    "spec": {"core", "util", "spec"},
    "policy": {"core", "util", "spec", "policy"},
    "report": {"core", "util", "spec", "policy", "report"},
    "render": {"core", "util", "spec", "policy", "report", "render"},
    "batch": {"core", "util", "spec", "policy", "report", "render", "batch"},
    "verify": {"core", "util", "spec", "policy", "report", "verify"},
    "apps": set(HEADERS),
}
PACKAGES = {
    "core": {"tbb"},
    "util": {"openssl", "nlohmann"},
    "spec": {"yaml-cpp", "muParser", "tbb"},
    "policy": {"yaml-cpp", "opencv2", "nlohmann", "tbb"},
    "report": {"nlohmann"},
    "render": {"librsvg", "cairo"},
    "batch": {"nlohmann", "spdlog", "tbb"},
    "verify": set(),
    "apps": {"CLI", "spdlog"},
}
# Packages only a backend built as a module may use (src/util/plugin.hpp): the
# binary must not link them, so they stay in these folders.
MODULE_PACKAGES = {"opencv2": "src/policy/onnx/", "librsvg": "src/render/png/",
                   "cairo": "src/render/png/"}
KNOWN_PACKAGES = {"tbb", "openssl", "yaml-cpp", "muParser", "opencv2", "nlohmann", "spdlog", "CLI", "catch2",
                  "librsvg", "cairo"}
# System headers of files, processes, signals and modules: only the layers that
# do such things may include them. The core (and the spec and verify layers)
# compute on memory only: a file or process header there is a design error
# even when nothing of it is called yet. unistd.h and sys/mman.h serve the
# core's anonymous memory pages (rrcf/state_array.hpp) and nothing else there.
SYSTEM_HEADERS = {"fstream", "filesystem", "cstdio", "stdio.h", "iostream", "fcntl.h", "sys/stat.h", "unistd.h",
                  "sys/mman.h", "dlfcn.h", "sys/wait.h", "spawn.h", "csignal", "signal.h", "sys/socket.h"}
SYSTEM_ALLOWED = {
    "core": set(),
    "spec": set(),
    "verify": set(),
    "util": SYSTEM_HEADERS,
    "policy": {"fstream", "filesystem", "csignal", "cstdio"},
    "report": {"filesystem", "fcntl.h", "sys/stat.h", "unistd.h", "cstdio"},
    "render": {"filesystem", "cstdio"},
    "batch": {"filesystem", "iostream", "fcntl.h", "sys/stat.h", "unistd.h", "cstdio"},
    "apps": SYSTEM_HEADERS,
}
SYSTEM_EXCEPTIONS = {("include/rrcf/state_array.hpp", "unistd.h"), ("include/rrcf/state_array.hpp", "sys/mman.h")}
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def layer_of(path):
    rel = os.path.relpath(path, SRC)
    parts = rel.split(os.sep)
    if parts[0] == "apps":
        return "apps"
    if parts[0] == "src":
        return parts[1]
    return LAYER_OF_HEADER.get("rrcf/" + parts[-1])


def problems_of(path):
    layer = layer_of(path)
    if layer is None:
        return [f"{path}: a public header in no layer (add it to tests/layering.py and docs/design.md)"]
    out = []
    for n, line in enumerate(open(path, encoding="utf-8"), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        kind, name = m.groups()
        if kind == '"' and name.startswith("rrcf/"):
            target = LAYER_OF_HEADER.get(name)
            if target is None:
                out.append(f"{path}:{n}: {name} is in no layer")
            elif target not in BELOW[layer]:
                out.append(f"{path}:{n}: the {layer} layer includes {name} of the {target} layer above it")
        elif kind == '"' and "/" in name and layer != "apps":
            target = name.split("/")[0]
            if target not in BELOW[layer]:
                out.append(f"{path}:{n}: the {layer} layer includes {name}, private to {target}")
        elif kind == "<" and name in SYSTEM_HEADERS:
            rel = os.path.relpath(path, SRC)
            if name not in SYSTEM_ALLOWED[layer] and (rel, name) not in SYSTEM_EXCEPTIONS:
                out.append(f"{path}:{n}: the {layer} layer must not include <{name}> (files, processes, signals or "
                           "modules are not its work)")
        elif kind == "<":
            package = name.split("/")[0].split(".")[0]
            if package in KNOWN_PACKAGES and package not in PACKAGES[layer]:
                out.append(f"{path}:{n}: the {layer} layer must not use {package} ({name})")
            elif package in MODULE_PACKAGES and not os.path.relpath(path, SRC).startswith(MODULE_PACKAGES[package]):
                out.append(f"{path}:{n}: {package} is for the module in {MODULE_PACKAGES[package]} only ({name})")
    return out


# Violations planted in a scratch tree, each of which the check must report: a
# check that passes everything would pass the real tree too.
PLANTED = [
    ("src/core/planted.cpp", "#include <fstream>", "the core layer must not include <fstream>"),
    ("src/core/planted.cpp", "#include <unistd.h>", "the core layer must not include <unistd.h>"),
    ("src/spec/planted.cpp", "#include <dlfcn.h>", "the spec layer must not include <dlfcn.h>"),
    ("src/core/planted.cpp", '#include "rrcf/spec.hpp"', "of the spec layer above it"),
    ("src/core/planted.cpp", "#include <yaml-cpp/yaml.h>", "the core layer must not use yaml-cpp"),
    ("src/report/planted.cpp", '#include "policy/table.hpp"', None),  # allowed: the policy layer is below
]


def planted_problems():
    """The planted violations the check missed (and allowed includes it refused)."""
    global SRC
    missed = []
    real = SRC
    with tempfile.TemporaryDirectory() as tree:
        SRC = tree
        try:
            for rel, line, expected in PLANTED:
                path = os.path.join(tree, rel)
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "w") as f:
                    f.write(line + "\n")
                found = problems_of(path)
                if expected is None and found:
                    missed.append(f"{rel}: '{line}' is allowed, yet refused: {found}")
                elif expected is not None and not any(expected in p for p in found):
                    missed.append(f"{rel}: '{line}' planted, not reported")
        finally:
            SRC = real
    return missed


def main():
    files = [f for pattern in ("src/**/*.[ch]pp", "include/rrcf/*.hpp", "apps/**/*.[ch]pp")
             for f in glob.glob(os.path.join(SRC, pattern), recursive=True)]
    problems = [p for f in sorted(files) for p in problems_of(f)]
    problems += [f"the check itself: {m}" for m in planted_problems()]
    for p in problems:
        print("FAIL", p)
    print(f"{len(files)} files checked, {len(problems)} problems")
    sys.exit(1 if problems or len(files) < 50 else 0)


if __name__ == "__main__":
    main()
