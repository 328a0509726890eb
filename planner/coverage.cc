#include "planner/coverage.h"

#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <queue>
#include <random>

#include "base/error.h"
#include "scenes/surface_samples.h"

namespace aeroscan::planner {
namespace {

constexpr double kGoldenAngle = 2.39996322972865332;  // pi (3 - sqrt 5)
// Escape test: rays per side, and the lowest elevation a ray may have (sin 6
// degrees): a surface only visible from below the horizon is not scannable.
constexpr int kEscapeRays = 24;
constexpr double kEscapeMinZ = 0.1;
// Offsets off the surface so a ray does not hit the face it starts on.
constexpr double kNudge = 0.02;

void TangentFrame(const Eigen::Vector3d& n, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  const Eigen::Vector3d a =
      std::abs(n.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  *u = a.cross(n).normalized();
  *v = n.cross(*u);
}

// Directions in the hemisphere around n, Fibonacci lattice, rotated by `phase`.
Eigen::Vector3d HemisphereDirection(const Eigen::Vector3d& n, const Eigen::Vector3d& u,
                                    const Eigen::Vector3d& v, int i, int count, double phase) {
  const double z = 1.0 - (i + 0.5) / count;  // uniform solid angle
  const double r = std::sqrt(std::max(0.0, 1 - z * z));
  const double phi = i * kGoldenAngle + phase;
  return r * std::cos(phi) * u + r * std::sin(phi) * v + z * n;
}

// Red (0) through yellow (0.5) to green (1).
Eigen::Vector3f Ramp(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v < 0.5 ? Eigen::Vector3f(1, float(2 * v), 0) : Eigen::Vector3f(float(2 - 2 * v), 1, 0);
}

}  // namespace

std::vector<Eigen::Vector3d> HemisphereBins(int count) {
  std::vector<Eigen::Vector3d> bins(count);
  for (int i = 0; i < count; ++i) {
    const double r = std::sqrt((i + 0.5) / count);  // equal area on the disc
    const double phi = i * kGoldenAngle;
    bins[i] = Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), std::sqrt(1 - r * r));
  }
  return bins;
}

std::vector<SurfaceSample> SampleVisibleSurface(const scenes::Mesh& mesh,
                                                const scenes::RayCaster& caster, int count,
                                                double ground_z, std::uint32_t seed, int threads,
                                                double* visible_area_m2) {
  const double area = mesh.SurfaceArea();
  if (!(area > 0)) throw BadInputError("the mesh has no area to sample");
  std::mt19937_64 rng(seed);
  std::vector<SurfaceSample> kept;
  long raw_total = 0;
  long sides_kept = 0;
  int batch = count;
  for (int round = 0; round < 8 && static_cast<int>(kept.size()) < count; ++round) {
    // Area-uniform positions from the shared sampler, a new stream each
    // round, in random order so that stopping at `count` favours no part.
    scenes::SurfaceSamples drawn = scenes::SampleSurface(mesh, scenes::SpacingForCount(mesh, batch),
                                                         std::uint64_t{seed} * 8 + round);
    std::vector<int> order(drawn.points.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    std::uniform_real_distribution<double> uni(0, 1);
    const int n = static_cast<int>(order.size());
    std::vector<SurfaceSample> raw(n);
    std::vector<double> phases(n);
    for (int i = 0; i < n; ++i) {
      const int j = order[i];
      raw[i].position = drawn.points[j];
      raw[i].triangle = drawn.triangles[j];
      raw[i].normal = mesh.FaceNormal(drawn.triangles[j]).normalized();
      phases[i] = uni(rng) * 2 * scenes::kPi;
    }
    raw_total += n;
    std::vector<char> keep(2 * n, 0);
#pragma omp parallel for schedule(dynamic, 64) \
    num_threads(threads > 0 ? threads : omp_get_max_threads())
    for (int i = 0; i < n; ++i) {
      if (raw[i].position.z() < ground_z - 0.5) continue;
      for (int side = 0; side < 2; ++side) {
        const Eigen::Vector3d normal = side == 0 ? raw[i].normal : Eigen::Vector3d(-raw[i].normal);
        Eigen::Vector3d u, v;
        TangentFrame(normal, &u, &v);
        const Eigen::Vector3d origin = raw[i].position + kNudge * normal;
        for (int k = 0; k < kEscapeRays; ++k) {
          const Eigen::Vector3d d = HemisphereDirection(normal, u, v, k, kEscapeRays, phases[i]);
          if (d.z() < kEscapeMinZ) continue;
          scenes::Ray ray;
          ray.origin = origin.cast<float>();
          ray.direction = d.cast<float>();
          if (!caster.Occluded(ray)) {
            keep[2 * i + side] = 1;
            break;
          }
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      for (int side = 0; side < 2; ++side) {
        if (!keep[2 * i + side]) continue;
        ++sides_kept;  // every visible side drawn counts toward the area, kept or not
        SurfaceSample s = raw[i];
        if (side == 1) s.normal = -s.normal;
        if (static_cast<int>(kept.size()) < count) kept.push_back(s);
      }
    }
    const double ratio = double(std::max<long>(1, sides_kept)) / std::max<long>(1, raw_total);
    batch = std::max(64, static_cast<int>(1.2 * (count - static_cast<int>(kept.size())) / ratio));
  }
  if (kept.empty()) {
    throw BadInputError("no part of the mesh can be seen from above the horizon: nothing to scan");
  }
  // Each raw sample stands for area / raw_total of the surface, and each
  // visible side of it for that much visible surface.
  if (visible_area_m2) *visible_area_m2 = area * double(sides_kept) / raw_total;
  return kept;
}

CoverageModel::CoverageModel(std::vector<SurfaceSample> samples, double visible_area_m2,
                             const PlannerOptions& options, const scenes::Camera& camera,
                             const scenes::RayCaster& caster)
    : samples_(std::move(samples)), camera_(camera), caster_(caster) {
  bins_ = options.hemisphere_bins;
  views_per_bin_ = options.views_per_bin;
  bin_cap_ = options.sample_bin_cap;
  bin_dirs_ = HemisphereBins(bins_);
  bit_weight_ = visible_area_m2 / std::max<size_t>(1, samples_.size()) / bins_ / views_per_bin_;
  cos_bin_radius_ = std::cos(scenes::DegToRad(options.bin_radius_deg));
  cos_incidence_ = std::cos(scenes::DegToRad(options.max_incidence_deg));
  d_min_ = options.min_distance_m;
  d_max_ = options.ResolvedMaxDistance();
  threads_ = options.threads;
  tangent_u_.resize(samples_.size());
  tangent_v_.resize(samples_.size());
  for (size_t s = 0; s < samples_.size(); ++s) {
    TangentFrame(samples_[s].normal, &tangent_u_[s], &tangent_v_[s]);
  }
}

bool CoverageModel::Sees(int s, const Eigen::Vector3d& center) const {
  return Sees(s, center, d_max_, cos_incidence_);
}

bool CoverageModel::Sees(int s, const Eigen::Vector3d& center, double max_distance,
                         double cos_incidence) const {
  const SurfaceSample& sample = samples_[s];
  const Eigen::Vector3d d = center - sample.position;
  const double dist2 = d.squaredNorm();
  if (dist2 < d_min_ * d_min_ || dist2 > max_distance * max_distance) return false;
  if ((d / std::sqrt(dist2)).dot(sample.normal) < cos_incidence) return false;
  return !caster_.Occluded(sample.position + kNudge * sample.normal, center, 1e-3);
}

BinMask CoverageModel::BinsSeenFrom(int s, const Eigen::Vector3d& center) const {
  if (!Sees(s, center)) return 0;
  const Eigen::Vector3d dir = (center - samples_[s].position).normalized();
  const Eigen::Vector3d local(dir.dot(tangent_u_[s]), dir.dot(tangent_v_[s]),
                              dir.dot(samples_[s].normal));
  BinMask mask = 0;
  for (int b = 0; b < bins_; ++b) {
    if (bin_dirs_[b].dot(local) >= cos_bin_radius_) mask |= BinMask(1) << b;
  }
  return mask;
}

bool CoverageModel::InFrustum(const scenes::Pose& pose, const Eigen::Vector3d& point) const {
  const Eigen::Vector3d pc = pose.ToCamera(point);
  if (pc.z() <= 1e-6) return false;
  // Cheap reject before the distortion model.
  const double x = pc.x() / pc.z(), y = pc.y() / pc.z();
  if (std::abs(x) > 4 || std::abs(y) > 4) return false;
  const Eigen::Vector2d px = camera_.Project(pc);
  return px.x() >= 0 && px.x() <= camera_.width && px.y() >= 0 && px.y() <= camera_.height;
}

std::vector<BinMask> CoverageModel::Cover(const std::vector<scenes::Pose>& views) const {
  const int n = sample_count();
  std::vector<BinMask> covered(n, 0);
  const int threads = threads_ > 0 ? threads_ : omp_get_max_threads();
#pragma omp parallel num_threads(threads)
  {
    std::vector<BinMask> local(n, 0);
#pragma omp for schedule(dynamic, 1)
    for (int v = 0; v < static_cast<int>(views.size()); ++v) {
      const Eigen::Vector3d c = views[v].Center();
      for (int s = 0; s < n; ++s) {
        const Eigen::Vector3d d = c - samples_[s].position;
        const double d2 = d.squaredNorm();
        if (d2 > d_max_ * d_max_ || d2 < d_min_ * d_min_) continue;
        if (d.dot(samples_[s].normal) < cos_incidence_ * std::sqrt(d2)) continue;
        if (!InFrustum(views[v], samples_[s].position)) continue;
        local[s] = MergeBins(local[s], BinsSeenFrom(s, c), views_per_bin_);
      }
    }
#pragma omp critical
    for (int s = 0; s < n; ++s) covered[s] = MergeBins(covered[s], local[s], views_per_bin_);
  }
  return covered;
}

double CoverageModel::Value(const std::vector<BinMask>& covered) const {
  long bits = 0;
  for (BinMask m : covered) bits += CountedBits(m, bin_cap_);
  return bits * bit_weight_;
}

namespace {

// A position's looks: toward the centroid of all it sees and of its most
// populated heading sectors, then the fixed looks, up to the options' count.
void ChooseOrientations(const std::vector<SurfaceSample>& samples, const PlannerOptions& options,
                        double pmin, double pmax, CandidatePosition* candidate) {
  CandidatePosition& c = *candidate;
  // Orientation candidates: overall centroid and 8 heading sectors.
  std::vector<Eigen::Vector3d> sums(9, Eigen::Vector3d::Zero());
  std::vector<int> counts(9, 0);
  for (int s : c.seen_samples) {
    const Eigen::Vector3d d = samples[s].position - c.position;
    const double heading = scenes::WrapTwoPi(std::atan2(d.x(), d.y()));
    const int sector = 1 + std::min(7, static_cast<int>(heading / (scenes::kPi / 4)));
    sums[0] += d.normalized();
    ++counts[0];
    sums[sector] += d.normalized();
    ++counts[sector];
  }
  std::vector<int> order(9);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin() + 1, order.end(),
                   [&](int a, int b) { return counts[a] > counts[b]; });
  const int aimed = std::max(1, options.orientations_per_position - 5);
  for (int k : order) {
    if (static_cast<int>(c.orientations.size()) >= aimed) break;
    if (counts[k] == 0) continue;
    const Eigen::Vector3d d = sums[k].normalized();
    scenes::DroneAttitude a;
    a.center = c.position;
    a.heading_rad = scenes::WrapTwoPi(std::atan2(d.x(), d.y()));
    a.pitch_rad = std::clamp(std::atan2(d.z(), d.head<2>().norm()), pmin, pmax);
    bool duplicate = false;
    for (const auto& o : c.orientations) {
      double dh = std::abs(o.heading_rad - a.heading_rad);
      dh = std::min(dh, 2 * scenes::kPi - dh);
      if (dh < 0.05 && std::abs(o.pitch_rad - a.pitch_rad) < 0.05) duplicate = true;
    }
    if (!duplicate) c.orientations.push_back(a);
  }
  // Fixed looks as well: nadir and the four oblique looks of a double grid
  // (-60 degrees north, east, south, west), when the budget of
  // orientations allows.
  if (!c.seen_samples.empty()) {
    const int extra = options.orientations_per_position - static_cast<int>(c.orientations.size());
    const double fixed[5][2] = {{0, -90}, {0, -60}, {90, -60}, {180, -60}, {270, -60}};
    for (int f = 0; f < 5 && f < extra; ++f) {
      scenes::DroneAttitude a;
      a.center = c.position;
      a.heading_rad = scenes::DegToRad(fixed[f][0]);
      a.pitch_rad = std::clamp(scenes::DegToRad(fixed[f][1]), pmin, pmax);
      c.orientations.push_back(a);
    }
  }
}

// Per orientation, the samples that three neighbouring photos of its strip
// all see (one photo: that photo), as bits over the position's seen samples.
void StripVisibility(const CoverageModel& model, CandidatePosition* candidate) {
  CandidatePosition& c = *candidate;
  const auto& samples = model.samples();
  const size_t words = (c.seen_samples.size() + 63) / 64;
  for (size_t o = 0; o < c.orientations.size(); ++o) {
    const std::vector<Eigen::Vector3d> centres = c.PhotoCentres(static_cast<int>(o));
    std::vector<scenes::Pose> poses;
    for (const Eigen::Vector3d& centre : centres) {
      scenes::DroneAttitude a = c.orientations[o];
      a.center = centre;
      poses.push_back(scenes::PoseFromAttitude(a));
    }
    std::vector<std::uint64_t> bits(words, 0);
    // Three neighbouring photos that all see the sample: a reference and
    // its two sources (a single photo needs only itself).
    const int window = std::min<int>(3, static_cast<int>(poses.size()));
    for (size_t e = 0; e < c.seen_samples.size(); ++e) {
      const int s = c.seen_samples[e];
      int run = 0;
      for (size_t k = 0; k < poses.size() && run < window; ++k) {
        const bool sees =
            model.InFrustum(poses[k], samples[s].position) &&
            ((centres[k] - c.position).squaredNorm() < 1e-12 || model.Sees(s, centres[k]));
        run = sees ? run + 1 : 0;
      }
      if (run >= window) bits[e / 64] |= 1ull << (e % 64);
    }
    c.in_frustum.push_back(std::move(bits));
  }
}

}  // namespace

std::vector<CandidatePosition> BuildCandidateViews(const std::vector<Eigen::Vector3d>& positions,
                                                   const CoverageModel& model,
                                                   const PlannerOptions& options,
                                                   const SegmentFlyable& flyable) {
  if (options.strip_photos > 1 && !flyable)
    throw Error("BuildCandidateViews: strips need a flyability test (a planner bug)");
  const int n = static_cast<int>(positions.size());
  std::vector<CandidatePosition> out(n);
  const double d_max = options.ResolvedMaxDistance();
  const double d_min = options.min_distance_m;
  const double cos_inc = std::cos(scenes::DegToRad(options.max_incidence_deg));
  const double pmin = scenes::DegToRad(options.gimbal_pitch_min_deg);
  const double pmax = scenes::DegToRad(options.gimbal_pitch_max_deg);
  const auto& samples = model.samples();
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int p = 0; p < n; ++p) {
    CandidatePosition& c = out[p];
    c.position = positions[p];
    for (int s = 0; s < model.sample_count(); ++s) {
      const Eigen::Vector3d d = c.position - samples[s].position;
      const double d2 = d.squaredNorm();
      if (d2 > d_max * d_max || d2 < d_min * d_min) continue;
      if (d.dot(samples[s].normal) < cos_inc * std::sqrt(d2)) continue;
      const BinMask m = model.BinsSeenFrom(s, c.position);
      if (m == 0) continue;
      c.seen_samples.push_back(s);
      c.seen_bins.push_back(m);
    }
    ChooseOrientations(samples, options, pmin, pmax, &c);
    const int photos = options.strip_photos;
    if (photos > 1 && !c.seen_samples.empty()) {
      // The step that gives strip_angle_deg between neighbours at the median
      // distance of what the position sees.
      std::vector<double> dist;
      for (int s : c.seen_samples) dist.push_back((samples[s].position - c.position).norm());
      std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
      const double step =
          dist[dist.size() / 2] * std::tan(scenes::DegToRad(options.strip_angle_deg));
      c.strip_half_span_m = step * (photos - 1) / 2;
      std::vector<scenes::DroneAttitude> kept;
      for (const auto& a : c.orientations) {
        // Across the look: the camera's right, horizontal (heading clockwise from north).
        const Eigen::Vector3d across(std::cos(a.heading_rad), -std::sin(a.heading_rad), 0);
        const Eigen::Vector3d half = c.strip_half_span_m * across;
        if (!flyable(c.position - half, c.position + half)) continue;
        kept.push_back(a);
        c.strip_step.push_back(step * across);
      }
      c.orientations = std::move(kept);
    } else {
      c.strip_step.assign(c.orientations.size(), Eigen::Vector3d::Zero());
    }
    StripVisibility(model, &c);
  }
  return out;
}

std::vector<Eigen::Vector3d> CandidatePosition::PhotoCentres(int o) const {
  const Eigen::Vector3d step =
      o < static_cast<int>(strip_step.size()) ? strip_step[o] : Eigen::Vector3d::Zero();
  if (step.squaredNorm() == 0) return {position};
  const int n = static_cast<int>(std::lround(2 * strip_half_span_m / step.norm())) + 1;
  std::vector<Eigen::Vector3d> centres;
  for (int k = 0; k < n; ++k) centres.push_back(position + (k - 0.5 * (n - 1)) * step);
  return centres;
}

long ViewGain(const CandidatePosition& c, int orientation, int views_per_bin,
              const std::vector<BinMask>& covered, int cap) {
  const auto& bits = c.in_frustum[orientation];
  long gain = 0;
  for (size_t w = 0; w < bits.size(); ++w) {
    std::uint64_t word = bits[w];
    while (word) {
      const int e = static_cast<int>(w * 64 + __builtin_ctzll(word));
      word &= word - 1;
      const BinMask m = covered[c.seen_samples[e]];
      gain += cap > 0 ? CountedBits(MergeBins(m, c.seen_bins[e], views_per_bin), cap) -
                            CountedBits(m, cap)
                      : NewBits(m, c.seen_bins[e], views_per_bin);
    }
  }
  return gain;
}

long ApplyView(const CandidatePosition& c, int orientation, int views_per_bin,
               std::vector<BinMask>* covered, int cap) {
  const auto& bits = c.in_frustum[orientation];
  long gain = 0;
  for (size_t w = 0; w < bits.size(); ++w) {
    std::uint64_t word = bits[w];
    while (word) {
      const int e = static_cast<int>(w * 64 + __builtin_ctzll(word));
      word &= word - 1;
      BinMask& m = (*covered)[c.seen_samples[e]];
      const BinMask merged = MergeBins(m, c.seen_bins[e], views_per_bin);
      gain += cap > 0 ? CountedBits(merged, cap) - CountedBits(m, cap)
                      : NewBits(m, c.seen_bins[e], views_per_bin);
      m = merged;
    }
  }
  return gain;
}

namespace {

std::vector<ViewId> AllViews(const std::vector<CandidatePosition>& candidates,
                             const std::vector<int>& allowed) {
  std::vector<int> positions = allowed;
  if (positions.empty()) {
    positions.resize(candidates.size());
    std::iota(positions.begin(), positions.end(), 0);
  }
  std::sort(positions.begin(), positions.end());
  std::vector<ViewId> views;
  for (int p : positions) {
    for (int o = 0; o < static_cast<int>(candidates[p].orientations.size()); ++o)
      views.push_back({p, o});
  }
  return views;
}

}  // namespace

GreedyResult LazyGreedy(const std::vector<CandidatePosition>& candidates,
                        const CoverageModel& model, const std::vector<int>& allowed) {
  const std::vector<ViewId> views = AllViews(candidates, allowed);
  std::vector<BinMask> covered(model.sample_count(), 0);
  std::vector<char> taken(candidates.size(), 0);
  // (gain bound, -index): the max is the largest gain, then the lowest index.
  using Entry = std::pair<long, int>;
  std::priority_queue<Entry> heap;
  GreedyResult result;
  for (int v = 0; v < static_cast<int>(views.size()); ++v) {
    const long g = ViewGain(candidates[views[v].position], views[v].orientation,
                            model.views_per_bin(), covered, model.bin_cap());
    ++result.evaluations;
    if (g > 0) heap.push({g, -v});
  }
  while (!heap.empty()) {
    const Entry top = heap.top();
    heap.pop();
    const ViewId& view = views[-top.second];
    if (taken[view.position]) continue;
    const long g = ViewGain(candidates[view.position], view.orientation, model.views_per_bin(),
                            covered, model.bin_cap());
    ++result.evaluations;
    if (g <= 0) continue;
    const Entry fresh{g, top.second};
    if (heap.empty() || !(fresh < heap.top())) {
      ApplyView(candidates[view.position], view.orientation, model.views_per_bin(), &covered,
                model.bin_cap());
      taken[view.position] = 1;
      result.chosen.push_back(view);
      result.gains_bits.push_back(g);
      result.total_bits += g;
    } else {
      heap.push(fresh);
    }
  }
  return result;
}

GreedyResult PlainGreedy(const std::vector<CandidatePosition>& candidates,
                         const CoverageModel& model, const std::vector<int>& allowed) {
  const std::vector<ViewId> views = AllViews(candidates, allowed);
  std::vector<BinMask> covered(model.sample_count(), 0);
  std::vector<char> taken(candidates.size(), 0);
  GreedyResult result;
  while (true) {
    long best = 0;
    int best_v = -1;
    for (int v = 0; v < static_cast<int>(views.size()); ++v) {
      if (taken[views[v].position]) continue;
      const long g = ViewGain(candidates[views[v].position], views[v].orientation,
                              model.views_per_bin(), covered, model.bin_cap());
      ++result.evaluations;
      if (g > best) {
        best = g;
        best_v = v;
      }
    }
    if (best_v < 0) break;
    ApplyView(candidates[views[best_v].position], views[best_v].orientation, model.views_per_bin(),
              &covered, model.bin_cap());
    taken[views[best_v].position] = 1;
    result.chosen.push_back(views[best_v]);
    result.gains_bits.push_back(best);
    result.total_bits += best;
  }
  return result;
}

scenes::Mesh CoverageMesh(const scenes::Mesh& mesh, const CoverageModel& model,
                          const std::vector<BinMask>& covered) {
  std::vector<double> face_sum(mesh.triangles.size(), 0);
  std::vector<int> face_count(mesh.triangles.size(), 0);
  const auto& samples = model.samples();
  for (size_t s = 0; s < samples.size(); ++s) {
    face_sum[samples[s].triangle] +=
        double(__builtin_popcountll(covered[s])) / (model.bin_count() * model.views_per_bin());
    ++face_count[samples[s].triangle];
  }
  std::vector<double> vsum(mesh.vertices.size(), 0);
  std::vector<int> vcount(mesh.vertices.size(), 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!face_count[t]) continue;
    for (int k = 0; k < 3; ++k) {
      vsum[mesh.triangles[t][k]] += face_sum[t] / face_count[t];
      ++vcount[mesh.triangles[t][k]];
    }
  }
  scenes::Mesh out;
  out.vertices = mesh.vertices;
  out.triangles = mesh.triangles;
  out.vertex_colors.resize(mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    out.vertex_colors[v] =
        vcount[v] ? Ramp(2 * vsum[v] / vcount[v]) : Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  }
  return out;
}

}  // namespace aeroscan::planner
