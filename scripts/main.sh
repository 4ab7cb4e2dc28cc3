#!/usr/bin/env bash
# Set-up command 1: installs every package, builds, and runs the main job — the paper's highway
# scenario through the four DDS services (`bftsmpc run highway`). Extra arguments go to it,
# e.g. `./scripts/main.sh --method tightening --transport cyclonedds`.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
fastdds shm clean >/dev/null 2>&1 || true
exec ./build/bin/bftsmpc run highway --out out/highway "$@"
