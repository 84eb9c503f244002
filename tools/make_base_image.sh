#!/usr/bin/env bash
# Makes the base image docker/Dockerfile starts FROM (debian:12) without a registry: debootstrap a minimal
# Debian 12 (bookworm) root file system from the Debian mirror and `docker import` it. Run as root.
#   tools/make_base_image.sh [TAG] [MIRROR]     defaults: debian:12, the mirror apt already uses
# See docs/operations.md, "Docker".
set -euo pipefail
TAG=${1:-debian:12}
MIRROR=${2:-http://deb.debian.org/debian}
DOCKER=${DOCKER:-docker}
command -v debootstrap >/dev/null || { echo "make_base_image: debootstrap is not installed (apt-get install debootstrap)" >&2; exit 2; }
"$DOCKER" info >/dev/null 2>&1 || { echo "make_base_image: cannot reach dockerd ($DOCKER info failed)" >&2; exit 2; }
ROOT=$(mktemp -d /tmp/binpick-rootfs.XXXXXX)
trap 'rm -rf "$ROOT"' EXIT
echo "make_base_image: debootstrap bookworm into $ROOT from $MIRROR"
debootstrap --variant=minbase bookworm "$ROOT" "$MIRROR"
# What the official image also does: no apt caches and package lists in the layer, a sources file for the mirror.
printf 'deb %s bookworm main\ndeb %s bookworm-updates main\n' "$MIRROR" "$MIRROR" > "$ROOT/etc/apt/sources.list"
rm -rf "$ROOT"/var/cache/apt/archives/*.deb "$ROOT"/var/lib/apt/lists/*
echo "make_base_image: importing as $TAG"
tar -C "$ROOT" --numeric-owner -c . | "$DOCKER" import --change 'CMD ["bash"]' - "$TAG"
"$DOCKER" run --rm "$TAG" cat /etc/debian_version
