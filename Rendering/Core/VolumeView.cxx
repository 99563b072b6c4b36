#include "VolumeView.h"

namespace voxx
{

std::size_t scalar_type_size(ScalarType t)
{
  return dispatch_scalar_type(t, [](auto v) { return sizeof(v); });
}

const char* scalar_type_name(ScalarType t)
{
  switch (t)
  {
    case ScalarType::UInt8:
      return "uint8";
    case ScalarType::Int8:
      return "int8";
    case ScalarType::UInt16:
      return "uint16";
    case ScalarType::Int16:
      return "int16";
    case ScalarType::UInt32:
      return "uint32";
    case ScalarType::Int32:
      return "int32";
    case ScalarType::Float32:
      return "float32";
    case ScalarType::Float64:
      return "float64";
  }
  return "unknown";
}

} // namespace voxx
