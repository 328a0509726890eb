// The coverage model of Roberts et al. (ICCV 2017, section 4): the surface is
// represented by area-uniform samples with normals; each sample owns the
// hemisphere around its normal, cut into direction bins; a view that sees a
// sample covers the bins within an angular radius of the direction from the
// sample to the camera. Coverage f(V) = sum over samples and covered bins of
// the bin weight: a weighted set union, hence monotone submodular.
//
// Constants and why:
//  - Bins: a Fibonacci lattice on the unit disc lifted to the hemisphere
//    (Malley's method), so every bin carries the same projected solid angle
//    pi / B. Equal weights make a gain a popcount; projected (cosine) solid
//    angle rewards frontal views, which reconstruct better than grazing ones.
//  - Weight of a bin = (visible area / sample count) / B, so f is in square
//    metres: the area of surface covered from every direction would score its
//    area.
//  - Sample visibility: d_min <= |p - s| <= d_max, angle(n, p - s) below the
//    incidence limit, inside the image, and the segment unoccluded (the
//    sample end nudged 2 cm off the surface along its normal).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "planner/planner_options.h"
#include "scenes/camera.h"
#include "scenes/mesh.h"
#include "scenes/pose.h"
#include "scenes/ray_caster.h"

namespace aeroscan::planner {

struct SurfaceSample {
  Eigen::Vector3d position;
  Eigen::Vector3d normal;  // unit, on the side a camera can see
  int triangle = -1;
};

// Samples of the surface a drone can see: area-uniform positions from
// scenes::SampleSurface (drawn in rounds until `count` are kept, seeded), each
// with both sides of its face as candidates; a side is kept when a ray from
// it escapes the mesh in some direction at least 6 degrees above the horizon
// (a drone above ground can then see it), which drops the insides of closed
// volumes, faces buried in the ground and the undersides of terrain. Samples
// below ground - 0.5 m are dropped. `visible_area_m2` receives the area the
// kept samples represent.
std::vector<SurfaceSample> SampleVisibleSurface(const scenes::Mesh& mesh,
                                                const scenes::RayCaster& caster, int count,
                                                double ground_z, std::uint32_t seed, int threads,
                                                double* visible_area_m2);

// Bin directions in the sample's local frame (z = normal).
std::vector<Eigen::Vector3d> HemisphereBins(int count);

// Per sample: the bins seen at least once (low bits); with two views per
// bin, bins seen twice too (bit b + 32 for bin b < 32).
using BinMask = std::uint64_t;

// `seen` (bins of one view) joining `covered`: the new state, and the bits
// it adds. With views_per_bin 2 this is a saturating count per bin; the
// same MergeBins joins two states (a state's upper bits shift out).
inline BinMask MergeBins(BinMask covered, BinMask seen, int views_per_bin) {
  return views_per_bin == 1 ? covered | seen : covered | seen | ((seen & covered) << 32);
}
inline int NewBits(BinMask covered, BinMask seen, int views_per_bin) {
  const int once = __builtin_popcountll(seen & ~covered);
  return views_per_bin == 1
             ? once
             : once + __builtin_popcountll(seen & covered & ~(covered >> 32) & 0xffffffffull);
}

class CoverageModel {
 public:
  CoverageModel(std::vector<SurfaceSample> samples, double visible_area_m2,
                const PlannerOptions& options, const scenes::Camera& camera,
                const scenes::RayCaster& caster);

  int sample_count() const { return static_cast<int>(samples_.size()); }
  int bin_count() const { return bins_; }
  int views_per_bin() const { return views_per_bin_; }
  // Covered bits a sample counts at most (0 = all); PlannerOptions::sample_bin_cap.
  int bin_cap() const { return bin_cap_; }
  const std::vector<SurfaceSample>& samples() const { return samples_; }
  // Square metres per covered bit.
  double bit_weight() const { return bit_weight_; }
  const scenes::Camera& camera() const { return camera_; }
  int threads() const { return threads_; }
  double max_distance() const { return d_max_; }

  // Bins of sample s covered by a camera at `center`, or 0 when the sample
  // is out of range, beyond the incidence limit or occluded (no frustum test).
  BinMask BinsSeenFrom(int s, const Eigen::Vector3d& center) const;
  // Whether a camera at `center` sees sample s (range, incidence, occlusion;
  // no frustum test).
  bool Sees(int s, const Eigen::Vector3d& center) const;
  // The same with another range limit and incidence limit (cosine).
  bool Sees(int s, const Eigen::Vector3d& center, double max_distance, double cos_incidence) const;
  // Bins covered by a view (frustum included), every sample.
  bool InFrustum(const scenes::Pose& pose, const Eigen::Vector3d& point) const;

  // Per-sample covered bins of a set of views (poses of photos); parallel.
  std::vector<BinMask> Cover(const std::vector<scenes::Pose>& views) const;
  // f of per-sample covered bins, square metres.
  double Value(const std::vector<BinMask>& covered) const;

 private:
  std::vector<SurfaceSample> samples_;
  std::vector<Eigen::Vector3d> tangent_u_, tangent_v_;
  std::vector<Eigen::Vector3d> bin_dirs_;
  int bins_ = 64;
  int views_per_bin_ = 1;
  int bin_cap_ = 0;
  double bit_weight_ = 0;
  double cos_bin_radius_ = 0;
  double cos_incidence_ = 0;
  double d_min_ = 0, d_max_ = 0;
  int threads_ = 0;
  scenes::Camera camera_;
  const scenes::RayCaster& caster_;
};

// Candidate views: positions, and per position the samples it sees with their
// bins (position-level visibility), and a few orientations each with the
// subset of those samples inside its frustum.
struct CandidatePosition {
  Eigen::Vector3d position;
  std::vector<int> seen_samples;   // sample ids
  std::vector<BinMask> seen_bins;  // bins per seen sample
  std::vector<scenes::DroneAttitude> orientations;
  // Per orientation: bitset over seen_samples (inside the frustum; for a
  // stereo strip, inside the frustum of three neighbouring photos and seen
  // from each of them).
  std::vector<std::vector<std::uint64_t>> in_frustum;
  // Stereo strips (PlannerOptions::strip_photos > 1): per orientation, the
  // step from one photo centre to the next (horizontal, across the look);
  // the photos sit at position + k * step, k = -(n-1)/2 .. (n-1)/2.
  std::vector<Eigen::Vector3d> strip_step;
  // Distance from the centre to an end photo, metres (0 for single photos).
  double strip_half_span_m = 0;

  // Photo centres of orientation o, in strip order.
  std::vector<Eigen::Vector3d> PhotoCentres(int o) const;
};

// Whether a straight flight between two points keeps the planner's limits
// (clearance, altitude, geofence); strips failing it are not candidates.
using SegmentFlyable = std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>;

// Computes visibility and orientations for given positions (parallel).
// Orientations: toward the centroid of the seen samples, and toward the
// centroid of those in each of 8 heading sectors (the most populated first),
// pitch clamped to the gimbal range; then nadir and four -60 degree obliques
// (north, east, south, west); `orientations_per_position` in all (up to 9
// aimed ones, 5 fixed ones after them). With strip_photos > 1 each
// orientation becomes a strip whose step is the median seen-sample distance
// times tan(strip_angle_deg); orientations whose strip `flyable` refuses are
// dropped (`flyable` is required then).
std::vector<CandidatePosition> BuildCandidateViews(const std::vector<Eigen::Vector3d>& positions,
                                                   const CoverageModel& model,
                                                   const PlannerOptions& options,
                                                   const SegmentFlyable& flyable = nullptr);

// A view id = (position, orientation).
struct ViewId {
  int position = -1;
  int orientation = -1;
};

struct GreedyResult {
  std::vector<ViewId> chosen;    // in greedy order
  std::vector<long> gains_bits;  // marginal gain of each, covered bits
  long total_bits = 0;           // f in bits
  int evaluations = 0;           // gain evaluations (lazy saves most)
};

// Greedy maximisation of f under one orientation per position (a partition
// matroid) over the positions in `allowed` (empty = all). Lazy: a max-heap
// of stale gains, which are upper bounds by submodularity, so it returns
// exactly what plain greedy returns (ties broken by the lower view index).
GreedyResult LazyGreedy(const std::vector<CandidatePosition>& candidates,
                        const CoverageModel& model, const std::vector<int>& allowed = {});
// The reference: recomputes every gain each round.
GreedyResult PlainGreedy(const std::vector<CandidatePosition>& candidates,
                         const CoverageModel& model, const std::vector<int>& allowed = {});

// Adds the bins of view v to `covered`; returns the gain in bits.
// `cap` > 0 counts at most `cap` covered bits per sample (CoverageModel::bin_cap).
long ApplyView(const CandidatePosition& c, int orientation, int views_per_bin,
               std::vector<BinMask>* covered, int cap = 0);
long ViewGain(const CandidatePosition& c, int orientation, int views_per_bin,
              const std::vector<BinMask>& covered, int cap = 0);

// The bits a sample's state counts, at most `cap` when cap > 0.
inline int CountedBits(BinMask state, int cap) {
  const int bits = __builtin_popcountll(state);
  return cap > 0 && bits > cap ? cap : bits;
}

// Per-vertex colours of sample coverage: red (no bin covered) through yellow
// to green (half of the hemisphere's bins or more); grey where no sample lies.
// The planner report's coverage.ply.
scenes::Mesh CoverageMesh(const scenes::Mesh& mesh, const CoverageModel& model,
                          const std::vector<BinMask>& covered);

}  // namespace aeroscan::planner
