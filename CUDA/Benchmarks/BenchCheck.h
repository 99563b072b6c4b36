// Shared by the CUDA benchmark programs: a CUDA call that fails ends the program with the call,
// the error and the line (a benchmark has nothing sensible to fall back to).
#pragma once

#include "VoxxCuda.h"

#include <cuda_runtime.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

// The first device's description, or false (after saying why on stderr) when there is none.
inline bool first_device(voxx::cuda::DeviceInfo& info)
{
  std::string reason;
  if (voxx::cuda::device_count(&reason) == 0)
  {
    std::cerr << "no CUDA device: " << reason << "\n";
    return false;
  }
  voxx::cuda::device_info(0, info);
  return true;
}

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
