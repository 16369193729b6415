#!/usr/bin/env python3
"""The catalogue of bad inputs (tests/bad-inputs/*.case) through the real binary.

A case file: '#' description lines, then `args:` (with {dir} for the case's
scratch directory), `exit:`, `stderr:` (a fragment of the one error line),
optional `not-created:` (a path under {dir} that must not exist afterwards),
then files, each after a line `--- NAME [directive]` where the directive is
`text:CONTENT`, `escaped:CONTENT` (Python escapes: \\x00, \\n),
`copy:PATH [truncate:N]`, `npy:DESCR:SHAPE:FILL [truncate:N]`,
`npy-header:VERSION:HEADER [pad:N] [data:N]` (a raw header, `~` for a space,
padded with N spaces, then N zero bytes),
`json:PATH EDIT...` (a JSON file with each EDIT applied: `/json/pointer=VALUE`,
VALUE in JSON, or `/json/pointer=!delete`), `tree:DIR` (a copy of a whole
directory; later files replace files in it), `symlink:TARGET` (a symbolic link
to TARGET, as written: a planted link) or `generate:EXPRESSION` (a Python
expression giving the content as str or bytes: inputs too large to write out),
and without one the lines below are the file. Every regular file the case
writes must be unchanged afterwards (links are not followed for that: what they
name is checked as a file of its own). Paths in directives are relative to the source directory.
Usage: test_bad_inputs.py RRCF_BINARY SOURCE_DIR"""
import glob
import json
import os
import shlex
import subprocess
import sys
import shutil
import tempfile

RRCF, SRC = sys.argv[1], sys.argv[2]


def npy_bytes(descr, shape, fill):
    dims = [int(d) for d in shape.strip("()").split(",") if d.strip()]
    count = 1
    for d in dims:
        count *= d
    header = "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, shape)
    header += " " * (63 - (10 + len(header)) % 64) + "\n"
    size = int(descr[2:])
    item = int(fill).to_bytes(size, "little", signed=descr[1] == "i") if descr[1] in "iu" else b"\0" * size
    return b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + item * count


def edit_json(data, edit):
    pointer, _, value = edit.partition("=")
    keys = [k.replace("~1", "/").replace("~0", "~") for k in pointer.split("/")[1:]]
    node = data
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    last = int(keys[-1]) if isinstance(node, list) else keys[-1]
    if value == "!delete":
        del node[last]
    else:
        node[last] = json.loads(value)


def materialize(directive, lines):
    words = directive.split()
    truncate = next((int(w.split(":")[1]) for w in words if w.startswith("truncate:")), None)
    if not words:
        data = "".join(lines).encode()
    elif words[0].startswith("text:"):
        data = directive[5:].encode()
    elif words[0].startswith("copy:"):
        data = open(os.path.join(SRC, words[0][5:]), "rb").read()
    elif words[0].startswith("json:"):
        data = json.load(open(os.path.join(SRC, words[0][5:])))
        for edit in words[1:]:
            if not edit.startswith("truncate:"):
                edit_json(data, edit)
        data = json.dumps(data, ensure_ascii=False).encode()
    elif words[0].startswith("generate:"):
        data = eval(directive[len("generate:"):], {})  # noqa: S307 - the case files are the project's own
        data = data.encode() if isinstance(data, str) else data
    elif words[0].startswith("escaped:"):
        data = directive[8:].encode("latin-1").decode("unicode_escape").encode("latin-1")
    elif words[0].startswith("npy-header:"):
        _, version, header = words[0].split(":", 2)
        option = lambda key: next((int(w.split(":")[1]) for w in words if w.startswith(key + ":")), 0)
        header = (header.replace("~", " ") + " " * option("pad") + "\n").encode()
        size = len(header).to_bytes(2 if version == "1" else 4, "little")
        data = b"\x93NUMPY" + bytes([int(version), 0]) + size + header + b"\0" * option("data")
    elif words[0].startswith("npy:"):
        _, descr, shape, fill = words[0].split(":")
        data = npy_bytes(descr, shape.replace("_", " "), fill)
    else:
        raise ValueError(f"unknown directive {directive!r}")
    return data[:truncate] if truncate is not None else data


KEYS = {"args", "exit", "stderr", "not-created"}


def parse(path):
    case, files, current = {}, [], None
    for line in open(path).read().splitlines(keepends=True):
        if line.startswith("--- "):
            name, _, directive = line[4:].strip().partition(" ")
            current = [name, directive, []]
            files.append(current)
        elif current is not None:
            current[2].append(line)
        elif line.startswith("#"):
            case.setdefault("what", line[1:].strip())
        elif ":" in line:
            key, _, value = line.partition(":")
            if key.strip() not in KEYS:
                raise ValueError(f"{os.path.basename(path)}: unknown key {key.strip()!r} (keys: {sorted(KEYS)})")
            case[key.strip()] = value.strip()
        elif line.strip():
            raise ValueError(f"{os.path.basename(path)}: a line outside the keys and files: {line!r}")
    return case, files


def run_case(path):
    case, files = parse(path)
    with tempfile.TemporaryDirectory() as d:
        for name, directive, lines in files:
            target = os.path.join(d, name)
            if directive.startswith("tree:"):
                shutil.copytree(os.path.join(SRC, directive[5:]), target, dirs_exist_ok=True)
                continue
            os.makedirs(os.path.dirname(target), exist_ok=True)
            if directive.startswith("symlink:"):
                os.symlink(directive[len("symlink:"):].replace("{dir}", d), target)
                continue
            open(target, "wb").write(materialize(directive, lines))
        before = {}
        for root, _, names in os.walk(d):
            for n in names:
                if not os.path.islink(os.path.join(root, n)):
                    before[os.path.relpath(os.path.join(root, n), d)] = open(os.path.join(root, n), "rb").read()
        args = shlex.split(case["args"].replace("{dir}", d))
        try:
            r = subprocess.run([RRCF, *args], cwd=SRC, capture_output=True, text=True, timeout=60)
        except subprocess.TimeoutExpired:
            return case.get("what", ""), ["hung: no exit within 60 s"]
        code = int(case["exit"])
        problems = []
        if r.returncode != code:
            problems.append(f"exit {r.returncode}, expected {code}")
        if r.returncode < 0:
            problems.append(f"killed by signal {-r.returncode}")
        lines = r.stderr.splitlines()
        if code != 2 and case.get("stderr") and case["stderr"] not in r.stderr:
            problems.append(f"{case['stderr']!r} not in stderr {r.stderr!r}")
        if code == 2:
            if len(lines) != 1 or not lines[0].startswith("rrcf: error: "):
                problems.append(f"stderr is not one rrcf error line: {lines!r}")
            elif case.get("stderr") and case["stderr"] not in lines[0]:
                problems.append(f"{case['stderr']!r} not in {lines[0]!r}")
            if r.stdout:
                problems.append("stdout not empty")
        if case.get("not-created") and os.path.exists(os.path.join(d, case["not-created"])):
            problems.append(f"{case['not-created']} was created")
        for n, content in before.items():  # inputs are never touched
            full = os.path.join(d, n)
            if os.path.islink(full) or not os.path.isfile(full) or open(full, "rb").read() != content:
                problems.append(f"{n} was modified")
        for root, _, names in os.walk(d):
            problems += [f"temporary file left: {n}" for n in names if n.startswith(".") and ".tmp." in n]
        return case.get("what", ""), problems


def main():
    paths = sorted(glob.glob(os.path.join(SRC, "tests", "bad-inputs", "*.case")))
    passed = failed = 0
    for p in paths:
        try:
            what, problems = run_case(p)
        except (ValueError, KeyError, OSError) as e:  # a malformed case file fails, it is never skipped
            what, problems = "", [f"bad case file: {e}"]
        name = os.path.basename(p)
        if problems:
            failed += 1
            print(f"FAIL {name} ({what}): {'; '.join(problems)}")
        else:
            passed += 1
            print(f"ok   {name}")
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not paths else 0)


if __name__ == "__main__":
    main()
