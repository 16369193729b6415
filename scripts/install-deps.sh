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
#   --with-tests    what `make test` needs besides: PyTorch and ONNX for the SB3 converter and the PyTorch example
#   --with-bench    what `make bench` needs besides (the per-state baseline, the generators)
#   --with-browser  Debian's chromium, for the headless screenshot test of rendered HTML
#   --with-fuzz     clang and its libFuzzer runtime
for option in "$@"; do
  case "$option" in
    --with-tests) packages+=(python3-torch python3-onnx python3-numpy python3-yaml) ;;
    --with-bench) packages+=(python3-torch python3-onnx python3-numpy time) ;;
    --with-browser) packages+=(chromium) ;;
    --with-fuzz) packages+=(clang libclang-rt-14-dev) ;;
    *) echo "install-deps: unknown option $option (--with-tests, --with-bench, --with-browser, --with-fuzz)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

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
