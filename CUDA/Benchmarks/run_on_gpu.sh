#!/bin/sh
# One call on a GPU machine (nvcc, CMake, ninja; no VTK needed): build CUDA/ standalone, run its
# tests under ctest (GPU tests pass or fail there; Skipped only without a device) and the
# benchmarks (ray casting; convolution and intervoxel matrix). Everything it writes goes to
# OUTDIR (default ./cuda-results): ctest.log (ctest -V: every "[ compare ]" line), bench.json and
# bench.log (ray casting), filters.json and filters.log (convolution and matrix against the CPU).
# Then, on a machine with matplotlib:
#   /usr/bin/python3 Documentation/benchmarks/cuda/plot_cuda_benchmark.py OUTDIR/bench.json
#   /usr/bin/python3 Documentation/benchmarks/cuda/plot_cuda_filters.py OUTDIR/filters.json
# Needs CUDA/third_party/googletest (or Debian's /usr/src/googletest) and Rendering/Core beside CUDA/.
set -eu
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUTDIR=${1:-$PWD/cuda-results}
BUILD=${BUILD:-/tmp/voxx-cuda-build}
mkdir -p "$OUTDIR"
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader || true
cmake -S "$ROOT/CUDA" -B "$BUILD" -G Ninja -DVOXX_CUDA_ARCHITECTURES=${VOXX_CUDA_ARCHITECTURES:-90} > "$OUTDIR/cmake.log" 2>&1
ninja -C "$BUILD" > "$OUTDIR/build.log" 2>&1
(cd "$BUILD" && ctest -j8 -V --timeout 300 > "$OUTDIR/ctest.log" 2>&1) || echo "ctest: some tests failed (see ctest.log)"
grep -E "tests passed|tests failed" "$OUTDIR/ctest.log" || true
"$BUILD/voxx-cuda-bench-raycast" --frames "${FRAMES:-20}" --json "$OUTDIR/bench.json" > "$OUTDIR/bench.log" 2>&1
tail -24 "$OUTDIR/bench.log"
"$BUILD/voxx-cuda-bench-filters" --json "$OUTDIR/filters.json" ${FILTER_ARGS:-} > "$OUTDIR/filters.log" 2>&1
tail -30 "$OUTDIR/filters.log"
