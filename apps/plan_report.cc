#include "apps/plan_report.h"

#include <filesystem>

#include "apps/model_pictures.h"
#include "base/atomic_file.h"
#include "planner/coverage.h"
#include "scenes/mesh_io.h"
#include "scenes/renderer.h"

namespace aeroscan::apps {

void WritePlanReport(const planner::Planner& planner, const scenes::FlightPlan& plan,
                     const planner::PlannerSummary& summary, const std::string& dir) {
  MakeDirectories(dir);
  const std::filesystem::path d(dir);
  scenes::WriteMesh(planner::CoverageMesh(planner.mesh(), planner.model(), planner.CoverPlan(plan)),
                    (d / "coverage.ply").string());
  // Framed on the mesh and the whole tour, which may reach beyond it.
  Eigen::Vector3d lo = planner.mesh().BoundsMin(), hi = planner.mesh().BoundsMax();
  for (const Eigen::Vector3d& p : TourPoints(plan)) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Views views = FrameViews(lo, hi, 1200);
  const double frustum_depth =
      0.04 * (planner.mesh().BoundsMax() - planner.mesh().BoundsMin()).norm();
  const scenes::Renderer renderer(planner.mesh());
  const cv::Scalar path_bgr(0, 220, 255), photo_bgr(40, 40, 230);
  for (const auto& [view, name] :
       {std::pair{&views.top, "top.png"}, {&views.oblique, "oblique.png"}}) {
    cv::Mat bgr = RenderMesh(renderer, *view, planner.options().threads);
    DrawTour(bgr, *view, plan, path_bgr, photo_bgr, frustum_depth);
    WritePng(bgr, (d / name).string());
  }
  const std::string json = summary.ToJson();
  WriteFileAtomically((d / "summary.json").string(),
                      [&](std::ostream& out) { out << json << "\n"; });
}

}  // namespace aeroscan::apps
