#!/usr/bin/env bash
# The whole test suite: set-up (packages, configure, build), the real-data download, then every
# test through ctest (unit, VTK, Python, pvpython; rendering tests run under xvfb-run), then the
# cores' unit tests and the reader's fuzz regressions again under AddressSanitizer and
# UndefinedBehaviorSanitizer (scripts/sanitize.sh, build-asan/). Extra arguments go to the main
# ctest run. Exit status is non-zero when any test fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/fetch_test_data.sh"
status=0
(cd "$root/build" && ctest --output-on-failure -j "$(nproc)" "$@") || status=$?
"$root/scripts/sanitize.sh" || status=$?
exit $status
