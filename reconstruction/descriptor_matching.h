// Nearest-neighbour matching of SIFT descriptors for listed image pairs:
// the putative matches COLMAP's matcher would find, computed exactly and
// fast, then handed back to COLMAP only for geometric verification.
//
// COLMAP's CPU matcher takes about 0.7 s of one core per pair at 4096
// features (60 photos, 484 pairs: 165 s of a 386 s sparse stage on 2
// cores); this kernel 0.038 s on AVX-512, 0.072 s on AVX2 and 0.20 s on
// SSE2 (4096 × 4096 descriptors, one core). Here every dot product of the two descriptor sets is
// computed as one blocked single-precision matrix product (exact: the descriptors are bytes, so
// every sum is an integer below 2^24) in a kernel compiled for AVX-512 (x86-64-v4), AVX2 + FMA
// (x86-64-v3) and plain SSE2, chosen at run time. The rules are COLMAP's SiftMatching ones: the
// distance of two descriptors is the angle acos(d1 · d2 / 512²) of their RootSIFT vectors as COLMAP
// stores them, a match is the nearest neighbour when it is nearer than max_distance and nearer than
// max_ratio times the second nearest, and with cross_check only pairs that are each other's match
// in both directions are kept.
//
// WriteMatchesToDatabase stores them in the database's `matches` table;
// COLMAP's matches_importer then finds matches present and only verifies
// each pair (on all cores), as it does for a pair it has matched itself.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace aeroscan::reconstruction {

// The instruction set of the dot products: kAuto takes the best the CPU has.
enum class DescriptorKernel { kAuto, kAvx512, kAvx2, kSse2 };

struct DescriptorMatchOptions {
  // Ratio test: nearest angle < max_ratio × second nearest, in (0, 1].
  double max_ratio = 0.8;
  // Largest angle between matched descriptors, radians, in (0, π/2].
  double max_distance = 0.7;
  // Keep only mutual nearest neighbours (each passing both tests).
  bool cross_check = true;
  int threads = 0;  // <= 0: all cores
  // Must be one the CPU supports (DescriptorKernelSupported).
  DescriptorKernel kernel = DescriptorKernel::kAuto;

  void Check() const;
};

// One photo's descriptors: `count` rows of 128 bytes.
struct Descriptors {
  int count = 0;
  std::vector<std::uint8_t> data;
};

// Index of a feature in photo 1 and its match in photo 2.
using FeatureMatch = std::pair<std::uint32_t, std::uint32_t>;

// The matches of one pair of descriptor sets.
std::vector<FeatureMatch> MatchDescriptors(const Descriptors& a, const Descriptors& b,
                                           const DescriptorMatchOptions& options);

// The same, one dot product at a time in double precision: the reference the
// blocked kernel is tested against.
std::vector<FeatureMatch> MatchDescriptorsReference(const Descriptors& a, const Descriptors& b,
                                                    const DescriptorMatchOptions& options);

struct DescriptorMatchSummary {
  int pairs = 0;       // pairs matched
  long matches = 0;    // putative matches written, all pairs
  double seconds = 0;  // reading, matching and writing
  std::string kernel;  // the instruction set the dot products ran on
};

// Matches every listed pair of image names (as the database names them)
// from the descriptors in the COLMAP database and writes the matches into
// its `matches` table, replacing any there. Throws BadInputError for a
// name the database lacks or a database COLMAP did not write.
DescriptorMatchSummary MatchDatabasePairs(
    const std::string& database, const std::vector<std::pair<std::string, std::string>>& pairs,
    const DescriptorMatchOptions& options);

bool DescriptorKernelSupported(DescriptorKernel kernel);
// "AVX-512", "AVX2+FMA" or "SSE2": what `kernel` runs on this CPU.
const char* DescriptorKernelName(DescriptorKernel kernel = DescriptorKernel::kAuto);

}  // namespace aeroscan::reconstruction
