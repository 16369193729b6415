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

SRC = sys.argv[1]

# Public headers by layer.
HEADERS = {
    "core": "space state_set state_array policy state_filter search names atlas",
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
MODULE_PACKAGES = {"opencv2": "src/policy/onnx/", "librsvg": "src/render/png/", "cairo": "src/render/png/"}
KNOWN_PACKAGES = {"tbb", "openssl", "yaml-cpp", "muParser", "opencv2", "nlohmann", "spdlog", "CLI", "catch2", "librsvg",
                  "cairo"}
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
        elif kind == "<":
            package = name.split("/")[0].split(".")[0]
            if package in KNOWN_PACKAGES and package not in PACKAGES[layer]:
                out.append(f"{path}:{n}: the {layer} layer must not use {package} ({name})")
            elif package in MODULE_PACKAGES and not os.path.relpath(path, SRC).startswith(MODULE_PACKAGES[package]):
                out.append(f"{path}:{n}: {package} is for the module in {MODULE_PACKAGES[package]} only ({name})")
    return out


def main():
    files = [f for pattern in ("src/**/*.[ch]pp", "include/rrcf/*.hpp", "apps/**/*.[ch]pp")
             for f in glob.glob(os.path.join(SRC, pattern), recursive=True)]
    problems = [p for f in sorted(files) for p in problems_of(f)]
    for p in problems:
        print("FAIL", p)
    print(f"{len(files)} files checked, {len(problems)} problems")
    sys.exit(1 if problems or len(files) < 50 else 0)


if __name__ == "__main__":
    main()
