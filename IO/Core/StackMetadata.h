// Page order and physical size of a TIFF stack from its ImageDescription (ImageJ or OME-XML).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace voxx
{

struct StackLayout
{
  enum Kind
  {
    Plain,  // no usable metadata: every page is one z slice
    ImageJ, // "ImageJ=..." key=value description
    OME     // OME-XML
  };
  Kind kind = Plain;
  int sizeX = 0, sizeY = 0; // OME only (ImageJ does not store them)
  int sizeC = 1;            // channel pages (channels stored as separate pages)
  int sizeZ = 1;
  int sizeT = 1;
  // Page index = c * strideC + z * strideZ + t * strideT.
  std::size_t strideC = 0, strideZ = 1, strideT = 0;
  bool hasPhysicalSize = false;
  double spacing[3] = { 1, 1, 1 }; // micrometres when `unit` is "um"
  std::string unit = "pixel";
  double unitScale = 1.0;   // micrometres per unit of the file (ImageJ x/y come from 1/XResolution)
  double timeInterval = 0;  // seconds, when given
  // ImageJ only: the file has one directory but `images=` says this many images, stored one
  // after the other (ImageJ's layout for stacks over 4 GB). 0 = not the case.
  std::size_t contiguousImages = 0;
  std::vector<std::string> warnings;
};

// Micrometres per `unit` ("um", "micron", "µm", "\u00B5m", "nm", "mm", "cm", "m", "inch", "Å"...).
// Returns false for an unknown unit or "pixel".
bool micrometres_per_unit(const std::string& unit, double& scale);

// `pages`: image pages in the file; `samplesPerPage`: channels stored inside each page.
// Returns false (with `error`) when the metadata contradicts the pages.
bool parse_stack_layout(const std::string& description, std::size_t pages, int samplesPerPage,
  StackLayout& layout, std::string& error);

} // namespace voxx
