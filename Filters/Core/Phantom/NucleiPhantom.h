// Synthetic fluorescence-microscopy phantom: ellipsoidal nuclei in a 3D stack, with
// ground-truth labels. Plain C++17, no VTK: the vtkVoxxPhantomSource wrapper calls this.
//
// Image model (all lengths in micrometres, voxel (i,j,k) centred at (i*sx, j*sy, k*sz)):
//   expected gray value  E_c(x) = background + peakIntensity * s_c(x),  s_c in [0, 1]
//   channel 0  nuclear stain:    filled ellipsoid, 0.5*erfc(d / edgeWidth) across the surface
//   channel 1  nuclear envelope: Gaussian shell around the surface (FWHM envelopeThickness)
//   channel 2  puncta:           a few Gaussian spots (sigma punctaSigma) inside each nucleus
//   channel 3  cytoplasm:        diffuse halo of cytoplasmThickness around each nucleus
//   (d = approximate signed distance to the ellipsoid surface, negative inside; each nucleus
//    scales each channel by its own brightness in [1 - brightnessVariation, 1]).
// Noise (when peakPhotons > 0): a camera of gain g = peakIntensity / peakPhotons gray levels
// per photon, so value = g * Poisson(E / g) + Normal(0, readNoise), rounded and clamped to
// uint16. Hence Var = g * E + readNoise^2. peakPhotons <= 0 gives the noiseless E (rounded).
#ifndef voxx_NucleiPhantom_h
#define voxx_NucleiPhantom_h

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace voxx
{

struct NucleiPhantomParams
{
  // Grid: x fastest, then y, then z. Origin at 0.
  int dims[3] = { 128, 128, 48 };
  double spacing[3] = { 0.2, 0.2, 0.5 }; // um

  // Nuclei: each semi-axis drawn uniformly from [radiusMin, radiusMax].
  int numberOfNuclei = 12;
  double radiusMin = 2.0; // um
  double radiusMax = 4.0; // um
  bool randomOrientation = true; // false: semi-axes along x, y, z
  bool allowTouching = false;    // true: nuclei may touch and overlap (dense tissue)
  double minimumGap = 0.0;       // um between surfaces when !allowTouching
  bool requireInside = true;     // whole nucleus inside the volume (else: only its centre)
  int maxPlacementAttempts = 1000; // rejection-sampling tries per nucleus

  // Image formation.
  int numberOfChannels = 2;       // 1..4, see the channel list above
  double peakIntensity = 1000.0;  // noiseless gray value of full signal above background
  double peakPhotons = 200.0;     // photons collected at peakIntensity; <= 0: noiseless
  double readNoise = 2.0;         // gray levels (standard deviation)
  double background = 10.0;       // gray levels
  double brightnessVariation = 0.3; // per-nucleus brightness in [1 - v, 1]
  double edgeWidth = 0.3;         // um, width of the smooth falloff; 0: hard edge
  double envelopeThickness = 0.4; // um, FWHM of the envelope shell
  int punctaPerNucleus = 5;       // channel 2
  double punctaSigma = 0.25;      // um (about a diffraction-limited spot at 0.5 um z steps)
  double cytoplasmThickness = 3.0; // um, channel 3

  bool generateLabels = true;
  std::uint64_t seed = 1;
  // Refuse volumes whose outputs (intensities + labels) would exceed this many bytes.
  std::uint64_t maxOutputBytes = std::uint64_t(4) << 30;
  // Worker threads; 0: std::thread::hardware_concurrency(). The output does not depend on it.
  int numberOfThreads = 0;
};

struct Nucleus
{
  std::int32_t label = 0;                 // 1..N, as in NucleiPhantom::labels
  std::array<double, 3> center{};         // um
  std::array<double, 3> semiAxes{};       // um, along the rotation's columns
  // Row-major 3x3: world = center + rotation * local; columns are the ellipsoid's axes.
  std::array<double, 9> rotation{ 1, 0, 0, 0, 1, 0, 0, 0, 1 };
  std::array<double, 4> brightness{ 1, 1, 1, 1 }; // per channel, in [1 - v, 1]
  std::vector<std::array<double, 3>> puncta;      // spot centres (um), channel 2
};

struct NucleiPhantom
{
  int dims[3] = { 0, 0, 0 };
  double spacing[3] = { 1, 1, 1 };
  int numberOfChannels = 0;
  // dims[0]*dims[1]*dims[2]*numberOfChannels values, channels interleaved per voxel.
  std::vector<std::uint16_t> intensities;
  // dims[0]*dims[1]*dims[2] values (empty unless generateLabels): 0 background, else the label
  // of the nucleus whose ellipsoid contains the voxel centre (overlaps: the deepest one).
  std::vector<std::int32_t> labels;
  std::vector<Nucleus> nuclei;
  std::string warning; // non-empty when fewer nuclei than requested fitted
};

// Progress callback: receives a fraction in [0, 1], is called from the calling thread only,
// and returns false to abort.
using PhantomProgress = std::function<bool(double)>;

// Checks every parameter (ranges, finiteness, output size against maxOutputBytes).
bool validate_nuclei_phantom_params(const NucleiPhantomParams& params, std::string& error);

// Bytes of output the parameters ask for (intensities + labels); 0 when dims are invalid or the
// count overflows 64 bits.
std::uint64_t nuclei_phantom_output_bytes(const NucleiPhantomParams& params);

// Generates the phantom into `out`. Returns false with `error` set on invalid parameters, on
// allocation failure, or when `progress` returns false (error "aborted"); `out` is then empty.
// Deterministic: the same parameters and seed give the same bytes on this platform, whatever
// numberOfThreads.
bool generate_nuclei_phantom(const NucleiPhantomParams& params, NucleiPhantom& out,
  std::string& error, const PhantomProgress& progress = {});

// Same, writing into caller-owned buffers (e.g. a VTK array, without a copy): `intensities`
// must hold voxels*numberOfChannels values, `labels` voxels values or be null (then no labels,
// whatever params.generateLabels). `nuclei` and `warning` receive the placement.
bool generate_nuclei_phantom_into(const NucleiPhantomParams& params, std::uint16_t* intensities,
  std::int32_t* labels, std::vector<Nucleus>& nuclei, std::string& warning, std::string& error,
  const PhantomProgress& progress = {});

// Analytic helpers, used by tests and callers that need the ground-truth geometry.
double nucleus_volume(const Nucleus& nucleus); // 4/3 pi a b c, um^3
// Normalized radius squared: < 1 inside, 1 on the surface.
double nucleus_radius2(const Nucleus& nucleus, const double point[3]);
// True when the two ellipsoids intersect (Perram-Wertheim contact function), optionally with
// each semi-axis grown by `inflate` um.
bool nuclei_overlap(const Nucleus& a, const Nucleus& b, double inflate = 0.0);

} // namespace voxx

#endif
