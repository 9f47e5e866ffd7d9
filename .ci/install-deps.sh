#!/usr/bin/env bash
# Installs every build and test dependency of posetree on Debian 12 (bookworm) from Debian's packages.
set -euo pipefail
packages=(
  build-essential cmake pkg-config clang clang-format
  libeigen3-dev libzmq3-dev cppzmq-dev flatbuffers-compiler libflatbuffers-dev libspdlog-dev
  catch2 libcli11-dev nlohmann-json3-dev zlib1g-dev libassimp-dev
  python3 python3-numpy python3-sklearn python3-zmq python3-flatbuffers python3-pytest
  libboost-dev nodejs chromium
  libopenmpi-dev openmpi-bin
)
# The viewer's build (npm ci, esbuild) needs npm; a nodejs that bundles its own npm (NodeSource's)
# already has it, and Debian's npm package would conflict with that one.
command -v npm >/dev/null || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
