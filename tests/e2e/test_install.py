#!/usr/bin/env python3
"""End-to-end tests of `cmake --install` into a scratch prefix: the installed
binary runs the installed examples, the man page renders and names every
command, and the bash completion completes commands, flags and their values,
its lists equal to what the installed binary's --help prints.
Usage: test_install.py RRCF_BINARY SOURCE_DIR CMAKE BUILD_DIR"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import check, main, test  # noqa: E402

RRCF, SRC, CMAKE, BUILD = sys.argv[1:5]
TMP = tempfile.mkdtemp(prefix="rrcf-install-")
PREFIX = os.path.join(TMP, "prefix")
BIN = os.path.join(PREFIX, "bin/rrcf")
MAN = os.path.join(PREFIX, "share/man/man1/rrcf.1")
COMPLETION = os.path.join(PREFIX, "share/bash-completion/completions/rrcf")
DATA = os.path.join(PREFIX, "share/rrcf")
BASH_COMPLETION = "/usr/share/bash-completion/bash_completion"
_installed = []


def install():
    """Installs once, for every test; the later tests fail with the first."""
    if not _installed:
        r = subprocess.run([CMAKE, "--install", BUILD, "--prefix", PREFIX], capture_output=True, text=True,
                           timeout=300)
        check(r.returncode == 0, f"cmake --install failed (is the rrcf_docs target built?): {r.stdout}{r.stderr}")
        _installed.append(True)


def run(*args, cwd=TMP):
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=120)


def help_of(*command):
    r = run(BIN, *command, "--help")
    check(r.returncode == 0, f"rrcf {' '.join(command)} --help: {r.stderr}")
    return r.stdout


def commands():
    top = help_of()
    check("\nSubcommands:\n" in top, f"no Subcommands: in rrcf --help: {top}")
    return re.findall(r"^  ([a-z]+) ", top.split("\nSubcommands:\n", 1)[1], re.M)


def options_of(text):
    """{flag: (takes a value, its description)} from one --help: `  -o,--output TEXT  desc`
    with the description's continuation lines."""
    options = {}
    for m in re.finditer(r"^  ((?:-[a-zA-Z],)?--[a-z][-a-z]*)( [A-Z]\S*)?(.*(?:\n {20,}\S.*)*)", text, re.M):
        for flag in m.group(1).split(","):
            options[flag] = (m.group(2) is not None, " ".join(m.group(3).split()))
    return options


def complete(*words, helpers_first=True):
    """COMPREPLY for the command line `words` (the last is the word completed), from
    the installed script sourced after bash-completion (or alone: it loads the
    helpers itself), through the function that `complete -p rrcf` names."""
    check(os.path.isfile(BASH_COMPLETION), f"{BASH_COMPLETION} is absent (scripts/install-deps.sh installs bash-completion)")
    quoted = " ".join("'" + w.replace("'", "'\\''") + "'" for w in words)
    script = f"""
        {"source " + BASH_COMPLETION if helpers_first else "declare -F _init_completion && exit 4"}
        source '{COMPLETION}'
        spec=$(complete -p rrcf) || exit 3
        fn=$(sed -n 's/.* -F \\([^ ]*\\) .*/\\1/p' <<<"$spec")
        COMP_WORDS=({quoted}); COMP_CWORD=$((${{#COMP_WORDS[@]}} - 1))
        COMP_LINE="${{COMP_WORDS[*]}}"; COMP_POINT=${{#COMP_LINE}}
        "$fn" rrcf "${{COMP_WORDS[COMP_CWORD]}}" "${{COMP_WORDS[COMP_CWORD-1]}}"
        printf '%s\\n' "${{COMPREPLY[@]}}"
    """
    r = run("bash", "--norc", "--noprofile", "-c", script)
    check(r.returncode == 0, f"completing {words!r}: exit {r.returncode}: {r.stderr}")
    return sorted(filter(None, r.stdout.split("\n")))


@test
def installed_files():
    install()
    for path in (BIN, MAN, COMPLETION, f"{DATA}/configs/taxi-v3.yaml", f"{DATA}/policies/taxi-v3/optimal.csv",
                 f"{DATA}/policies/taxi-v3/mlp-50.onnx.yaml", f"{PREFIX}/lib/rrcf/rrcf-onnx.so",
                 f"{PREFIX}/lib/rrcf/rrcf-png.so", f"{DATA}/python/rrcf_policy.py",
                 f"{DATA}/examples/policies/taxi_table.py", f"{DATA}/examples/ci-regression/check.sh",
                 f"{PREFIX}/bin/rrcf-sb3-to-onnx"):
        check(os.path.isfile(path), f"{path} not installed")
    check(os.access(BIN, os.X_OK), "bin/rrcf is not executable")
    size = sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(DATA) for f in fs)
    check(size < 4 << 20, f"share/rrcf holds {size} bytes: only small examples belong there")


@test
def installed_binary_explains_installed_examples():
    install()
    r = run(BIN, "--version")
    check(r.returncode == 0 and r.stdout == run(RRCF, "--version").stdout, f"--version: {r.stdout!r} {r.stderr}")
    # The man page's example, from share/rrcf; then a network with its side-car.
    r = run(BIN, "explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv",
            "--state", "x=0,y=0,P=R,D=Y", "--format", "text", cwd=DATA)
    check(r.returncode == 0 and r.stdout.startswith("PICKUP at (x=0,y=0,P=R,D=Y); region 4 states; ρ=1;"),
          f"explain: {r.stdout}{r.stderr}")
    r = run(BIN, "explain", "--spec", f"{DATA}/configs/taxi-v3.yaml", "--policy", f"{DATA}/policies/taxi-v3/mlp-50.onnx",
            "--state", "x=0,y=0,P=R,D=Y", "--format", "text")
    check(r.returncode == 0 and r.stdout.startswith("NORTH at "), f"explain with a network: {r.stdout}{r.stderr}")
    # A PNG, through the installed module lib/rrcf/rrcf-png.so.
    r = run(BIN, "explain", "--spec", "configs/taxi-v3.yaml", "--policy", "policies/taxi-v3/optimal.csv",
            "--state", "0,1,2,1", "--output", f"{TMP}/r.json", cwd=DATA)
    check(r.returncode == 0, f"explain --output: {r.stderr}")
    r = run(BIN, "render", "--spec", f"{DATA}/configs/taxi-v3.yaml", f"{TMP}/r.json", "-o", f"{TMP}/r.png")
    check(r.returncode == 0 and open(f"{TMP}/r.png", "rb").read(4) == b"\x89PNG", f"render a PNG: {r.stderr}")


@test
def bring_your_own_model_paths_need_no_checkout():
    install()
    # The policy-program helper and an example program, from share/rrcf alone.
    program = f"exec:/usr/bin/python3 {DATA}/examples/policies/taxi_table.py {DATA}/policies/taxi-v3/optimal.csv"
    r = run(BIN, "explain", "--spec", f"{DATA}/configs/taxi-v3.yaml", "--policy", program, "--state", "0,1,2,1",
            "--format", "text")
    check(r.returncode == 0 and r.stdout.startswith("SOUTH at "), f"the installed example program: {r.stdout}{r.stderr}")
    # The converter, as a command of its own (its refusals need no PyTorch: a missing file is one line, exit 2).
    r = run(f"{PREFIX}/bin/rrcf-sb3-to-onnx", "--help")
    check(r.returncode == 0 and "Stable-Baselines3" in r.stdout, f"rrcf-sb3-to-onnx --help: {r.stdout}{r.stderr}")
    r = run(f"{PREFIX}/bin/rrcf-sb3-to-onnx", f"{TMP}/missing.zip", f"{TMP}/out.onnx")
    check(r.returncode == 2 and len(r.stderr.splitlines()) == 1, f"rrcf-sb3-to-onnx on a missing file: {r.stderr}")


@test
def container_definitions_install_through_the_one_package_list():
    """scripts/Dockerfile and scripts/rrcf.def cannot be built here (no container engine):
    what can be checked is that they install what scripts/install-deps.sh lists, not a copy."""
    for name in ("Dockerfile", "rrcf.def"):
        text = open(os.path.join(SRC, "scripts", name)).read()
        steps = [l for l in text.splitlines() if l.strip() and not l.lstrip().startswith("#")]
        check(any("scripts/install-deps.sh" in l for l in steps), f"{name} does not run scripts/install-deps.sh")
        check(not any(re.search(r"apt(-get)? install", l) for l in steps), f"{name} installs packages of its own")
        check(any("make -C /tmp/rrcf install" in l for l in steps), f"{name} does not make install")
        check("debian:12" in text, f"{name} is not on Debian 12, the machine the packages are chosen for")
    manifest = open(os.path.join(SRC, "docs", "cluster.md")).read()
    check("image: rrcf:0.1.0" in manifest and "scripts/Dockerfile" in manifest, "the Kubernetes Job names no built image")


@test
def completion_loads_its_helpers_when_sourced_alone():
    install()
    got = complete("rrcf", "ex", helpers_first=False)
    check(got == ["explain"], f"sourced without bash-completion loaded first: {got}")


@test
def man_page_renders_and_names_every_command():
    install()
    with open(MAN, encoding="utf-8") as f:
        source = f.read()
    check(re.search(r"^\.TH RRCF \"?1\b", source, re.M), "no .TH RRCF 1 header")
    # Formatted as a reader sees it, by whatever Debian has here (man-db, else groff).
    if shutil.which("man"):
        r = subprocess.run(["man", "-l", MAN], capture_output=True, text=True, env=dict(os.environ, MANWIDTH="200"),
                           timeout=60)
    elif shutil.which("groff"):
        r = subprocess.run(["groff", "-man", "-Tutf8", "-P-cbou", "-rLL=200n", MAN], capture_output=True, text=True,
                           timeout=60)
    else:  # nothing can format it: the source must still give every command its subsection
        for command in commands():
            check(f'.SS "rrcf {command} [OPTIONS]' in source, f"no subsection rrcf {command} in rrcf.1")
        return
    check(r.returncode == 0, f"formatting rrcf.1 failed: {r.stderr}")
    page = r.stdout
    for section in ("NAME", "SYNOPSIS", "DESCRIPTION", "OPTIONS", "COMMANDS", "EXAMPLES", "SEE ALSO"):
        check(re.search(rf"^{section}$", page, re.M), f"no {section} section in the man page")
    for command in commands():
        # Named in the command list, and given its own subsection with its flags.
        check(re.search(rf"^\s+{command}\s", page, re.M), f"the man page's command list lacks {command}")
        check(re.search(rf"^\s+rrcf {command} \[OPTIONS\]", page, re.M), f"no subsection rrcf {command} in the man page")
        for flag in options_of(help_of(command)):
            check(re.search(rf"(^|[\s,]){flag}\b", page, re.M), f"the man page lacks {command}'s {flag}")
    check("rrcf explain --spec configs/taxi-v3.yaml" in page, "the man page lacks the worked example")


@test
def completion_completes_commands_flags_and_values():
    install()
    check(complete("rrcf", "ex") == ["explain"], f"rrcf ex<TAB>: {complete('rrcf', 'ex')}")
    check(complete("rrcf", "explain", "--sp") == ["--spec"], f"rrcf explain --sp<TAB>: {complete('rrcf', 'explain', '--sp')}")
    check(complete("rrcf", "") == sorted(commands()), "rrcf <TAB> is not the command list")
    check(complete("rrcf", "-v", "explain", "--mode", "") == ["cutoff", "exact", "radius"], "--mode values")
    check(complete("rrcf", "render", "--show", "c") == ["counterfactuals"], "--show values")
    check(complete("rrcf", "batch", "--render", "--q") == ["--quiet"], "batch --render takes no value")
    check(complete("rrcf", "explain", "--spec", f"{DATA}/configs/taxi-v3.y") == [f"{DATA}/configs/taxi-v3.yaml"],
          "--spec does not complete a file")
    check(complete("rrcf", "batch", "--out", f"{DATA}/pol") == [f"{DATA}/policies"], "--out does not complete a directory")


@test
def completion_lists_equal_the_help():
    install()
    with open(COMPLETION) as f:
        script = f.read()
    lists = dict(re.findall(r'^(_rrcf_\w+)="(.*)"$', script, re.M))
    check(lists.get("_rrcf_commands", "").split() == commands(), "the completion's commands differ from rrcf --help")
    helps = {"global": help_of().split("\nSubcommands:\n")[0]}
    helps.update({command: help_of(command) for command in commands()})
    values = {"--" + name[len("_rrcf_values_"):].replace("_", "-"): words.split()
              for name, words in lists.items() if name.startswith("_rrcf_values_") and "__" not in name}
    overrides = {tuple(name[len("_rrcf_values_"):].split("__")): words.split()
                 for name, words in lists.items() if name.startswith("_rrcf_values_") and "__" in name}
    for command, text in helps.items():
        options = options_of(text)
        check(sorted(lists.get(f"_rrcf_flags_{command}", "").split()) == sorted(options),
              f"the completion's flags of {command} differ from its --help")
        check(sorted(lists.get(f"_rrcf_valued_{command}", "").split()) == sorted(f for f, o in options.items() if o[0]),
              f"the completion's flags of {command} that take a value differ from its --help")
        for flag, (_, description) in options.items():
            offered = overrides.get((command, flag[2:].replace("-", "_")), values.get(flag, []))
            listed = re.match(r"([a-z_]+(?:\|[a-z_]+)+)\b", description)
            if listed:  # `a|b|c ...`: exactly these values
                check(sorted(offered) == sorted(listed.group(1).split("|")),
                      f"the completion's values of {command} {flag} are not {listed.group(1)}")
            for word in offered:
                check(re.search(rf"\b{word}\b", description), f"{command} {flag}: '{word}' is not in its --help")
    for flag in values:
        check(any(flag in options_of(text) for text in helps.values()), f"the completion has values of {flag}, "
              "which no --help lists")


if __name__ == "__main__":
    main(TMP)
