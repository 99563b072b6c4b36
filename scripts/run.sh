#!/usr/bin/env bash
# The main job: set-up (packages, configure, build), then read a TIFF stack, print its summary,
# write out/summary.json and out/stack.vti, segment channel 0 on the topological map
# (out/regions.csv: region table with Euler characteristics and Betti numbers; out/regions.vti:
# RegionId), and render the volume offscreen with the Voxx CPU
# ray caster: out/render_composite.png, out/render_maximum.png, out/render_average.png and an
# orbit movie, out/orbit.mp4 (H.264, through Debian's ffmpeg program) or, without ffmpeg,
# out/orbit.avi (Motion-JPEG, VTK's FFmpeg writer). Without arguments it generates the built-in
# sample stack (out/sample_stack.tif) first. Rendering needs X: without a DISPLAY the program
# runs on a virtual one (xvfb-run).
#   scripts/run.sh                       the built-in sample
#   scripts/run.sh my_stack.tif --out results --channels 0,2 --resample 2,2,1
#   scripts/run.sh my_stack.tif --size 512 --frames 36 --blend maximum
#   scripts/run.sh my_stack.tif --no-render           reading and segmenting only
#   scripts/run.sh my_stack.tif --segment-channel 1 --threshold 300 --min-region 50
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh" >&2
# shellcheck disable=SC1091
source "$root/build/env.sh"
if [ -z "${DISPLAY:-}" ]; then
  exec xvfb-run -a -s "-screen 0 1024x768x24" "$root/build/bin/voxx-stack" "$@"
fi
exec "$root/build/bin/voxx-stack" "$@"
