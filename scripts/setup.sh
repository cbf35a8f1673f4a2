#!/usr/bin/env bash
# Sets up everything on a fresh Debian/Ubuntu machine with Python 3.11, then runs a job.
#   bash scripts/setup.sh repro   # set up, then `dvc repro` on the default params
#   bash scripts/setup.sh test    # set up, then the test suite (fails if no test ran)
#   bash scripts/setup.sh         # set up only
# Idempotent: a second run reuses the venv unless pyproject.toml or the constraints changed.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-setup}
PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null || PYTHON=python3

# --- System packages the stages load at run time -----------------------------------------
# libusb-1.0-0: open3d imports it; libvulkan1: SAPIEN's renderer; git: provenance of shards.
system_packages=(libusb-1.0-0 libvulkan1 git)
missing=()
for package in "${system_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if ((${#missing[@]})); then
  if [ "$(id -u)" = 0 ]; then
    echo "setup: installing system packages: ${missing[*]}"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  else
    echo "setup: missing system packages: ${missing[*]}" >&2
    echo "setup: run as root, or: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi

# --- Python environment -------------------------------------------------------------------
stamp=.venv/.setup-stamp
want=$(cat pyproject.toml scripts/constraints.txt | sha256sum | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip
  # torch first and pinned: the CPU wheel. An unpinned torch pulls a multi-GB CUDA build.
  .venv/bin/python -m pip install -q torch==2.13.0
  .venv/bin/python -m pip install -q -c scripts/constraints.txt -e ".[dev]"
  # sapien drags in opencv-python (GUI), whose cv2 overwrites the headless one: put it back.
  .venv/bin/python -m pip install -q --force-reinstall --no-deps -c scripts/constraints.txt opencv-python-headless
  echo "$want" > "$stamp"
fi
export PATH="$PWD/.venv/bin:$PATH"
export DVC_NO_ANALYTICS=1
# Large glibc malloc thresholds: torch on 2 CPU threads spends most time in page faults otherwise.
export GLIBC_TUNABLES=${GLIBC_TUNABLES:-glibc.malloc.mmap_threshold=4294967296:glibc.malloc.trim_threshold=17179869184}

case "$mode" in
  setup) echo "setup: done; activate with 'source .venv/bin/activate'" ;;
  repro) dvc repro ;;
  test)
    set +e
    python -m pytest "${@:2}"
    status=$?
    set -e
    if [ "$status" = 5 ]; then echo "setup: pytest collected no tests: failing" >&2; exit 1; fi
    exit "$status"
    ;;
  *) echo "usage: bash scripts/setup.sh [setup|repro|test] [pytest args]" >&2; exit 2 ;;
esac
