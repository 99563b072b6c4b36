#!/usr/bin/env bash
# Voxx set-up on Debian 12: installs the packages the build needs (only those missing),
# configures and builds into build/ (in the repository root). Idempotent: a second run only
# rebuilds what changed.
#   scripts/setup.sh            packages + configure + build
#   VOXX_CMAKE_ARGS="-DVOXX_ENABLE_CUDA=OFF" scripts/setup.sh    extra CMake arguments
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(
  cmake ninja-build g++ pkg-config file
  paraview paraview-dev python3-paraview libtiff-dev xvfb xauth
  qtbase5-dev qttools5-dev libqt5svg5-dev libqt5opengl5-dev qtxmlpatterns5-dev-tools
  libavformat-dev libavcodec-dev libswscale-dev libgdal-dev libgl2ps-dev libglew-dev
  libhdf5-openmpi-dev liblz4-dev libopenmpi-dev libnetcdf-dev libtheora-dev
  libdouble-conversion-dev libutfcpp-dev libboost-dev libexpat1-dev libeigen3-dev
  libfreetype-dev libjpeg-dev liblzma-dev libxml2-dev libpng-dev python3-dev libx11-dev zlib1g-dev
  openmpi-bin libgtest-dev googletest python3-numpy python3-scipy python3-tifffile python3-matplotlib ffmpeg
)
"$root/scripts/apt-install.sh" "voxx setup" "${packages[@]}"

# /usr/bin/python3 is ParaView's Python; a pyenv `python3` earlier on PATH must not be picked.
# shellcheck disable=SC2086
cmake -S "$root" -B "$root/build" -G Ninja -DPython3_EXECUTABLE=/usr/bin/python3 ${VOXX_CMAKE_ARGS:-}
cmake --build "$root/build" -j "$(nproc)"
echo "voxx setup: built into $root/build (source $root/build/env.sh to use it)"
