#!/usr/bin/env bash
# Builds the VTK-free cores, their unit tests and the reader's fuzz target with AddressSanitizer
# and UndefinedBehaviorSanitizer (clang 14, Debian 12) into build-asan/, then runs them with ctest
# (unit tests, fuzz seeds and kept crash inputs, a short mutation run). Called by scripts/test.sh;
# runs alone too. Installs clang-14 and its runtimes when missing.
#   scripts/sanitize.sh            set-up + build + ctest
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

packages=(clang-14 libclang-rt-14-dev llvm-14 cmake ninja-build libtiff-dev libgtest-dev)
"$root/scripts/apt-install.sh" "voxx sanitize" "${packages[@]}"

export ASAN_SYMBOLIZER_PATH=/usr/bin/llvm-symbolizer-14
CC=clang-14 CXX=clang++-14 cmake -S "$root/Testing/Sanitizers" -B "$root/build-asan" -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$root/build-asan" -j "$(nproc)"
ctest --test-dir "$root/build-asan" --output-on-failure -j "$(nproc)"
