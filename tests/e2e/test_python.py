#!/usr/bin/env python3
"""The Python package as a user installs it: `pip install ./python` into a fresh
virtual environment (Debian's python3 with its site packages: NumPy, PyYAML),
the build requirements (scikit-build-core, nanobind, pinned in
python/pyproject.toml) from the package registry, the core compiled from this
checkout; then tests/python/package_checks.py run under that environment's
python against the binary. Without the registry it is skipped; in CI (CI=true)
it fails.
Usage: test_python.py RRCF_BINARY SOURCE_DIR [--only=NAME]"""
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, conditional, in_ci, main, skip  # noqa: E402

RRCF, SRC = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
BUILD = os.path.dirname(RRCF)
VENV = os.path.join(BUILD, "python-venv")
OFFLINE = ("NewConnectionError", "Failed to establish a new connection", "Temporary failure in name resolution",
           "No matching distribution found", "Could not find a version that satisfies")


def install():
    """A fresh venv with the package built from SRC/python (its CMake build kept in BUILD/python-build, so a
    second run compiles only what changed); returns the venv's python."""
    shutil.rmtree(VENV, ignore_errors=True)
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", VENV], check=True)
    python = os.path.join(VENV, "bin", "python")
    r = subprocess.run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                        f"--config-settings=build-dir={os.path.join(BUILD, 'python-build')}",
                        os.path.join(SRC, "python")], capture_output=True, text=True)
    if r.returncode != 0:
        if any(word in r.stdout + r.stderr for word in OFFLINE) and not in_ci():
            skip("the package registry is not reachable for the build requirements (scikit-build-core, nanobind)")
        raise AssertionError("pip install ./python failed:\n" + (r.stdout + r.stderr)[-4000:])
    return python


def real_world():
    """--real-world=SITE: the site packages of SRC/.venv (gymnasium, minigrid, SB3: scripts/install-deps.sh
    --with-tests), for the checks of Spec.from_env, the SB3 adapter and the example; in CI it must be there."""
    venv = os.path.join(SRC, ".venv", "bin", "python3")
    if not os.path.exists(venv):
        if in_ci():
            raise AssertionError(f"{venv} is absent, and CI must run the real-world checks")
        return []
    site = subprocess.run([venv, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    return [f"--real-world={site}"]


@conditional
def the_python_package_installs_and_answers_as_the_cli():
    python = install()
    r = subprocess.run([python, "-c", "import rrcf, sys; print(rrcf.__file__, rrcf.__version__)"],
                       capture_output=True, text=True, cwd="/")
    check(r.returncode == 0 and r.stdout.startswith(VENV), r.stdout + r.stderr)  # the installed copy, not SRC's
    r = subprocess.run([python, os.path.join(SRC, "tests", "python", "package_checks.py"), RRCF, SRC,
                        *real_world()], capture_output=True, text=True)
    print(r.stdout[-6000:], r.stderr[-3000:])
    check(r.returncode == 0, "package_checks.py failed")


if __name__ == "__main__":
    main()
