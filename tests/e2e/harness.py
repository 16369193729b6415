"""The small test harness the end-to-end scripts share: register tests, check,
run them all, print `N passed, N failed` (which ctest and CI read).

Honest skips: a test that may have to skip (it needs ../shared, Chromium, ...)
is registered with @conditional and runs only as its own ctest entry
(`SCRIPT RRCF SRC --only NAME`); a skip there exits 77, which ctest reports as
skipped. A skip anywhere else is a failure, so no passing test skipped.

Clean environment: importing the harness removes every environment variable
but a few (PATH, HOME, TMPDIR, the sanitizer options, CI, RRCF_SHARED), so no
subprocess of a test inherits SLURM_*, JOB_COMPLETION_INDEX, POLICY, UPDATE, ...
"""
import os
import shutil
import sys

KEEP = ("PATH", "HOME", "TMPDIR", "ASAN_OPTIONS", "UBSAN_OPTIONS", "LSAN_OPTIONS", "CI", "RRCF_SHARED")
for _name in list(os.environ):
    if _name not in KEEP:
        del os.environ[_name]
os.environ["LC_ALL"] = "C.UTF-8"

SKIPPED = 77
TESTS, CONDITIONAL = [], []


class Skip(Exception):
    pass


def test(fn):
    TESTS.append(fn)
    return fn


def conditional(fn):
    CONDITIONAL.append(fn)
    return fn


def skip(reason):
    raise Skip(reason)


def check(cond, what):
    if not cond:
        raise AssertionError(what)


def write_u8_npy(path, data):
    """A NumPy 1.0 uint8 array of `data` (bytes), as a table policy, without numpy."""
    header = "{'descr': '|u1', 'fortran_order': False, 'shape': (%d,), }" % len(data)
    header += " " * (63 - (10 + len(header)) % 64) + "\n"
    with open(path, "wb") as f:
        f.write(b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header.encode() + data)


def fetch_table(path):
    """configs/minigrid-fetch-5x5-n2.yaml's 5 M states: a table of mostly "forward"."""
    n = 9 * 4 * (2 * 6 * 9) ** 2 * 12
    write_u8_npy(path, bytes([2, 2, 0, 2, 1, 2, 2]) * (n // 7) + bytes([2]) * (n % 7))
    return path


def require_modules(*names):
    """The named Python modules (Debian's python3-numpy, -torch, -onnx), imported;
    a skip where one is missing, a failure in CI, which must run the test."""
    import importlib
    try:
        return [importlib.import_module(n) for n in names]
    except ImportError:
        wanted = ", ".join(f"python3-{n}" for n in names)
        if in_ci():
            raise AssertionError(f"{wanted} are needed, and CI must run this")
        skip(f"one of {wanted} is not installed (scripts/install-deps.sh --with-tests)")


def in_ci():
    return os.environ.get("CI") == "true"


def shared_dir(src):
    """../shared beside the project (or $RRCF_SHARED); skips when absent, fails in CI."""
    path = os.environ.get("RRCF_SHARED") or os.path.join(src, "..", "shared")
    if not os.path.isdir(os.path.join(path, "reference")):
        if in_ci():
            raise AssertionError(f"{path}/reference is absent, and CI must run the conformance checks")
        skip(f"reference data {path}/reference is absent (set RRCF_SHARED)")
    return path


def require_program(name, install_hint):
    """The path of a program; skips when absent, fails in CI."""
    path = shutil.which(name)
    if not path:
        if in_ci():
            raise AssertionError(f"{name} is not installed, and CI must run this check ({install_hint})")
        skip(f"{name} is not installed ({install_hint})")
    return path


def run_one(fn):
    try:
        fn()
        print(f"ok   {fn.__name__}")
        return 0
    except Skip as s:
        print(f"skip {fn.__name__}: {s}")
        return SKIPPED
    except Exception as e:  # noqa: BLE001 - report every failure and go on
        print(f"FAIL {fn.__name__}: {e}")
        return 1


def main(scratch=None):
    only = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--only=")), None)
    try:
        if only:
            chosen = [fn for fn in TESTS + CONDITIONAL if fn.__name__ == only]
            if not chosen:
                print(f"FAIL no test named {only}")
                sys.exit(1)
            sys.exit(run_one(chosen[0]))
        passed = failed = 0
        for fn in TESTS:
            code = run_one(fn)
            if code == 0:
                passed += 1
            else:  # a skip outside its own entry would hide a check
                failed += 1
    finally:
        if scratch:
            shutil.rmtree(scratch, ignore_errors=True)
    print(f"{passed} passed, {failed} failed")
    sys.exit(1 if failed or not passed else 0)


def flood(seed, neighbours, joins):
    """The states reachable from `seed` through neighbours for which joins(state) holds."""
    region, frontier = {seed}, [seed]
    while frontier:
        for t in neighbours(frontier.pop()):
            if t not in region and joins(t):
                region.add(t)
                frontier.append(t)
    return region


BATCH_VOLATILE = ("elapsed_s", "stats", "tool", "created", "out_dir", "shard", "policy_evaluations")


def without_timing(obj):
    """A batch file's JSON without what two runs of one batch may differ in (times, the tool, where and which shard)."""
    if isinstance(obj, dict):
        return {k: without_timing(v) for k, v in obj.items() if k not in BATCH_VOLATILE}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj


def batch_reports(d):
    """A batch directory's reports by file name, without their timings."""
    import json
    import os
    return {name: without_timing(json.load(open(os.path.join(d, "reports", name))))
            for name in sorted(os.listdir(os.path.join(d, "reports")))}
