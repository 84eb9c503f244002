#!/usr/bin/env bash
# Installs every Debian 12 package binpick needs to build, test and run.
# Used by README, .ci/run and docker/Dockerfile alike. Run as root (or with sudo).
#   docker/install-deps.sh            build + test dependencies
#   docker/install-deps.sh --runtime  only the shared libraries binpickd needs at run time
#   docker/install-deps.sh --docker   what building and running the image here needs (docs/operations.md, Docker)
set -euo pipefail

if [ "$(id -u)" -ne 0 ]; then
  SUDO=sudo
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive

RUNTIME_PKGS=(
  ca-certificates libgrpc++1.51 libprotobuf32 libabsl20220623 libsqlite3-0 libassimp5 libspdlog1.10 libssl3
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-calib3d406 libopencv-features2d406
  libopencv-flann406 libembree3-3 libpcl-common1.13 libpcl-features1.13 libpcl-filters1.13 libpcl-kdtree1.13
  libpcl-octree1.13 libpcl-sample-consensus1.13 libpcl-search1.13 libpcl-io1.13 libpcl-segmentation1.13 libpcl-surface1.13
  libcivetweb1 libpq5
)

BUILD_PKGS=(
  build-essential cmake ninja-build ccache pkg-config git
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  libabsl-dev libeigen3-dev libpcl-dev libopencv-dev libopencv-contrib-dev
  libembree-dev libassimp-dev libsqlite3-dev sqlite3
  libgtest-dev libgmock-dev libbenchmark-dev
  libfcl-dev nlohmann-json3-dev libspdlog-dev libfmt-dev libcli11-dev
  libssl-dev openssl zlib1g-dev opencv-doc
  python3 python3-grpcio python3-grpc-tools python3-numpy python3-opencv
  clang-14 llvm-14 libclang-rt-14-dev clang-tidy-14 clang-format-14
  haproxy python3-yaml libcivetweb-dev chromium
  libpq-dev postgresql-15
)

# Not needed to build or test: dockerd, compose and debootstrap for tools/make_base_image.sh and docker/compose.yaml.
DOCKER_PKGS=(docker.io docker-compose debootstrap)

if [ "${1:-}" = "--runtime" ]; then
  PKGS=("${RUNTIME_PKGS[@]}")
elif [ "${1:-}" = "--docker" ]; then
  PKGS=("${DOCKER_PKGS[@]}")
else
  PKGS=("${BUILD_PKGS[@]}")
fi

# Skip apt entirely when everything is already there (fast re-runs of the README command).
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
