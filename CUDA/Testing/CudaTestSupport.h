// Shared by the CUDA test programs: a test that needs a GPU reports Skipped (GTEST_SKIP, which
// ctest maps to "Skipped", never "Passed") with the reason when there is none.
#pragma once

#include "VoxxCuda.h"

#include <gtest/gtest.h>

#include <string>

#define VOXX_REQUIRE_GPU()                                                                         \
  do                                                                                               \
  {                                                                                                \
    std::string reason_;                                                                           \
    if (::voxx::cuda::device_count(&reason_) == 0)                                                 \
    {                                                                                              \
      GTEST_SKIP() << "no CUDA device: " << reason_;                                               \
    }                                                                                              \
  } while (0)
