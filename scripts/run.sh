#!/usr/bin/env bash
# The main job: set-up (packages, configure, build), then read a TIFF stack, print its summary
# and write out/summary.json and out/stack.vti. Without arguments it generates the built-in
# sample stack (out/sample_stack.tif) first.
#   scripts/run.sh                       the built-in sample
#   scripts/run.sh my_stack.tif --out results --channels 0,2 --resample 2,2,1
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh" >&2
# shellcheck disable=SC1091
source "$root/build/env.sh"
exec "$root/build/bin/voxx-stack" "$@"
