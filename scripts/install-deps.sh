#!/usr/bin/env bash
# Installs rrcf's build and test dependencies from Debian packages.
# Idempotent and quiet when everything is already present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config python3
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev libfmt-dev libspdlog-dev
  catch2 libssl-dev libopencv-dnn-dev libtbb-dev libmuparser-dev
  librsvg2-dev fonts-dejavu-core
  help2man bash-completion  # the man page, written at build time; the completion and its test
)

# Options, any number of them:
#   --with-tests    what `make test` needs besides: PyTorch and ONNX for the SB3 converter and the PyTorch example,
#                   Slurm and MUNGE for the real single-node cluster of tests/slurm/cluster.sh (no daemon is
#                   started by the install), and a virtual environment .venv/ (reusing Debian's PyTorch and NumPy) with the real
#                   environments the tests check against, pinned: see python_packages below
#   --with-bench    what `make bench` needs besides (the per-state baseline, the generators)
#   --with-browser  Debian's chromium, for the headless screenshot test of rendered HTML
#   --with-fuzz     clang and its libFuzzer runtime
#   --with-coverage gcovr, for make coverage
# The Python packages users really run, from the package registry, pinned; never
# PyTorch (Debian's is reused: a registry one would pull gigabytes of CUDA).
# stable-baselines3 2.4.1 is the thesis models' release; installed without its
# dependencies (it would ask the registry for a PyTorch newer than Debian's
# 1.13.0a0 pre-release), which are Debian's (torch, numpy, pandas, matplotlib) or
# listed here (gymnasium, cloudpickle).
python_packages=(gymnasium==1.0.0 minigrid==3.0.0 pygame==2.6.1 cloudpickle==3.1.0 farama-notifications==0.0.4
  stable-baselines3==2.4.1)
with_venv=0
for option in "$@"; do
  case "$option" in
    --with-tests) packages+=(python3-torch python3-onnx python3-numpy python3-yaml python3-venv python3-dev python3-pandas
                             python3-matplotlib slurm-wlm munge); with_venv=1 ;;
    --with-bench) packages+=(python3-torch python3-onnx python3-numpy time) ;;
    --with-browser) packages+=(chromium) ;;
    --with-fuzz) packages+=(clang libclang-rt-14-dev) ;;
    --with-coverage) packages+=(gcovr) ;;
    *) echo "install-deps: unknown option $option (--with-tests, --with-bench, --with-browser, --with-fuzz, --with-coverage)" >&2; exit 2 ;;
  esac
done

# .venv/ beside the sources: Debian's python3 with its site packages, plus python_packages.
ensure_venv() {
  local root venv
  root=$(cd "$(dirname "$0")/.." && pwd)
  venv=$root/.venv
  if [ -x "$venv/bin/python3" ] && "$venv/bin/python3" -c "import gymnasium, minigrid, stable_baselines3" 2>/dev/null &&
     [ "$(cat "$venv/.rrcf-packages" 2>/dev/null)" = "${python_packages[*]}" ]; then
    return 0
  fi
  echo "install-deps: making $venv (${python_packages[*]})" >&2
  /usr/bin/python3 -m venv --system-site-packages "$venv"
  "$venv/bin/python3" -m pip install --quiet --disable-pip-version-check --no-deps "${python_packages[@]}"
  "$venv/bin/python3" -c "import gymnasium, minigrid, stable_baselines3, torch" # torch: Debian's, through the site packages
  echo "${python_packages[*]}" >"$venv/.rrcf-packages"
}

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  [ $with_venv -eq 0 ] || ensure_venv
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
sudo=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then sudo="sudo"; else
    echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
[ $with_venv -eq 0 ] || ensure_venv
