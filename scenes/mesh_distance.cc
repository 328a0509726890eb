#include "scenes/mesh_distance.h"

#include <embree3/rtcore.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "base/error.h"
#include "scenes/internal/embree_scene.h"

namespace aeroscan::scenes {

double PointTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Ericson 5.1.5: closest point by Voronoi regions of the triangle.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return (p - (a + v * ab)).squaredNorm();
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return (p - (a + w * ac)).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (p - (b + w * (c - b))).squaredNorm();
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return (p - (a + ab * v + ac * w)).squaredNorm();
}

namespace {

// Ericson 5.1.9: closest points of segments p1-q1 and p2-q2; `s` is the
// parameter on the first.
double SegmentSegmentDistanceSquared(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                                     const Eigen::Vector3d& p2, const Eigen::Vector3d& q2,
                                     double* s_out) {
  constexpr double kEps = 1e-18;
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) {
  } else if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  *s_out = s;
  return (p1 + d1 * s - (p2 + d2 * t)).squaredNorm();
}

}  // namespace

double SegmentTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                      const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c, double* where) {
  // Two convex sets: either the segment crosses the triangle, or a closest
  // pair has an end of the segment or a point on an edge of the triangle.
  const Eigen::Vector3d e1 = b - a, e2 = c - a, d = q - p;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) > 1e-14 * e1.norm() * e2.norm() * std::max(d.norm(), 1e-12)) {
    const double inv = 1.0 / det;
    const Eigen::Vector3d sv = p - a;
    const double u = inv * sv.dot(h);
    const Eigen::Vector3d qv = sv.cross(e1);
    const double v = inv * d.dot(qv), t = inv * e2.dot(qv);
    if (u >= 0 && v >= 0 && u + v <= 1 && t >= 0 && t <= 1) {
      if (where) *where = t;
      return 0;
    }
  }
  double best = PointTriangleDistanceSquared(p, a, b, c), best_t = 0;
  const double at_q = PointTriangleDistanceSquared(q, a, b, c);
  if (at_q < best) {
    best = at_q;
    best_t = 1;
  }
  const Eigen::Vector3d* corners[3] = {&a, &b, &c};
  for (int k = 0; k < 3; ++k) {
    double s = 0;
    const double e = SegmentSegmentDistanceSquared(p, q, *corners[k], *corners[(k + 1) % 3], &s);
    if (e < best) {
      best = e;
      best_t = s;
    }
  }
  if (where) *where = best_t;
  return best;
}

struct MeshDistance::Impl : internal::EmbreeScene {
  // The default build quality: point queries gain little from a better BVH.
  explicit Impl(const Mesh& mesh) : EmbreeScene(mesh, RTC_BUILD_QUALITY_MEDIUM, /*robust=*/false) {}
  std::vector<Eigen::Vector3d> a, b, c;  // triangle corners in double, by Embree's primID
  std::vector<double> padding;           // per triangle, or empty
  double max_padding = 0;
  // Added to every query radius: the BVH's boxes come from float vertices
  // and the query point is rounded to float, each off by half an ulp of the
  // largest coordinate per axis; this covers both with room to spare.
  double slack = 0;
};

namespace {

// One query's state, shared by the Embree callbacks through userPtr.
struct PointQueryState {
  const std::vector<Eigen::Vector3d>*a, *b, *c;
  Eigen::Vector3d p;
  double best2;  // squared distance of the nearest triangle so far
  double slack;
};

// The padded point query: `best` is the padded distance so far, and the
// sphere reaches every triangle whose padding could still bring it closer.
struct PaddedPointQueryState {
  const std::vector<Eigen::Vector3d>*a, *b, *c;
  const std::vector<double>* padding;
  Eigen::Vector3d p;
  double best;
  double reach;  // slack + the largest padding
};

bool VisitTrianglePointPadded(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<PaddedPointQueryState*>(args->userPtr);
  const unsigned i = args->primID;
  const double pad = (*s->padding)[i], within = s->best + pad;
  const double d2 = PointTriangleDistanceSquared(s->p, (*s->a)[i], (*s->b)[i], (*s->c)[i]);
  if (!(d2 < within * within)) return false;
  s->best = std::max(0.0, std::sqrt(d2) - pad);
  args->query->radius = static_cast<float>(s->best + s->reach);
  return true;
}

bool VisitTrianglePoint(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<PointQueryState*>(args->userPtr);
  const unsigned i = args->primID;
  const double d2 = PointTriangleDistanceSquared(s->p, (*s->a)[i], (*s->b)[i], (*s->c)[i]);
  if (!(d2 < s->best2)) return false;
  s->best2 = d2;
  args->query->radius = static_cast<float>(std::sqrt(d2) + s->slack);
  return true;
}

struct SegmentQueryState {
  const std::vector<Eigen::Vector3d>*a, *b, *c;
  Eigen::Vector3d p, q;  // the piece queried now
  double t0, t1;         // its parameters on the whole segment
  double half;           // half its length: the sphere reaches it from its middle
  double best2, best_t;  // over every piece so far
  double slack;
};

bool VisitTriangleSegment(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<SegmentQueryState*>(args->userPtr);
  const unsigned i = args->primID;
  double t = 0;
  const double d2 =
      SegmentTriangleDistanceSquared(s->p, s->q, (*s->a)[i], (*s->b)[i], (*s->c)[i], &t);
  if (!(d2 < s->best2)) return false;
  s->best2 = d2;
  s->best_t = s->t0 + t * (s->t1 - s->t0);
  args->query->radius = static_cast<float>(std::sqrt(d2) + s->half + s->slack);
  return true;
}

// The padded segment query: best2 holds the square of the padded distance.
struct PaddedSegmentQueryState : SegmentQueryState {
  const std::vector<double>* padding;
  double max_padding;
};

bool VisitTriangleSegmentPadded(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<PaddedSegmentQueryState*>(args->userPtr);
  const unsigned i = args->primID;
  const double pad = (*s->padding)[i], within = std::sqrt(s->best2) + pad;
  double t = 0;
  const double d2 =
      SegmentTriangleDistanceSquared(s->p, s->q, (*s->a)[i], (*s->b)[i], (*s->c)[i], &t);
  if (!(d2 < within * within)) return false;
  const double d = std::max(0.0, std::sqrt(d2) - pad);
  s->best2 = d * d;
  s->best_t = s->t0 + t * (s->t1 - s->t0);
  args->query->radius = static_cast<float>(d + s->half + s->max_padding + s->slack);
  return true;
}

RTCPointQuery MakeQuery(const Eigen::Vector3d& centre, double radius) {
  RTCPointQuery query;
  query.x = static_cast<float>(centre.x());
  query.y = static_cast<float>(centre.y());
  query.z = static_cast<float>(centre.z());
  query.time = 0;
  query.radius = static_cast<float>(radius);
  return query;
}

}  // namespace

MeshDistance::MeshDistance(const Mesh& mesh) {
  if (mesh.vertices.empty() || mesh.triangles.empty())
    throw BadInputError("distance to a mesh needs triangles; got none");
  const bool any_area =
      std::any_of(mesh.triangles.begin(), mesh.triangles.end(), [&](const Eigen::Vector3i& t) {
        const Eigen::Vector3d& a = mesh.vertices[t[0]];
        return (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).squaredNorm() > 0;
      });
  if (!any_area) throw BadInputError("distance to a mesh: every triangle is degenerate");
  impl_ = std::make_unique<Impl>(mesh);
  double largest = 0;
  for (const Eigen::Vector3d& v : mesh.vertices)
    largest = std::max(largest, v.cwiseAbs().maxCoeff());
  impl_->slack = 1e-5 * (1 + largest);
  impl_->a.reserve(mesh.triangles.size());
  impl_->b.reserve(mesh.triangles.size());
  impl_->c.reserve(mesh.triangles.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    impl_->a.push_back(mesh.vertices[t[0]]);
    impl_->b.push_back(mesh.vertices[t[1]]);
    impl_->c.push_back(mesh.vertices[t[2]]);
  }
}

MeshDistance::MeshDistance(const Mesh& mesh, std::vector<double> triangle_padding_m)
    : MeshDistance(mesh) {
  if (triangle_padding_m.size() != mesh.triangles.size()) {
    throw BadInputError("distance to a padded mesh: " + std::to_string(triangle_padding_m.size()) +
                        " paddings for " + std::to_string(mesh.triangles.size()) + " triangles");
  }
  for (size_t i = 0; i < triangle_padding_m.size(); ++i) {
    if (!(triangle_padding_m[i] >= 0) || !std::isfinite(triangle_padding_m[i])) {
      throw BadInputError("distance to a padded mesh: triangle " + std::to_string(i) +
                          " has padding " + std::to_string(triangle_padding_m[i]) +
                          "; it must be >= 0 m");
    }
    impl_->max_padding = std::max(impl_->max_padding, triangle_padding_m[i]);
  }
  impl_->padding = std::move(triangle_padding_m);
}

MeshDistance::~MeshDistance() = default;

int MeshDistance::triangle_count() const { return static_cast<int>(impl_->a.size()); }

double MeshDistance::max_padding_m() const { return impl_->max_padding; }

double MeshDistance::DistanceUpTo(const Eigen::Vector3d& p, double radius) const {
  if (!impl_->padding.empty()) {
    const double reach = impl_->slack + impl_->max_padding;
    PaddedPointQueryState state{&impl_->a, &impl_->b, &impl_->c, &impl_->padding, p, radius, reach};
    RTCPointQuery query = MakeQuery(p, radius + reach);
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    rtcPointQuery(impl_->scene, &query, &context, VisitTrianglePointPadded, &state);
    return std::min(radius, state.best);
  }
  PointQueryState state{&impl_->a, &impl_->b, &impl_->c, p, radius * radius, impl_->slack};
  RTCPointQuery query = MakeQuery(p, radius + impl_->slack);
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(impl_->scene, &query, &context, VisitTrianglePoint, &state);
  return std::min(radius, std::sqrt(state.best2));
}

double MeshDistance::Distance(const Eigen::Vector3d& p) const {
  return DistanceUpTo(p, std::numeric_limits<double>::infinity());
}

std::vector<double> MeshDistance::Distances(const std::vector<Eigen::Vector3d>& points,
                                            int threads) const {
  std::vector<double> out(points.size());
  const long n = static_cast<long>(points.size());
#pragma omp parallel for schedule(dynamic, 1024) \
    num_threads(threads > 0 ? threads : omp_get_max_threads())
  for (long i = 0; i < n; ++i) out[i] = Distance(points[i]);
  return out;
}

double MeshDistance::SegmentDistanceUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                         double radius, double* where) const {
  // One sphere query per piece of the leg, each centred on its piece and
  // reaching the nearest triangle so far plus half the piece: pieces about
  // `radius` long keep the spheres close to the leg's capsule.
  const double length = (b - a).norm();
  const int pieces = std::max(1, static_cast<int>(std::ceil(length / std::max(radius, 0.5))));
  PaddedSegmentQueryState state;
  static_cast<SegmentQueryState&>(state) = {&impl_->a,       &impl_->b, &impl_->c,   a, b, 0, 1, 0,
                                            radius * radius, 0,         impl_->slack};
  state.padding = &impl_->padding;
  state.max_padding = impl_->max_padding;
  const bool padded = !impl_->padding.empty();
  for (int piece = 0; piece < pieces && state.best2 > 0; ++piece) {
    state.t0 = double(piece) / pieces;
    state.t1 = double(piece + 1) / pieces;
    state.p = a + (b - a) * state.t0;
    state.q = a + (b - a) * state.t1;
    state.half = 0.5 * (state.q - state.p).norm();
    RTCPointQuery query =
        MakeQuery(0.5 * (state.p + state.q),
                  std::sqrt(state.best2) + state.half + state.max_padding + impl_->slack);
    RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    if (padded) {
      rtcPointQuery(impl_->scene, &query, &context, VisitTriangleSegmentPadded, &state);
    } else {
      rtcPointQuery(impl_->scene, &query, &context, VisitTriangleSegment,
                    static_cast<SegmentQueryState*>(&state));
    }
  }
  if (where) *where = state.best_t;
  return std::min(radius, std::sqrt(state.best2));
}

double MeshDistance::SegmentMinDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        double radius, double step, double* where) const {
  const double length = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / std::max(step, 1e-3))));
  double best = radius;
  double best_t = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    const double d = DistanceUpTo(a + t * (b - a), radius);
    if (d < best) {
      best = d;
      best_t = t;
    }
  }
  if (where) *where = best_t;
  return best;
}

bool MeshDistance::SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                                double step) const {
  const double length = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / std::max(step, 1e-3))));
  const double need = radius + 0.5 * length / n;
  for (int i = 0; i <= n; ++i) {
    if (!Clear(a + (double(i) / n) * (b - a), need)) return false;
  }
  return true;
}

}  // namespace aeroscan::scenes
