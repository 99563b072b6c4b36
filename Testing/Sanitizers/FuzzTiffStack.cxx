// libFuzzer target for the TIFF stack reader core (voxx::TiffStack): each input is one TIFF
// file's bytes. It is opened (header, IFD walk, ImageJ/OME metadata), then read with options
// taken from a hash of the input (time step, channel mask, resampling factors and mode, a
// sub-extent, flip), all under a 16 MiB memory limit (small, so that each run stays fast).
// Anything but a clean success or a clean error (a sanitizer report, a crash, a leak, a hang,
// an allocation over libFuzzer's limit) is a finding. How to run: Documentation/Reliability.md.
#include "TiffStack.h"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <sys/mman.h>
#include <unistd.h>
#include <vector>

namespace
{
// One memory-backed file for the whole run, reopened by path as the reader does with files.
int memory_file()
{
  static int fd = memfd_create("voxx-fuzz.tif", 0);
  return fd;
}

std::uint64_t hash(const std::uint8_t* data, std::size_t size)
{
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < size; i += 1 + size / 64)
  {
    h = (h ^ data[i]) * 1099511628211ULL;
  }
  return h ^ size;
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const int fd = memory_file();
  if (fd < 0 || ftruncate(fd, 0) != 0)
  {
    std::perror("memfd");
    __builtin_trap();
  }
  if (size > 0 && pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
  {
    std::perror("pwrite");
    __builtin_trap();
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);

  voxx::TiffStack stack;
  stack.set_memory_limit(16u << 20);
  stack.set_message_handler([](const voxx::StackMessage&) {});
  if (!stack.open(path))
  {
    if (stack.error().empty())
    {
      __builtin_trap(); // a failure must say why
    }
    return 0;
  }
  const voxx::StackInfo& info = stack.info();
  std::uint64_t h = size ? hash(data, size) : 0;
  voxx::ReadRequest request;
  request.timeStep = info.timeSteps > 1 ? static_cast<int>(h % info.timeSteps) : 0;
  h /= 7;
  for (int c = 0; c < info.channels && c < 8; ++c)
  {
    request.channelEnabled.push_back(((h >> c) & 1) || c == 0);
  }
  h >>= 8;
  for (int a = 0; a < 3; ++a)
  {
    request.resample[a] = 1 + static_cast<int>(h % 3);
    h /= 3;
  }
  request.mode = (h & 1) ? voxx::ResampleMode::Nearest : voxx::ResampleMode::Mean;
  request.flipY = (h >> 1) & 1;
  h >>= 2;
  int dims[3];
  voxx::TiffStack::output_dimensions(info, request.resample, dims);
  if ((h & 1) && dims[0] > 0 && dims[1] > 0 && dims[2] > 0)
  {
    h >>= 1;
    request.extent.resize(6);
    for (int a = 0; a < 3; ++a)
    {
      const int lo = static_cast<int>(h % dims[a]);
      h /= 7;
      const int hi = lo + static_cast<int>(h % (dims[a] - lo));
      h /= 7;
      request.extent[2 * a] = lo;
      request.extent[2 * a + 1] = hi;
    }
  }
  const std::uint64_t bytes = stack.output_bytes(request);
  if (bytes == 0 || bytes > (16u << 20))
  {
    return 0; // read() would refuse it with a clear error; nothing to exercise
  }
  std::vector<std::uint8_t> out(bytes);
  if (!stack.read(request, out.data()) && stack.error().empty())
  {
    __builtin_trap();
  }
  return 0;
}
