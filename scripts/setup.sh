#!/usr/bin/env bash
# Installs every Debian 12 package unstack needs to build and test, then builds in Release.
# Idempotent, and quiet when everything is there already.
#   scripts/setup.sh            packages + Release build in build/
#   UNSTACK_BUILD_DIR=dir scripts/setup.sh   another build folder
#   UNSTACK_SKIP_BUILD=1 scripts/setup.sh    packages only
#   UNSTACK_EXTRA_PACKAGES="a b" scripts/setup.sh   more packages (scripts/fuzz.sh asks for clang)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libopencv-contrib-dev libpcl-dev libtbb-dev
  libfreenect-dev libfreenect-bin
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb x11-apps xdotool graphviz libx11-dev  # viewer tests under Xvfb, DOT pictures (src/viz)
)
# shellcheck disable=SC2206  # a space-separated list, split on purpose
packages+=(${UNSTACK_EXTRA_PACKAGES:-})

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

[ "${UNSTACK_SKIP_BUILD:-0}" = "1" ] && exit 0

build_dir="${UNSTACK_BUILD_DIR:-build}"
jobs="$(nproc)"
if [ ! -f "$build_dir/build.ninja" ]; then
  cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUNSTACK_WERROR=ON \
    ${UNSTACK_CMAKE_ARGS:-} >/dev/null
fi
cmake --build "$build_dir" -j "$jobs"
