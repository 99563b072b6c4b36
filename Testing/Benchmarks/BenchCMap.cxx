// voxx-bench-cmap: the minimal combinatorial map core (Filters/Core/CMap) on synthetic label
// volumes and a nuclei-phantom segmentation, one case per process (so that peak memory is that
// case's alone). Driven by Documentation/benchmarks/cmap/run_cmap_benchmark.py (issue 5).
//
//   voxx-bench-cmap versions
//   voxx-bench-cmap labels --scene few|voronoi1000|noise --n N [--repeats 3] [--alphabet 4]
//                   [--seeds 1000] [--seed 1] [--write-labels PATH] [--max-darts auto|D] [--no-cells]
//   voxx-bench-cmap segment [--dims 256,256,64] [--nuclei 40] [--touching 0|1] [--snr S|inf]
//                   [--threshold T] [--sigma 1] [--min-size 100] [--seed 1] [--max-darts auto|D]
//                   [--split 0|1]  (then voxx::split_touching_regions, timed with the segmentation)
//                   [--preserve-topology 0|1]  (MergeSettings::preserveTopology)
//
// labels: an N^3 uint16 label volume made in the process (untimed):
//   few          8 axis-aligned ellipsoids painted in order (later ones overwrite), three nested
//                inside one another, the others overlapping them or each other; label 0 around;
//   voronoi1000  Voronoi cells (voxel centres, Euclidean, ties to the lower seed) of `seeds`
//                seeds on a jittered s x s x s grid (s = round(cbrt(seeds)), each seed uniform in
//                the middle 70 % of its grid cell); every voxel tests only the seeds that can be
//                nearest anywhere in its grid cell (a per-cell candidate list, exact);
//   noise        an independent uniform label in 0..alphabet-1 per voxel (hashed, deterministic).
// Then, on the same data in this one process, each stage `repeats` times (outputs allocated
// afresh each run, as a caller would; the first run of each stage is the one whose memory is
// measured): label_regions (6-connected components into an int32 region image: timed beside
// scipy's labelling, then freed; the map does not need it), intervoxel_matrix_of_labels with 1
// thread and with threads = 0 (all cores), MinimalMap::build_from_labels (taking the matrix,
// reading the labels), region_topology (from the map's matrix, no region image), and once the
// cell counts (CombinatorialMap3::count_cells, 0..3).
// Memory (blocks of 1 MiB and more mapped on their own, so that a freed one leaves the resident
// size): VmRSS after the input exists is the baseline; before each stage's first run the peak
// (VmHWM) is reset (clear_refs 5); the pipeline peak is the largest peak of the matrix, build
// and topology stages (label_regions, not part of the way to the map, is reported on its own),
// and "beyond the input" is that minus the baseline, per voxel. The timing repeats of the build
// keep a second map alive and are not part of any memory figure.
// --max-darts auto caps MapOptions::maximumDarts at what half of MemAvailable holds at the build's
// measured cost per dart (kBuildBytesPerDart, temporaries included), so that a map too big for
// the machine is refused by the library's own check rather than killed by the kernel; the
// library default (2^28) is used when it is smaller. A refusal is reported in the JSON
// ("map_ok": false, "map_error"), with the dart count it names.
//
// segment: a 1-channel NucleiPhantom (its ground-truth labels kept), optionally Gaussian-smoothed
// (voxx::convolve, sigma in voxels on every axis, mirror borders, float output), then
// voxx::segment_by_intensity(threshold, minimumRegionSize). SNR is peak signal over the noise
// standard deviation at the peak: peakIntensity / sqrt(g (background + peakIntensity) +
// readNoise^2) with g = peakIntensity / peakPhotons, so peakPhotons is solved from the SNR asked.
// Metrics (against the phantom's labels): foreground = the regions whose mean value (of the
// image that was segmented) is above background + peakIntensity / 2 (the midpoint between the
// background and the full-brightness peak); foreground Dice; objects = foreground regions, count
// error = |objects - nuclei| / nuclei; per-object Dice = for each true nucleus the Dice with the
// foreground region that overlaps it most (0 if none), averaged over nuclei; matched = nuclei
// whose best region has Dice > 0.5 and is the best region of no other nucleus.
//
// Prints one JSON object on stdout.
#include "CMap/DirectionCode.h"
#include "CMap/MinimalMap.h"
#include "CMap/RegionMerging.h"
#include "CMap/RegionSplitting.h"
#include "CMap/RegionStatistics.h"
#include "Convolution/Convolution.h"
#include "Phantom/NucleiPhantom.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <malloc.h> // mallopt (glibc)

#include "BenchUtil.h"
#include "CMapScenes.h"

using namespace voxx_bench;

namespace
{

// Peak bytes per level-3 dart of MinimalMap::build (slot lists, two hash tables, the map itself,
// the surfel union-find), measured on noise volumes: about 130-135 B at 64^3 and 128^3 (3.8 GB
// for the 29.6 M darts of 128^3 noise); rounded up for headroom.
constexpr double kBuildBytesPerDart = 200.0;

double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

long mem_available_kib()
{
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, 13, "MemAvailable:") == 0)
      return std::strtol(line.c_str() + 13, nullptr, 10);
  return -1;
}

struct Args
{
  std::map<std::string, std::string> kv;
  bool has(const std::string& k) const { return kv.count(k) != 0; }
  std::string get(const std::string& k, const std::string& d) const
  {
    auto it = kv.find(k);
    return it == kv.end() ? d : it->second;
  }
  double num(const std::string& k, double d) const
  {
    auto it = kv.find(k);
    return it == kv.end() ? d : std::atof(it->second.c_str());
  }
};

bool parse_args(int argc, char** argv, int first, Args& a)
{
  for (int i = first; i < argc; ++i)
  {
    std::string k = argv[i];
    if (k.compare(0, 2, "--") != 0)
      return false;
    k = k.substr(2);
    if (k == "no-cells" || k == "diagnose")
    {
      a.kv[k] = "1";
      continue;
    }
    if (i + 1 >= argc)
      return false;
    a.kv[k] = argv[++i];
  }
  return true;
}


// ---- timing helpers --------------------------------------------------------------------------
struct Stage
{
  std::vector<double> seconds;
  double peakExtraMiB = 0; // first run: VmHWM - VmRSS before it
  long hwmKiB = 0;         // first run: VmHWM (absolute)
  long beforeKiB = 0;      // first run: VmRSS before it
  double median() const
  {
    if (seconds.empty())
      return 0;
    std::vector<double> s = seconds;
    std::sort(s.begin(), s.end());
    return s[s.size() / 2];
  }
};

// Runs f(run index) `repeats` times; the first run is measured for memory.
template <class F>
bool run_stage(Stage& st, int repeats, F f)
{
  for (int r = 0; r < repeats; ++r)
  {
    long before = 0;
    if (r == 0)
    {
      before = status_kib("VmRSS");
      st.beforeKiB = before;
      reset_peak_rss();
    }
    const double t0 = now();
    const bool ok = f(r);
    st.seconds.push_back(now() - t0);
    if (r == 0)
    {
      st.hwmKiB = status_kib("VmHWM");
      st.peakExtraMiB = (st.hwmKiB - before) / 1024.0;
    }
    if (!ok)
      return false;
  }
  return true;
}

std::string stage_json(const Stage& st, double voxels)
{
  std::ostringstream o;
  char buf[96];
  std::snprintf(buf, sizeof buf, "{\"seconds_median\": %.5f, \"seconds_all\": [", st.median());
  o << buf;
  for (std::size_t i = 0; i < st.seconds.size(); ++i)
  {
    std::snprintf(buf, sizeof buf, "%s%.5f", i ? ", " : "", st.seconds[i]);
    o << buf;
  }
  std::snprintf(buf, sizeof buf, "], \"peak_extra_mib\": %.1f", st.peakExtraMiB);
  o << buf;
  if (voxels > 0 && st.median() > 0)
  {
    std::snprintf(buf, sizeof buf, ", \"mvoxels_per_s\": %.1f", voxels / st.median() / 1e6);
    o << buf;
  }
  o << "}";
  return o.str();
}

std::uint64_t max_darts_option(const Args& a, std::string& rule)
{
  const std::uint64_t libDefault = voxx::MapOptions{}.maximumDarts;
  const std::string v = a.get("max-darts", "auto");
  if (v != "auto")
  {
    rule = "given on the command line";
    return std::uint64_t(std::strtoull(v.c_str(), nullptr, 10));
  }
  const long avail = mem_available_kib();
  if (avail <= 0)
  {
    rule = "library default (MemAvailable unknown)";
    return libDefault;
  }
  const std::uint64_t fit = std::uint64_t(double(avail) * 1024.0 * 0.5 / kBuildBytesPerDart);
  if (fit < libDefault)
  {
    char buf[160];
    std::snprintf(buf, sizeof buf, "auto: half of MemAvailable (%.1f GiB) / %.0f B per dart",
      avail / 1048576.0, kBuildBytesPerDart);
    rule = buf;
    return fit;
  }
  rule = "auto: library default (smaller than what memory holds)";
  return libDefault;
}

std::uint64_t darts_in_message(const std::string& m)
{
  const std::string key = "would have ";
  const std::size_t p = m.find(key);
  return p == std::string::npos ? 0 : std::uint64_t(std::strtoull(m.c_str() + p + key.size(), nullptr, 10));
}

// ---- labels mode -----------------------------------------------------------------------------
int run_labels(const Args& a)
{
  const std::string scene = a.get("scene", "");
  const int n = int(a.num("n", 128));
  const int repeats = std::max(1, int(a.num("repeats", 3)));
  const int alphabet = std::max(2, std::min(65535, int(a.num("alphabet", 4))));
  const std::uint32_t seed = std::uint32_t(a.num("seed", 1));
  if (n < 4 || n > 2048 || (scene != "few" && scene != "voronoi1000" && scene != "noise"))
  {
    std::fprintf(stderr, "labels: need --scene few|voronoi1000|noise and --n 4..2048\n");
    return 2;
  }
  const std::size_t voxels = std::size_t(n) * n * n;
  const int dims[3] = { n, n, n };
  const int hw = int(std::max(1u, std::thread::hardware_concurrency()));

  double t0 = now();
  std::vector<std::uint16_t> labels(voxels);
  int seedsUsed = 0;
  if (scene == "few")
    scene_few(n, labels);
  else if (scene == "voronoi1000")
    scene_voronoi(n, int(a.num("seeds", 1000)), seed, labels, seedsUsed);
  else
    scene_noise(n, alphabet, seed, labels);
  const double genSeconds = now() - t0;
  std::vector<char> present(65536, 0);
  for (std::uint16_t l : labels)
    present[l] = 1;
  const long distinct = std::count(present.begin(), present.end(), 1);
  std::vector<char>().swap(present);
  if (a.has("write-labels"))
  {
    std::ofstream f(a.get("write-labels", ""), std::ios::binary);
    f.write(reinterpret_cast<const char*>(labels.data()), std::streamsize(voxels * sizeof(std::uint16_t)));
    if (!f)
    {
      std::fprintf(stderr, "cannot write %s\n", a.get("write-labels", "").c_str());
      return 1;
    }
  }

  std::string rule;
  voxx::MapOptions opt;
  opt.maximumDarts = max_darts_option(a, rule);
  voxx::MapOptions opt1 = opt, opt0 = opt;
  opt1.numberOfThreads = 1;
  opt0.numberOfThreads = 0;

  const long baseKiB = status_kib("VmRSS");
  const bool peakOk = reset_peak_rss();
  std::string error;

  // 1. 6-connected components (for the comparison with scipy; freed again).
  Stage sLabel;
  std::int32_t N = 0;
  run_stage(sLabel, repeats, [&](int) {
    std::vector<std::int32_t> out;
    std::int32_t count = 0;
    const voxx::MapStatus st = voxx::label_regions(labels.data(), dims, out, count, opt);
    if (!st.ok)
      error = "label_regions: " + st.message;
    N = count;
    return st.ok;
  });
  // 2. Intervoxel matrix, 1 thread then all cores (the matrix of the last kept).
  Stage sM1, sM0;
  std::vector<std::uint8_t> matrix;
  bool ok = error.empty();
  for (int pass = 0; ok && pass < 2; ++pass)
  {
    Stage& st = pass == 0 ? sM1 : sM0;
    ok = run_stage(st, repeats, [&](int r) {
      std::vector<std::uint8_t> m;
      const voxx::MapStatus s = voxx::intervoxel_matrix_of_labels(labels.data(), dims, m, pass == 0 ? opt1 : opt0);
      if (!s.ok)
        error = "intervoxel_matrix_of_labels: " + s.message;
      if (pass == 1 && r == 0)
        matrix = std::move(m);
      return s.ok;
    });
  }
  // 3. The minimal map: the first build takes the matrix itself (moved, as a caller would).
  Stage sBuild, sTopo, sCells;
  voxx::MinimalMap map;
  bool mapOk = false;
  std::string mapError;
  std::uint64_t refusedDarts = 0;
  std::vector<std::uint8_t> matrixKeep;
  if (ok)
  {
    run_stage(sBuild, 1, [&](int) {
      const voxx::MapStatus s = map.build_from_labels(labels.data(), dims, std::move(matrix), opt);
      mapOk = s.ok;
      mapError = s.message;
      return s.ok;
    });
    if (!mapOk)
      refusedDarts = darts_in_message(mapError);
  }
  long mapRetainedKiB = 0;
  if (mapOk)
  {
    mapRetainedKiB = status_kib("VmRSS") - baseKiB;
    matrixKeep = map.matrix();
    for (int r = 1; r < repeats; ++r)
    {
      voxx::MinimalMap other;
      std::vector<std::uint8_t> m = matrixKeep; // the map's matrix: the same map again
      const double t = now();
      other.build_from_labels(labels.data(), dims, std::move(m), opt);
      sBuild.seconds.push_back(now() - t);
    }
    std::vector<std::uint8_t>().swap(matrixKeep);
  }
  // 4. Topology per region (from the first map).
  std::vector<voxx::RegionTopology> topo;
  if (mapOk)
    run_stage(sTopo, repeats, [&](int) {
      topo = map.region_topology();
      return true;
    });
  // 5. Cells of the map, once.
  std::size_t cells[4] = { 0, 0, 0, 0 };
  const bool doCells = mapOk && !a.has("no-cells");
  if (doCells)
    run_stage(sCells, 1, [&](int) {
      for (int i = 0; i < 4; ++i)
        cells[i] = map.map().count_cells(i);
      return true;
    });

  // 6. The direction code of the map's edges: encoded, then decoded onto the image's matrix (made
  // again from the labels) and compared with the map's own matrix.
  voxx::DirectionCode code;
  double encodeSeconds = 0, decodeSeconds = 0;
  bool codeOk = false, codeSame = false;
  std::string codeError;
  if (mapOk)
  {
    double t = now();
    voxx::MapStatus s = voxx::encode_directions(map, code);
    encodeSeconds = now() - t;
    if (s.ok)
    {
      std::vector<std::uint8_t> m;
      s = voxx::intervoxel_matrix_of_labels(labels.data(), dims, m, opt);
      if (s.ok)
      {
        t = now();
        s = voxx::decode_directions(code, m);
        decodeSeconds = now() - t;
        codeSame = s.ok && m == map.matrix();
      }
    }
    codeOk = s.ok;
    codeError = s.message;
  }

  // The way from the labels to the map and its topology: matrix, build, topology.
  long pipelinePeakKiB = 0;
  for (const Stage* st : { &sM1, &sM0, &sBuild, &sTopo })
    pipelinePeakKiB = std::max(pipelinePeakKiB, st->hwmKiB);
  const double pipelineExtraMiB = (pipelinePeakKiB - baseKiB) / 1024.0;
  const double labelExtraMiB = (sLabel.hwmKiB - baseKiB) / 1024.0;

  // Topology summary.
  std::int64_t sumB1 = 0, sumB2 = 0, enclosed = 0, withTunnels = 0, withCavities = 0;
  int depthMax = 0;
  for (std::size_t r = 1; r < topo.size(); ++r)
  {
    sumB1 += topo[r].betti1;
    sumB2 += topo[r].betti2;
    withTunnels += topo[r].betti1 > 0;
    withCavities += topo[r].betti2 > 0;
    enclosed += topo[r].parent != 0;
    int d = 0;
    for (std::int32_t p = topo[r].parent; p != 0 && d <= int(topo.size()); p = topo[std::size_t(p)].parent)
      ++d;
    depthMax = std::max(depthMax, d);
  }

  const voxx::LevelCounts& c = map.counts();
  const double inMiB = voxels * sizeof(std::uint16_t) / 1048576.0;
  std::printf("{\"mode\": \"labels\", \"scene\": \"%s\", \"n\": %d, \"voxels\": %zu, \"alphabet\": %d, "
              "\"seeds\": %d, \"label_type\": \"uint16\", \"input_mib\": %.1f, \"distinct_labels\": %ld, "
              "\"regions\": %d, \"hardware_threads\": %d, \"repeats\": %d, \"generate_seconds\": %.3f, "
              "\"ok\": %s, \"error\": \"%s\",\n",
    scene.c_str(), n, voxels, scene == "noise" ? alphabet : 0, seedsUsed, inMiB, distinct, N, hw, repeats,
    genSeconds, error.empty() ? "true" : "false", json_escape(error).c_str());
  std::printf(" \"stages\": {\"label_regions\": %s,\n  \"matrix_threads1\": %s,\n  \"matrix_threads0\": %s,\n"
              "  \"build\": %s,\n  \"topology\": %s,\n  \"cells\": %s},\n",
    stage_json(sLabel, double(voxels)).c_str(), stage_json(sM1, double(voxels)).c_str(),
    stage_json(sM0, double(voxels)).c_str(), stage_json(sBuild, 0).c_str(), stage_json(sTopo, 0).c_str(),
    stage_json(sCells, 0).c_str());
  std::printf(" \"map_ok\": %s, \"map_error\": \"%s\", \"max_darts\": %llu, \"max_darts_rule\": \"%s\", "
              "\"library_max_darts\": %llu, \"refused_darts\": %llu,\n",
    mapOk ? "true" : "false", json_escape(mapError).c_str(), (unsigned long long)opt.maximumDarts,
    json_escape(rule).c_str(), (unsigned long long)voxx::MapOptions{}.maximumDarts,
    (unsigned long long)refusedDarts);
  std::printf(" \"darts\": {\"level0\": %llu, \"level1\": %llu, \"level2\": %llu, \"level3\": %llu}, "
              "\"surfels\": %llu, \"kept_linels\": %llu, \"fictive_linels\": %llu, \"vertices\": %llu, "
              "\"map_faces\": %zu, \"cells\": {\"counted\": %s, \"vertices\": %zu, \"edges\": %zu, "
              "\"faces\": %zu, \"volumes\": %zu},\n",
    (unsigned long long)c.level0, (unsigned long long)c.level1, (unsigned long long)c.level2,
    (unsigned long long)(mapOk ? c.level3 : refusedDarts), (unsigned long long)c.surfels,
    (unsigned long long)c.keptLinels, (unsigned long long)c.fictiveLinels, (unsigned long long)c.vertices,
    map.faces().size(), doCells ? "true" : "false", cells[0], cells[1], cells[2], cells[3]);
  std::printf(" \"topology\": {\"regions\": %zu, \"sum_betti1\": %lld, \"sum_betti2\": %lld, "
              "\"with_tunnels\": %lld, \"with_cavities\": %lld, \"enclosed\": %lld, \"max_depth\": %d},\n",
    topo.empty() ? 0 : topo.size() - 1, (long long)sumB1, (long long)sumB2, (long long)withTunnels,
    (long long)withCavities, (long long)enclosed, depthMax);
  std::printf(" \"direction_code\": {\"ok\": %s, \"error\": \"%s\", \"same_matrix\": %s, \"edges\": %llu, "
              "\"fictive_edges\": %llu, \"symbols\": %llu, \"bytes\": %zu, \"bits_per_voxel\": %.4f, "
              "\"encode_seconds\": %.4f, \"decode_seconds\": %.4f},\n",
    codeOk ? "true" : "false", json_escape(codeError).c_str(), codeSame ? "true" : "false",
    (unsigned long long)code.edges, (unsigned long long)code.fictiveEdges, (unsigned long long)code.numberOfSymbols,
    code.bytes(), 8.0 * double(code.bytes()) / double(voxels), encodeSeconds, decodeSeconds);
  std::printf(" \"memory\": {\"peak_valid\": %s, \"baseline_rss_mib\": %.1f, \"pipeline_peak_rss_mib\": %.1f, "
              "\"pipeline_extra_mib\": %.1f, \"extra_bytes_per_voxel\": %.2f, "
              "\"label_regions_extra_bytes_per_voxel\": %.2f, \"build_extra_bytes_per_voxel\": %.2f, "
              "\"retained_after_build_mib\": %.1f}}\n",
    peakOk ? "true" : "false", baseKiB / 1024.0, pipelinePeakKiB / 1024.0, pipelineExtraMiB,
    pipelineExtraMiB * 1048576.0 / double(voxels), labelExtraMiB * 1048576.0 / double(voxels),
    sBuild.peakExtraMiB * 1048576.0 / double(voxels),
    mapRetainedKiB / 1024.0);
  return 0;
}

// ---- segment mode ----------------------------------------------------------------------------
int run_segment(const Args& a)
{
  voxx::NucleiPhantomParams p;
  {
    const std::string d = a.get("dims", "256,256,64");
    if (std::sscanf(d.c_str(), "%d,%d,%d", &p.dims[0], &p.dims[1], &p.dims[2]) != 3)
    {
      std::fprintf(stderr, "segment: --dims X,Y,Z\n");
      return 2;
    }
  }
  p.numberOfNuclei = int(a.num("nuclei", 40));
  p.allowTouching = a.num("touching", 0) != 0;
  p.numberOfChannels = 1;
  p.seed = std::uint64_t(a.num("seed", 1));
  const std::string snrText = a.get("snr", "5");
  const double snr = snrText == "inf" ? INFINITY : std::atof(snrText.c_str());
  {
    const double pk = p.peakIntensity, rn = p.readNoise;
    const double g = std::isfinite(snr) ? (pk * pk / (snr * snr) - rn * rn) / (p.background + pk) : 0.0;
    p.peakPhotons = g > 0 ? pk / g : 0.0; // <= 0: noiseless
  }
  const double threshold = a.num("threshold", 200);
  const double sigma = a.num("sigma", 1.0);
  voxx::MergeSettings ms;
  ms.threshold = threshold;
  ms.minimumRegionSize = std::int64_t(a.num("min-size", 100));
  ms.preserveTopology = a.num("preserve-topology", 0) != 0;
  std::string rule;
  voxx::MapOptions opt;
  opt.maximumDarts = max_darts_option(a, rule);

  double t0 = now();
  voxx::NucleiPhantom ph;
  std::string err;
  if (!voxx::generate_nuclei_phantom(p, ph, err))
  {
    std::fprintf(stderr, "phantom: %s\n", err.c_str());
    return 1;
  }
  const double tPhantom = now() - t0;
  const int* dims = ph.dims;
  const std::size_t voxels = std::size_t(dims[0]) * dims[1] * dims[2];

  const long baseKiB = status_kib("VmRSS");
  const bool peakOk = reset_peak_rss();
  // Smoothing (or a plain conversion to float).
  std::vector<float> values(voxels);
  t0 = now();
  if (sigma > 0)
  {
    voxx::ConvolutionSettings cs;
    cs.kernel = voxx::KernelType::Gaussian;
    cs.standardDeviation = { sigma * ph.spacing[0], sigma * ph.spacing[1], sigma * ph.spacing[2] };
    cs.boundary = voxx::BoundaryMode::Mirror;
    cs.spacing = { ph.spacing[0], ph.spacing[1], ph.spacing[2] };
    const voxx::Extent6 whole{ 0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1 };
    voxx::ImageSpan<const std::uint16_t> in{ ph.intensities.data(), whole, 1 };
    voxx::ImageSpan<float> out{ values.data(), whole, 1 };
    const voxx::ConvolutionStatus cst = voxx::convolve(cs, in, whole, out);
    if (!cst.ok)
    {
      std::fprintf(stderr, "convolve: %s\n", cst.error.c_str());
      return 1;
    }
  }
  else
    for (std::size_t i = 0; i < voxels; ++i)
      values[i] = float(ph.intensities[i]);
  const double tSmooth = now() - t0;

  std::vector<std::int32_t> regions;
  std::int32_t N = 0;
  voxx::MergeReport rep;
  t0 = now();
  voxx::MapStatus st = voxx::segment_by_intensity(values.data(), dims, ms, opt, regions, N, rep);
  const bool split = a.num("split", 0) != 0;
  voxx::SplitReport splitReport;
  if (st.ok && split)
  {
    const voxx::SplitSettings ss = voxx::split_settings_for(ms.minimumRegionSize, ph.spacing);
    st = voxx::split_touching_regions(regions, N, dims, ss, opt, splitReport);
  }
  const double tSeg = now() - t0;
  const double peakMiB = (status_kib("VmHWM") - baseKiB) / 1024.0;

  // Metrics.
  const double midpoint = p.background + p.peakIntensity / 2;
  std::int32_t G = 0;
  for (std::int32_t l : ph.labels)
    G = std::max(G, l);
  std::vector<std::int64_t> gtSize(std::size_t(G) + 1, 0);
  for (std::int32_t l : ph.labels)
    gtSize[std::size_t(l)]++;
  std::int64_t gtObjects = 0;
  for (std::int32_t g = 1; g <= G; ++g)
    gtObjects += gtSize[std::size_t(g)] > 0;
  double dice = 0, meanObjDice = 0, countError = 0;
  std::int64_t predObjects = 0, matched = 0, fgPred = 0, fgTrue = 0, fgBoth = 0;
  if (st.ok)
  {
    std::vector<voxx::RegionStats> rs;
    voxx::region_statistics(regions.data(), N, dims, values.data(), 1, 0, rs);
    std::vector<char> fg(std::size_t(N) + 1, 0);
    for (std::int32_t r = 1; r <= N; ++r)
    {
      fg[std::size_t(r)] = rs[std::size_t(r)].mean() > midpoint;
      predObjects += fg[std::size_t(r)];
    }
    std::unordered_map<std::uint64_t, std::int64_t> overlap;
    for (std::size_t i = 0; i < voxels; ++i)
    {
      const bool pf = fg[std::size_t(regions[i])] != 0;
      const std::int32_t g = ph.labels[i];
      fgPred += pf;
      fgTrue += g > 0;
      fgBoth += pf && g > 0;
      if (pf && g > 0)
        overlap[(std::uint64_t(g) << 32) | std::uint32_t(regions[i])]++;
    }
    dice = fgPred + fgTrue > 0 ? 2.0 * fgBoth / double(fgPred + fgTrue) : 1.0;
    std::vector<std::int64_t> bestOv(std::size_t(G) + 1, 0);
    std::vector<std::int32_t> best(std::size_t(G) + 1, 0);
    for (const auto& kv : overlap)
    {
      const std::size_t g = std::size_t(kv.first >> 32);
      const std::int32_t r = std::int32_t(kv.first & 0xFFFFFFFFu);
      if (kv.second > bestOv[g] || (kv.second == bestOv[g] && r < best[g]))
      {
        bestOv[g] = kv.second;
        best[g] = r;
      }
    }
    std::unordered_map<std::int32_t, int> usedBy;
    for (std::int32_t g = 1; g <= G; ++g)
      if (best[std::size_t(g)] > 0)
        usedBy[best[std::size_t(g)]]++;
    double sum = 0;
    for (std::int32_t g = 1; g <= G; ++g)
    {
      if (gtSize[std::size_t(g)] == 0)
        continue;
      const std::int32_t r = best[std::size_t(g)];
      const double d = r > 0
        ? 2.0 * bestOv[std::size_t(g)] / double(gtSize[std::size_t(g)] + rs[std::size_t(r)].voxels)
        : 0.0;
      sum += d;
      matched += (d > 0.5 && usedBy[r] == 1);
    }
    meanObjDice = gtObjects > 0 ? sum / double(gtObjects) : 1.0;
    // --diagnose: the nuclei left sharing one region, with the geometry of each pair (stderr).
    if (a.has("diagnose"))
      for (std::int32_t g = 1; g <= G; ++g)
        for (std::int32_t h = g + 1; h <= G; ++h)
          if (best[std::size_t(g)] > 0 && best[std::size_t(g)] == best[std::size_t(h)])
          {
            const voxx::Nucleus& A = ph.nuclei[std::size_t(g - 1)];
            const voxx::Nucleus& B = ph.nuclei[std::size_t(h - 1)];
            double d2 = 0, ra = 0, rb = 0;
            for (int k = 0; k < 3; ++k)
            {
              d2 += (A.center[k] - B.center[k]) * (A.center[k] - B.center[k]);
              ra += A.semiAxes[k] / 3;
              rb += B.semiAxes[k] / 3;
            }
            const double va = voxx::nucleus_volume(A) / (ph.spacing[0] * ph.spacing[1] * ph.spacing[2]);
            const double vb = voxx::nucleus_volume(B) / (ph.spacing[0] * ph.spacing[1] * ph.spacing[2]);
            std::fprintf(stderr,
              "merged: nuclei %d and %d in region %d: centre distance %.2f um = %.2f of the mean radii' sum "
              "(%.2f + %.2f um); visible %lld of %.0f and %lld of %.0f voxels; centre of one inside the other: "
              "%s; brightness %.2f and %.2f; region: %lld voxels, fill %.3f, z %d-%d\n",
              g, h, best[std::size_t(g)], std::sqrt(d2), std::sqrt(d2) / (ra + rb), ra, rb,
              (long long)gtSize[std::size_t(g)], va, (long long)gtSize[std::size_t(h)], vb,
              voxx::nucleus_radius2(A, B.center.data()) < 1 || voxx::nucleus_radius2(B, A.center.data()) < 1 ? "yes"
                                                                                                            : "no",
              A.brightness[0], B.brightness[0], (long long)rs[std::size_t(best[std::size_t(g)])].voxels,
              voxx::ellipsoid_fill(rs[std::size_t(best[std::size_t(g)])], ph.spacing),
              rs[std::size_t(best[std::size_t(g)])].bounds[4], rs[std::size_t(best[std::size_t(g)])].bounds[5]);
          }
    countError = gtObjects > 0 ? std::abs(double(predObjects - gtObjects)) / double(gtObjects) : 0.0;
  }
  std::printf("{\"mode\": \"segment\", \"dims\": [%d, %d, %d], \"spacing\": [%g, %g, %g], \"voxels\": %zu, "
              "\"nuclei_requested\": %d, \"nuclei\": %lld, \"touching\": %s, \"phantom_warning\": \"%s\", "
              "\"snr\": %s, \"peak_photons\": %.3f, \"peak_intensity\": %g, \"background\": %g, "
              "\"read_noise\": %g, \"threshold\": %g, \"sigma_voxels\": %g, \"min_size\": %lld, "
              "\"midpoint\": %g, \"hardware_threads\": %d,\n",
    dims[0], dims[1], dims[2], ph.spacing[0], ph.spacing[1], ph.spacing[2], voxels, p.numberOfNuclei,
    (long long)gtObjects, p.allowTouching ? "true" : "false", json_escape(ph.warning).c_str(),
    std::isfinite(snr) ? snrText.c_str() : "null", p.peakPhotons, p.peakIntensity, p.background,
    p.readNoise, threshold, sigma, (long long)ms.minimumRegionSize, midpoint,
    int(std::max(1u, std::thread::hardware_concurrency())));
  std::printf(" \"ok\": %s, \"error\": \"%s\", \"phantom_seconds\": %.3f, \"smooth_seconds\": %.4f, "
              "\"segment_seconds\": %.4f, \"initial_regions\": %d, \"final_regions\": %d, "
              "\"threshold_merges\": %lld, \"size_merges\": %lld, \"initial_darts\": %llu, "
              "\"peak_extra_mib\": %.1f, \"peak_valid\": %s, \"max_darts\": %llu,\n",
    st.ok ? "true" : "false", json_escape(st.message).c_str(), tPhantom, tSmooth, tSeg, rep.initialRegions,
    rep.finalRegions, (long long)rep.thresholdMerges, (long long)rep.sizeMerges,
    (unsigned long long)rep.initialDarts, peakMiB, peakOk ? "true" : "false",
    (unsigned long long)opt.maximumDarts);
  std::printf(" \"split\": %s, \"splits\": [%d, %d, %d, %d], \"preserve_topology\": %s, \"topology_refusals\": %lld,\n",
    split ? "true" : "false", splitReport.examined, splitReport.split, splitReport.piecesAdded, splitReport.pairSplits,
    ms.preserveTopology ? "true" : "false", (long long)rep.topologyRefusals);
  std::printf(" \"objects\": %lld, \"count_error\": %.4f, \"dice\": %.4f, \"mean_object_dice\": %.4f, "
              "\"matched\": %lld, \"foreground_true\": %lld, \"foreground_pred\": %lld}\n",
    (long long)predObjects, countError, dice, meanObjDice, (long long)matched, (long long)fgTrue,
    (long long)fgPred);
  return 0;
}

} // namespace

int main(int argc, char** argv)
{
  // Every block of 1 MiB or more is its own mapping, given back when freed: glibc's dynamic
  // threshold would otherwise keep a freed large block (an earlier repeat's output) in the heap,
  // and the resident size would count it in the next stage's peak.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  const std::string mode = argc > 1 ? argv[1] : "";
  Args a;
  if (mode == "versions")
  {
#ifdef __VERSION__
    const char* compiler = __VERSION__;
#else
    const char* compiler = "unknown";
#endif
#ifdef NDEBUG
    const char* ndebug = "true";
#else
    const char* ndebug = "false";
#endif
    std::printf("{\"compiler\": \"%s\", \"ndebug\": %s, \"hardware_threads\": %u, "
                "\"library_max_darts\": %llu, \"build_bytes_per_dart\": %g}\n",
      json_escape(compiler).c_str(), ndebug, std::thread::hardware_concurrency(),
      (unsigned long long)voxx::MapOptions{}.maximumDarts, kBuildBytesPerDart);
    return 0;
  }
  if ((mode != "labels" && mode != "segment") || !parse_args(argc, argv, 2, a))
  {
    std::fprintf(stderr,
      "usage: %s versions\n"
      "       %s labels --scene few|voronoi1000|noise --n N [--repeats 3] [--alphabet 4] [--seeds 1000]\n"
      "              [--seed 1] [--write-labels PATH] [--max-darts auto|D] [--no-cells]\n"
      "       %s segment [--dims 256,256,64] [--nuclei 40] [--touching 0|1] [--snr S|inf]\n"
      "              [--threshold T] [--sigma 1] [--min-size 100] [--seed 1] [--max-darts auto|D]\n"
      "              [--split 0|1]\n",
      argv[0], argv[0], argv[0]);
    return 2;
  }
  return mode == "labels" ? run_labels(a) : run_segment(a);
}
