// VolumeView: a non-owning view of an interleaved scalar volume, shared by the Rendering core.
//
// Layout: x fastest, then y, then z; `components` samples per voxel, interleaved. This is the
// layout of a VTK image's AOS point-data array and of the IO core's reader output, so a view can
// be made of either without copying.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace voxx
{

// The sample types the Rendering core reads. The order matches voxx::SampleType of the IO core
// (IO/Core/TiffStack.h), so one converts to the other with a static_cast; the Rendering core does
// not include the IO core because modules do not depend sideways.
enum class ScalarType
{
  UInt8,
  Int8,
  UInt16,
  Int16,
  UInt32,
  Int32,
  Float32,
  Float64
};
std::size_t scalar_type_size(ScalarType t);
const char* scalar_type_name(ScalarType t);

// Maps a C++ sample type onto its ScalarType (scalar_type_of<std::uint16_t>() == UInt16).
template <typename T>
constexpr ScalarType scalar_type_of();
template <>
constexpr ScalarType scalar_type_of<std::uint8_t>() { return ScalarType::UInt8; }
template <>
constexpr ScalarType scalar_type_of<std::int8_t>() { return ScalarType::Int8; }
template <>
constexpr ScalarType scalar_type_of<std::uint16_t>() { return ScalarType::UInt16; }
template <>
constexpr ScalarType scalar_type_of<std::int16_t>() { return ScalarType::Int16; }
template <>
constexpr ScalarType scalar_type_of<std::uint32_t>() { return ScalarType::UInt32; }
template <>
constexpr ScalarType scalar_type_of<std::int32_t>() { return ScalarType::Int32; }
template <>
constexpr ScalarType scalar_type_of<float>() { return ScalarType::Float32; }
template <>
constexpr ScalarType scalar_type_of<double>() { return ScalarType::Float64; }

// Calls `f(T{})` with T the C++ type of `t`. One level of dispatch only: callers that need two
// types convert one of them first (double template dispatch multiplies compile times).
template <typename Functor>
decltype(auto) dispatch_scalar_type(ScalarType t, Functor&& f)
{
  switch (t)
  {
    case ScalarType::UInt8:
      return f(std::uint8_t{});
    case ScalarType::Int8:
      return f(std::int8_t{});
    case ScalarType::UInt16:
      return f(std::uint16_t{});
    case ScalarType::Int16:
      return f(std::int16_t{});
    case ScalarType::UInt32:
      return f(std::uint32_t{});
    case ScalarType::Int32:
      return f(std::int32_t{});
    case ScalarType::Float32:
      return f(float{});
    case ScalarType::Float64:
    default:
      return f(double{});
  }
}

struct VolumeView
{
  const void* data = nullptr;
  ScalarType type = ScalarType::UInt8;
  std::array<int, 3> dims = { { 0, 0, 0 } };
  int components = 1;

  std::size_t voxel_count() const
  {
    return static_cast<std::size_t>(this->dims[0] > 0 ? this->dims[0] : 0) *
      static_cast<std::size_t>(this->dims[1] > 0 ? this->dims[1] : 0) *
      static_cast<std::size_t>(this->dims[2] > 0 ? this->dims[2] : 0);
  }
};

// Convenience constructor for typed data.
template <typename T>
VolumeView make_volume_view(const T* data, int nx, int ny, int nz, int components = 1)
{
  VolumeView v;
  v.data = data;
  v.type = scalar_type_of<T>();
  v.dims = { { nx, ny, nz } };
  v.components = components;
  return v;
}

} // namespace voxx
