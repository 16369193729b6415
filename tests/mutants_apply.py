#!/usr/bin/env python3
"""ctest mutants_apply: every mutant of tools/mutate.py applies exactly once to
the tree, so `make mutate` cannot rot behind a refactor; and the check is shown
to fail on a planted stale mutant (a copy of the tree with one snippet edited
away, and one with a snippet doubled)."""
import os
import shutil
import subprocess
import sys
import tempfile

root = os.path.abspath(sys.argv[1])
tool = os.path.join(root, "tools", "mutate.py")
sys.path.insert(0, os.path.join(root, "tools"))
import mutate  # noqa: E402


def check(tree):
    return subprocess.run([sys.executable, tool, tree, "--check"], capture_output=True, text=True)


def planted(edit):
    """--check on a copy of the mutated files where `edit` changed the first mutant's file."""
    path, original, _, what = mutate.MUTANTS[0]
    with tempfile.TemporaryDirectory() as tree:
        for p in {m[0] for m in mutate.MUTANTS}:
            os.makedirs(os.path.dirname(os.path.join(tree, p)), exist_ok=True)
            shutil.copy(os.path.join(root, p), os.path.join(tree, p))
        full = os.path.join(tree, path)
        text = open(full).read()
        open(full, "w").write(edit(text, original))
        return check(tree), what


real = check(root)
assert real.returncode == 0, real.stdout + real.stderr
assert len(mutate.MUTANTS) >= 36, len(mutate.MUTANTS)
for name, edit in [("removed", lambda t, o: t.replace(o, o[:-1] + "\u00a7")), ("doubled", lambda t, o: t + "\n// " + o)]:
    result, what = planted(edit)
    assert result.returncode == 1, (name, result.stdout)
    assert f"mutant '{what}'" in result.stdout, (name, result.stdout)
print(f"ok: {len(mutate.MUTANTS)} mutants apply exactly once; a removed and a doubled snippet are both caught")
