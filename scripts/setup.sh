#!/usr/bin/env bash
# Installs the Debian 12 packages sepmon needs. Idempotent: quiet when all are present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libpcl-dev libopencv-dev libfcl-dev liburdfdom-dev liboctomap-dev
  libassimp-dev libceres-dev libtbb-dev libmuparser-dev libyaml-cpp-dev
  nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev librandom123-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libbz2-dev liblz4-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
