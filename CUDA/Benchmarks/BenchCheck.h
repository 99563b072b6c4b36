// Shared by the CUDA benchmark programs: a CUDA call that fails ends the program with the call,
// the error and the line (a benchmark has nothing sensible to fall back to).
#pragma once

#include <cuda_runtime.h>

#include <cstdio>
#include <cstdlib>

#define CHECK(call)                                                                                \
  do                                                                                               \
  {                                                                                                \
    const cudaError_t e_ = (call);                                                                 \
    if (e_ != cudaSuccess)                                                                         \
    {                                                                                              \
      std::fprintf(stderr, "%s failed: %s at %s:%d\n", #call, cudaGetErrorString(e_), __FILE__, __LINE__); \
      std::exit(2);                                                                                \
    }                                                                                              \
  } while (0)
