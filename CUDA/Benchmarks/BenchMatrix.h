// The intervoxel-matrix part of voxx-cuda-bench-filters (BenchMatrix.cu; main() is in
// BenchFilters.cu): Context::intervoxel_matrix against voxx::compute_intervoxel_matrix and a
// bandwidth floor, on the label volumes of Testing/Benchmarks/BenchCMap.cxx.
#pragma once

#include <string>
#include <vector>

// Runs every case (scene "few", "voronoi1000", "noise" x N^3 for N in `sizes`; noise stops at
// 512) and returns a JSON array (text) with one object per case: the GPU kernels' time (median
// of `repeats` after a warm-up call), upload, download and end-to-end times, GPU voxels/s, the
// CPU time with `cpuThreads` threads (0: all cores; median of fewer repeats for large sizes),
// whether the matrices are identical, and the floor (a device-to-device copy that moves the
// pass's least traffic, 5 bytes a voxel) with the kernel's ratio to it. Prints a table on stdout
// as it goes. A case that fails carries "error" instead of its numbers.
std::string bench_matrix_json(const std::vector<int>& sizes, int repeats, int cpuThreads);
