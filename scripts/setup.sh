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
# libusb-1.0-0: open3d imports it; libvulkan1: SAPIEN's renderer; libllvm15: the software
# Vulkan driver below; git: provenance of shards.
system_packages=(libusb-1.0-0 libvulkan1 libllvm15 git)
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

# --- Software Vulkan driver for machines without a GPU ------------------------------------
# SAPIEN 3 refuses Debian 12's Mesa 22 lavapipe; Mesa 25 from bookworm-backports works. It is
# unpacked into .cache/mesa (the system is not changed) and named by an ICD file there, which
# the renderer uses when no GPU driver is found (VK_ICD_FILENAMES is set below only then).
mesa=.cache/mesa
if [ ! -f "$mesa/lvp_icd.json" ] && command -v apt-get >/dev/null; then
  echo "setup: fetching Mesa lavapipe (bookworm-backports) into $mesa"
  apt_dir=$(mktemp -d)
  mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$mesa"
  # The machine's own Debian mirror (deb822 .sources or one-line .list), not a host named here.
  mirror=$({ grep -hE '^[[:space:]]*URIs:' /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '{print $2}'
             grep -hE '^[[:space:]]*deb[[:space:]]' /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null |
               awk '{for (i = 2; i <= NF; i++) if ($i ~ /^[a-z+]+:\/\//) {print $i; break}}'
           } | grep -v -- '-security' | head -1 || true)
  if [ -z "$mirror" ]; then
    echo "setup: no Debian mirror in the machine's apt sources; cannot fetch Mesa from bookworm-backports" >&2
  fi
  echo "deb ${mirror:-none} bookworm-backports main" > "$apt_dir/sources.list"
  apt_options=(-o "Dir::Etc::SourceList=$apt_dir/sources.list" -o Dir::Etc::SourceParts=/dev/null
               -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::Cache=$apt_dir/cache")
  if apt-get "${apt_options[@]}" update -qq && (cd "$apt_dir" && apt-get "${apt_options[@]}" download -qq mesa-vulkan-drivers/bookworm-backports 2>/dev/null); then
    dpkg -x "$apt_dir"/mesa-vulkan-drivers_*.deb "$mesa/root"
    library=$(find "$PWD/$mesa/root" -name libvulkan_lvp.so | head -1)
    printf '{"file_format_version": "1.0.0", "ICD": {"library_path": "%s", "api_version": "1.3.0"}}\n' "$library" > "$mesa/lvp_icd.json"
  else
    echo "setup: could not fetch Mesa lavapipe; SAPIEN needs a GPU driver then" >&2
  fi
  rm -rf "$apt_dir"
fi
gpu_driver() { ls /usr/share/vulkan/icd.d/ /etc/vulkan/icd.d/ 2>/dev/null | grep -qi nvidia || ls /dev/dri/renderD* >/dev/null 2>&1; }
if [ -f "$mesa/lvp_icd.json" ] && [ -z "${VK_ICD_FILENAMES:-}" ] && ! gpu_driver; then
  export VK_ICD_FILENAMES="$PWD/$mesa/lvp_icd.json"
fi
export MESA_SHADER_CACHE_DIR="$PWD/.cache/mesa-shaders"

# --- Python environment -------------------------------------------------------------------
stamp=.venv/.setup-stamp
want=$(cat pyproject.toml scripts/constraints.txt | sha256sum | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip
  # torch first and pinned: the CPU wheel. An unpinned torch pulls a multi-GB CUDA build.
  .venv/bin/python -m pip install -q torch==2.13.0
  .venv/bin/python -m pip install -q -c scripts/constraints.txt -e ".[dev,loaders,ray,s3]"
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
