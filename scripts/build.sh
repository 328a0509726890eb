#!/usr/bin/env bash
# Installs the Debian packages (once), then configures and builds aeroscan in
# build/ (Release). Safe to run again: only what changed is rebuilt.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DAEROSCAN_WERROR=ON >/dev/null
cmake --build build -j "$jobs"
