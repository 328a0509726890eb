#!/usr/bin/env bash
# Installs every Debian package aeroscan builds, tests and runs with, then the
# npm packages of the report viewer (web/, pinned by its package-lock.json).
# Idempotent: packages already present are skipped, `apt-get update` runs at
# most once, only when something is missing, and `npm ci` runs only when
# web/node_modules does not match the lock file.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libopencv-dev libembree-dev libcgal-dev libceres-dev
  coinor-libcbc-dev libgeographiclib-dev geographiclib-tools
  libproj-dev proj-data proj-bin libexiv2-dev exiv2 libzip-dev zipcmp zipmerge ziptool
  libassimp-dev nlohmann-json3-dev libcli11-dev libfmt-dev liboctomap-dev octomap-tools
  libtinyxml2-dev libtinygltf-dev libstb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  colmap libimage-exiftool-perl
  gdal-bin libgdal-dev python3-jsonschema clang clang-format libclang-rt-14-dev libsqlite3-dev qemu-user
  chromium blender
)
# npm (with Debian's nodejs) only where no npm is installed at all: a node
# from elsewhere is kept as it is.
if ! command -v npm >/dev/null 2>&1; then
  packages+=(npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "install_deps.sh: missing packages (${missing[*]}); run as root or install them with apt-get" >&2
    exit 2
  fi
  echo "aeroscan: installing ${#missing[@]} Debian packages (this takes a few minutes once)..."
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The report viewer's three.js and esbuild; the build bundles them with no
# network. The stamp records which lock file node_modules was installed from.
stamp=web/node_modules/.aeroscan-lock.sha256
lock_sum=$(sha256sum web/package-lock.json | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$lock_sum" ] || [ ! -e web/node_modules/.bin/esbuild ]; then
  echo "aeroscan: installing the report viewer's npm packages (web/package-lock.json)..."
  (cd web && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  echo "$lock_sum" >"$stamp"
fi
