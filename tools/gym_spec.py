#!/usr/bin/env python3
"""Writes an rrcf spec (YAML) for a Gymnasium environment with a discrete state:
Discrete, MultiDiscrete or a Tuple of Discrete observation spaces.

    .venv/bin/python3 tools/gym_spec.py Taxi-v3 -o taxi.yaml
    .venv/bin/python3 tools/gym_spec.py FrozenLake-v1 --kwargs '{"map_name": "8x8"}'

What the spec holds is python/rrcf/gym_spec.py's (the Python package's
rrcf.Spec.from_env writes the same), loaded from there by path, so that this
tool runs without the package installed.
Needs gymnasium (scripts/install-deps.sh --with-tests puts it in .venv/). Errors
are one line on stderr and exit 2; nothing is written then.
"""
import argparse
import importlib.util
import json
import os
import sys
import tempfile

_here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python", "rrcf", "gym_spec.py")
_spec = importlib.util.spec_from_file_location("rrcf_gym_spec", _here)
gym_spec = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gym_spec)
Refused, describe, yaml_text = gym_spec.Refused, gym_spec.describe, gym_spec.yaml_text


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("env_id", help="a Gymnasium id, e.g. Taxi-v3, FrozenLake-v1")
    parser.add_argument("--kwargs", default="{}", help="gym.make keyword arguments as JSON")
    parser.add_argument("-o", "--output", help="write the spec here (default: stdout); never through a link")
    args = parser.parse_args()
    try:
        kwargs = json.loads(args.kwargs)
        if not isinstance(kwargs, dict):
            raise Refused("--kwargs must be a JSON object")
        try:
            import gymnasium  # noqa: F401
        except ImportError:
            raise Refused("gymnasium is not importable by this python; run it with .venv/bin/python3 "
                          "(scripts/install-deps.sh --with-tests makes it)")
        name, env_id, factors, actions, forbid, render = describe(args.env_id, kwargs)
        text = yaml_text(name, env_id, kwargs, factors, actions, forbid, render)
        if not args.output:
            sys.stdout.write(text)
            return
        out = os.path.abspath(args.output)
        if os.path.islink(out) or os.path.isdir(out):
            raise Refused(f"{args.output}: is a link or a directory")
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(out) + ".", dir=os.path.dirname(out))
        mask = os.umask(0)
        os.umask(mask)
        os.fchmod(fd, 0o666 & ~mask)  # as open() would make it, not mkstemp's 0600
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, out)
    except Refused as e:
        print(f"gym_spec: error: {e}", file=sys.stderr)
        sys.exit(2)
    except (ValueError, OSError) as e:
        print(f"gym_spec: error: {e}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
