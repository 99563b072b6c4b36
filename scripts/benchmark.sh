#!/usr/bin/env bash
# Every benchmark and stability study, then Documentation/SpeedAccuracy.md and the charts in
# Documentation/figures/ (Documentation/benchmarks/run_all.py). Same set-up as scripts/run.sh.
# Benchmarks are not tests: run this on a quiet machine (19 minutes on 2 cores, 2026-12-15).
#   scripts/benchmark.sh [--only reader,convolution,raycast,cmap,mpi,scene,stability] [--report-only]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/fetch_test_data.sh"  # the head CT for the ray-caster benchmark
# shellcheck disable=SC1091
source "$root/build/env.sh"
exec /usr/bin/python3 "$root/Documentation/benchmarks/run_all.py" "$@"
