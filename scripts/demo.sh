#!/usr/bin/env bash
# The main job on the built-in default scene: installs and builds what is
# needed, then runs `aeroscan demo` into ./aeroscan_demo (or the folder given).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/build.sh
./build/apps/aeroscan demo -o "${1:-aeroscan_demo}"
