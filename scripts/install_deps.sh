#!/usr/bin/env bash
# Installs the Debian 12 packages opo needs. Idempotent: when `dpkg -s` reports every package
# as installed it does nothing (no apt-get update, no network).
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev
  libpcl-dev
  liboctomap-dev
  libopencv-dev
  libceres-dev
  libfcl-dev
  libembree-dev
  libassimp-dev
  libyaml-cpp-dev
  libcli11-dev
  libspdlog-dev
  nlohmann-json3-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libboost-dev
  librosbag-dev libsensor-msgs-dev
  parallel
  clang-format-14
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg -s "$p" >/dev/null 2>&1 || ! dpkg -s "$p" 2>/dev/null | grep -q '^Status: install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present" >&2
  exit 0
fi

echo "install_deps: installing ${#missing[@]} missing package(s): ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "install_deps: done" >&2
