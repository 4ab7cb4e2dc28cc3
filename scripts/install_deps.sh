#!/usr/bin/env bash
# Installs every package bftsmpc needs on Debian 12, from Debian's archive only. Idempotent:
# re-running it on a machine that has everything does nothing but check.
set -euo pipefail
#   scripts/install_deps.sh [--build-only]   --build-only: what compiling needs (deploy/Dockerfile)
# What compiling the project needs:
BUILD_PKGS=(
  build-essential cmake pkg-config git
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  cyclonedds-dev cyclonedds-tools
  libeigen3-dev coinor-libipopt-dev libspdlog-dev libfmt-dev
  # ipopt.pc links -llapack -lblas; coinor-libipopt-dev does not pull their -dev packages in
  liblapack-dev libblas-dev
  libgtest-dev libgmock-dev
  nlohmann-json3-dev libcli11-dev libyaml-cpp-dev libpugixml-dev libsqlite3-dev
  python3
)
PKGS=(
  "${BUILD_PKGS[@]}"
  python3-matplotlib python3-yaml chromium
  docker-compose iproute2 util-linux mount strace
  # the compose test (tests/deploy/): rootful podman + runc behind docker-compose v1, base image by debootstrap
  podman runc conmon catatonit containernetworking-plugins fuse-overlayfs slirp4netns uidmap iptables debootstrap
  # the libFuzzer targets (fuzz/, scripts/fuzz.sh): clang, libFuzzer and clang's sanitizer runtimes
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
  # DDS Security certificates and signed documents (scripts/make_security.sh, tests/security/)
  openssl
  # the Slurm campaign backend's test (tests/campaign/): a private single-node cluster
  slurm-wlm slurmctld slurmd slurm-client slurm-wlm-basic-plugins munge
)
if [ "${1:-}" = "--build-only" ]; then
  PKGS=("${BUILD_PKGS[@]}")
elif [ $# -gt 0 ]; then
  echo "install_deps: unknown argument '$1' (expected nothing or --build-only)" >&2
  exit 2
fi
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install_deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
