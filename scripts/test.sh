#!/usr/bin/env bash
# Set-up command 2: installs every package, builds, and runs the whole test suite (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install_deps.sh
./scripts/build.sh
# Fast DDS shared-memory files left by killed processes would confuse discovery.
fastdds shm clean >/dev/null 2>&1 || true
ctest --test-dir build --output-on-failure -j2 "$@"
