#include "StackMetadata.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

namespace voxx
{

namespace
{
std::string trim(const std::string& s)
{
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b])))
    ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1])))
    --e;
  return s.substr(b, e - b);
}

bool to_int(const std::string& s, long long& v)
{
  if (s.empty())
    return false;
  char* end = nullptr;
  v = std::strtoll(s.c_str(), &end, 10);
  return end && *end == '\0';
}

bool to_double(const std::string& s, double& v)
{
  if (s.empty())
    return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && std::isfinite(v);
}

// Sizes are bounded so that products of them cannot overflow.
constexpr long long kMaxDim = 1LL << 24;

bool parse_imagej(const std::string& d, std::size_t pages, StackLayout& L, std::string& error)
{
  std::map<std::string, std::string> kv;
  std::istringstream in(d);
  std::string line;
  while (std::getline(in, line))
  {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos)
      continue;
    kv[trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
  }
  auto get_int = [&](const char* key, long long def, long long& v) -> bool {
    auto it = kv.find(key);
    if (it == kv.end())
    {
      v = def;
      return true;
    }
    if (!to_int(it->second, v) || v < 1 || v > kMaxDim)
    {
      error = std::string("ImageJ metadata: invalid ") + key + "=" + it->second;
      return false;
    }
    return true;
  };
  long long images, channels, slices, frames;
  if (!get_int("images", (long long)pages, images) || !get_int("channels", 1, channels) ||
    !get_int("frames", 1, frames))
    return false;
  if (!get_int("slices", std::max(1LL, images / std::max(1LL, channels * frames)), slices))
    return false;
  if (channels * slices * frames != images)
  {
    error = "ImageJ metadata: channels=" + std::to_string(channels) + " x slices=" +
      std::to_string(slices) + " x frames=" + std::to_string(frames) + " does not equal images=" +
      std::to_string(images);
    return false;
  }
  // ImageJ writes files over 4 GB with one directory and all images stored contiguously after
  // the first one's data; the caller checks that the data really is there.
  if (pages == 1 && images > 1)
  {
    L.contiguousImages = std::size_t(images);
  }
  else if (std::size_t(images) != pages)
  {
    error = "ImageJ metadata says images=" + std::to_string(images) + " but the file holds " +
      std::to_string(pages) + " pages";
    return false;
  }
  L.kind = StackLayout::ImageJ;
  L.sizeC = int(channels);
  L.sizeZ = int(slices);
  L.sizeT = int(frames);
  // ImageJ's order is XYCZT: channel fastest.
  L.strideC = 1;
  L.strideZ = std::size_t(channels);
  L.strideT = std::size_t(channels * slices);

  std::string unit = kv.count("unit") ? kv["unit"] : std::string();
  double scale = 1;
  if (!unit.empty() && micrometres_per_unit(unit, scale))
  {
    L.hasPhysicalSize = true;
    L.unit = "um";
    L.unitScale = scale;
  }
  else if (!unit.empty() && unit != "pixel" && unit != "pixels")
  {
    L.warnings.push_back("ImageJ unit '" + unit + "' not recognised: spacing kept in that unit");
    L.hasPhysicalSize = true;
    L.unit = unit;
  }
  double z = 1;
  if (kv.count("spacing"))
  {
    if (!to_double(kv["spacing"], z) || !(z > 0))
    {
      L.warnings.push_back("ImageJ spacing=" + kv["spacing"] + " is invalid: using 1");
      z = 1;
    }
    L.hasPhysicalSize = true;
  }
  L.spacing[0] = L.spacing[1] = L.unitScale;
  L.spacing[2] = z * L.unitScale;
  double fi = 0;
  if (kv.count("finterval") && to_double(kv["finterval"], fi) && fi > 0)
    L.timeInterval = fi;
  return true;
}

// Value of attribute `name` inside the tag text `tag`, or empty.
std::string attribute(const std::string& tag, const std::string& name)
{
  std::size_t pos = 0;
  while ((pos = tag.find(name, pos)) != std::string::npos)
  {
    const bool boundary = pos == 0 || std::isspace(static_cast<unsigned char>(tag[pos - 1]));
    std::size_t q = pos + name.size();
    while (q < tag.size() && std::isspace(static_cast<unsigned char>(tag[q])))
      ++q;
    if (boundary && q < tag.size() && tag[q] == '=')
    {
      ++q;
      while (q < tag.size() && std::isspace(static_cast<unsigned char>(tag[q])))
        ++q;
      if (q < tag.size() && (tag[q] == '"' || tag[q] == '\''))
      {
        const char quote = tag[q];
        const std::size_t e = tag.find(quote, q + 1);
        if (e != std::string::npos)
          return tag.substr(q + 1, e - q - 1);
      }
      return std::string();
    }
    pos += name.size();
  }
  return std::string();
}

// The text of the first element named `local` (any namespace prefix), up to its '>'.
std::string find_tag(const std::string& xml, const std::string& local)
{
  std::size_t pos = 0;
  while ((pos = xml.find(local, pos)) != std::string::npos)
  {
    const std::size_t after = pos + local.size();
    const bool endOk = after < xml.size() &&
      (std::isspace(static_cast<unsigned char>(xml[after])) || xml[after] == '>' || xml[after] == '/');
    const bool startOk = pos > 0 && (xml[pos - 1] == '<' || xml[pos - 1] == ':');
    if (startOk && endOk)
    {
      std::size_t b = pos;
      while (b > 0 && xml[b] != '<')
        --b;
      const std::size_t e = xml.find('>', pos);
      return xml.substr(b, e == std::string::npos ? std::string::npos : e - b + 1);
    }
    pos = after;
  }
  return std::string();
}

bool parse_ome(const std::string& d, std::size_t pages, int spp, StackLayout& L, std::string& error)
{
  const std::string px = find_tag(d, "Pixels");
  if (px.empty())
  {
    error = "OME-XML without a Pixels element";
    return false;
  }
  long long v[5];
  const char* names[5] = { "SizeX", "SizeY", "SizeZ", "SizeC", "SizeT" };
  for (int i = 0; i < 5; ++i)
  {
    const std::string s = attribute(px, names[i]);
    if (!to_int(s, v[i]) || v[i] < 1 || v[i] > kMaxDim)
    {
      error = std::string("OME-XML: invalid or missing ") + names[i] + "=\"" + s + "\"";
      return false;
    }
  }
  const std::string order = attribute(px, "DimensionOrder");
  static const char* valid[] = { "XYZCT", "XYZTC", "XYCZT", "XYCTZ", "XYTZC", "XYTCZ" };
  if (std::find(std::begin(valid), std::end(valid), order) == std::end(valid))
  {
    error = "OME-XML: invalid DimensionOrder=\"" + order + "\"";
    return false;
  }
  long long sizeC = v[3];
  if (spp > 1)
  {
    if (sizeC % spp != 0)
    {
      error = "OME-XML: SizeC=" + std::to_string(sizeC) + " is not a multiple of the " +
        std::to_string(spp) + " samples per page";
      return false;
    }
    sizeC /= spp;
  }
  const long long planes = sizeC * v[2] * v[4];
  if (std::size_t(planes) > pages)
  {
    error = "OME-XML describes " + std::to_string(planes) + " planes (SizeC/samples x SizeZ x SizeT) but the file holds " +
      std::to_string(pages) + " pages";
    return false;
  }
  if (std::size_t(planes) < pages)
  {
    L.warnings.push_back("OME-XML describes " + std::to_string(planes) + " planes; the other " +
      std::to_string(pages - std::size_t(planes)) + " pages (other images of the file) are not read");
  }
  L.kind = StackLayout::OME;
  L.sizeX = int(v[0]);
  L.sizeY = int(v[1]);
  L.sizeZ = int(v[2]);
  L.sizeC = int(sizeC);
  L.sizeT = int(v[4]);
  std::size_t stride = 1;
  for (int i = 2; i < 5; ++i)
  {
    const char c = order[i];
    if (c == 'Z')
    {
      L.strideZ = stride;
      stride *= std::size_t(L.sizeZ);
    }
    else if (c == 'C')
    {
      L.strideC = stride;
      stride *= std::size_t(L.sizeC);
    }
    else
    {
      L.strideT = stride;
      stride *= std::size_t(L.sizeT);
    }
  }
  const char* sizeNames[3] = { "PhysicalSizeX", "PhysicalSizeY", "PhysicalSizeZ" };
  bool any = false, allUm = true;
  for (int a = 0; a < 3; ++a)
  {
    const std::string s = attribute(px, sizeNames[a]);
    double value = 0;
    if (s.empty())
    {
      L.spacing[a] = a == 2 && any ? L.spacing[0] : 1.0;
      continue;
    }
    if (!to_double(s, value) || !(value > 0))
    {
      L.warnings.push_back(std::string("OME-XML: invalid ") + sizeNames[a] + "=\"" + s + "\": using 1");
      continue;
    }
    std::string unit = attribute(px, std::string(sizeNames[a]) + "Unit");
    if (unit.empty())
      unit = "\xC2\xB5m"; // the OME schema's default
    double scale = 1;
    if (!micrometres_per_unit(unit, scale))
    {
      L.warnings.push_back("OME-XML unit '" + unit + "' not recognised: value kept as is");
      allUm = false;
      scale = 1;
    }
    L.spacing[a] = value * scale;
    any = true;
  }
  if (any)
  {
    L.hasPhysicalSize = true;
    L.unit = allUm ? "um" : "unknown";
  }
  double dt = 0;
  const std::string ti = attribute(px, "TimeIncrement");
  if (!ti.empty() && to_double(ti, dt) && dt > 0)
  {
    double s = 1;
    const std::string tu = attribute(px, "TimeIncrementUnit");
    if (tu == "ms")
      s = 1e-3;
    else if (tu == "min")
      s = 60;
    else if (tu == "h")
      s = 3600;
    L.timeInterval = dt * s;
  }
  return true;
}
} // namespace

bool micrometres_per_unit(const std::string& unitIn, double& scale)
{
  std::string u = trim(unitIn);
  // ImageJ writes µ as the escape "\u00B5"; some writers use the Greek mu or plain "u".
  const std::pair<const char*, const char*> spell[] = { { "\\u00B5", "u" }, { "\xC2\xB5", "u" },
    { "\xCE\xBC", "u" } };
  for (const auto& sp : spell)
  {
    std::size_t pos;
    while ((pos = u.find(sp.first)) != std::string::npos)
      u.replace(pos, std::string(sp.first).size(), sp.second);
  }
  std::transform(u.begin(), u.end(), u.begin(), [](unsigned char c) { return std::tolower(c); });
  static const std::map<std::string, double> table = { { "um", 1.0 }, { "micron", 1.0 },
    { "microns", 1.0 }, { "micrometer", 1.0 }, { "micrometre", 1.0 }, { "nm", 1e-3 },
    { "nanometer", 1e-3 }, { "pm", 1e-6 }, { "\xC3\x85", 1e-4 }, { "\xE2\x84\xAB", 1e-4 },
    { "angstrom", 1e-4 }, { "mm", 1e3 }, { "millimeter", 1e3 }, { "cm", 1e4 },
    { "centimeter", 1e4 }, { "m", 1e6 }, { "meter", 1e6 }, { "inch", 25400.0 }, { "in", 25400.0 } };
  auto it = table.find(u);
  if (it == table.end())
    return false;
  scale = it->second;
  return true;
}

bool parse_stack_layout(const std::string& description, std::size_t pages, int samplesPerPage,
  StackLayout& layout, std::string& error)
{
  layout = StackLayout();
  const std::string d = trim(description);
  if (d.rfind("ImageJ=", 0) == 0)
  {
    return parse_imagej(d, pages, layout, error);
  }
  if ((d.rfind("<?xml", 0) == 0 || d.rfind("<OME", 0) == 0) && d.find("OME") != std::string::npos)
  {
    return parse_ome(d, pages, samplesPerPage, layout, error);
  }
  return true;
}

} // namespace voxx
