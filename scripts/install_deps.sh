#!/usr/bin/env bash
# Installs every Debian package aeroscan builds, tests and runs with.
# Idempotent: packages already present are skipped, and `apt-get update`
# runs at most once, only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libopencv-dev libembree-dev libcgal-dev libceres-dev
  coinor-libcbc-dev libgeographiclib-dev geographiclib-tools
  libproj-dev proj-data proj-bin libexiv2-dev exiv2 libzip-dev zipcmp zipmerge ziptool
  libassimp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  colmap libimage-exiftool-perl
  gdal-bin python3-jsonschema clang libclang-rt-14-dev libsqlite3-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install_deps.sh: missing packages (${missing[*]}); run as root or install them with apt-get" >&2
  exit 2
fi

echo "aeroscan: installing ${#missing[@]} Debian packages (this takes a few minutes once)..."
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
