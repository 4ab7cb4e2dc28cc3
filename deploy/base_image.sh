#!/usr/bin/env bash
# Makes the Debian 12 base image the Dockerfile starts from (FROM debian:12) without a registry:
# debootstrap --variant=minbase from the Debian mirror apt is configured with, imported into
# podman's storage as localhost/debian:bookworm and tagged docker.io/library/debian:12 (and
# :bookworm). Does nothing when the image is already there (podman's storage is the cache).
#   deploy/base_image.sh [--force]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
export CONTAINERS_CONF="${CONTAINERS_CONF:-$here/podman/containers.conf}"
image=localhost/debian:bookworm
if [ "${1:-}" != "--force" ] && podman image exists "$image"; then
  echo "base_image: $image present"
  exit 0
fi
sources=/etc/apt/sources.list.d/debian.sources
mirror="$(awk '/^URIs:/{print $2; exit}' "$sources" 2>/dev/null || true)"
if [ -z "$mirror" ]; then
  echo "base_image: no 'URIs:' line in $sources: cannot tell which Debian mirror to bootstrap from" >&2
  exit 1
fi
rootfs="$(mktemp -d /var/tmp/bftsmpc-rootfs.XXXXXX)"
trap 'rm -rf "$rootfs"' EXIT
echo "base_image: debootstrap --variant=minbase bookworm from $mirror (minutes)"
debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$rootfs.log" 2>&1 || {
  echo "base_image: debootstrap failed; its log ends with:" >&2; tail -n 15 "$rootfs.log" >&2; rm -f "$rootfs.log"; exit 1; }
rm -f "$rootfs.log"
# The image's apt uses the same sources as the host; no lists or packages left in the image.
rm -f "$rootfs"/etc/apt/sources.list
cp "$sources" "$rootfs/etc/apt/sources.list.d/debian.sources"
rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/archives/*.deb
tar -C "$rootfs" -c . | podman import -q --change 'CMD ["bash"]' - "$image" >/dev/null
podman tag "$image" docker.io/library/debian:12 docker.io/library/debian:bookworm
echo "base_image: $image imported, tagged debian:12 and debian:bookworm"
