#!/usr/bin/env bash
# The whole test suite: set-up (packages, configure, build), the real-data download, then every
# test through ctest (unit, VTK, Python, pvpython; rendering tests run under xvfb-run).
# Exit status is non-zero when any test fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/fetch_test_data.sh"
cd "$root/build"
ctest --output-on-failure -j "$(nproc)" "$@"
