// Pictures of meshes, point clouds and flight plans for reports and checks:
// a camera framing a box from above or obliquely, meshes shaded in their
// vertex colours, point clouds splatted with a z-buffer, tours drawn with a
// frustum per photo, PNGs written atomically.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "scenes/camera.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh.h"
#include "scenes/pose.h"
#include "scenes/renderer.h"

namespace aeroscan::apps {

// Background of every picture: #f4f6f8, as the report viewer's.
extern const cv::Scalar kBackgroundBgr;

// A viewpoint: the camera and its pose.
struct View {
  scenes::Camera camera;
  scenes::Pose pose;
};

struct Views {
  View top, oblique;
};

// Moves the camera (keeping its orientation) until the box's corners fill
// `fill` of the image and are centred in it.
void FitToBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double fill, View* view);

// Frames a Z-up box from straight above and from the south-west at 35°
// down, each fitted to the box; the image is width × 3/4 width.
Views FrameViews(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int width);

// OpenCV pixel of a world point; false behind (or too near) the camera.
bool ProjectTo(const View& view, const Eigen::Vector3d& p, cv::Point2f* out);

// Writes a BGR image as PNG atomically; IoError on failure.
void WritePng(const cv::Mat& bgr, const std::string& path);

// The scene renderer's photo-like image (sun and sky) from a view.
cv::Mat RenderMesh(const scenes::Renderer& renderer, const View& view, int threads);

// The mesh in its vertex colours (grey without), shaded by face normal
// against a fixed light; `depth` (optional) gets camera z per pixel, +inf
// where no surface.
cv::Mat RenderVertexColors(const scenes::Mesh& mesh, const View& view, int threads,
                           std::vector<float>* depth = nullptr);

// The true surface in plain grey, over which reconstructed points are drawn:
// what stays grey is surface the reconstruction missed.
struct SurfaceBackdrop {
  cv::Mat bgr;
  std::vector<float> depth;  // camera z per pixel, +inf where no surface
};

// Points splatted as small squares with a z-buffer, in their own colours,
// over the backdrop; a point farther than a small tolerance behind the
// backdrop's surface is hidden by it.
cv::Mat SplatPoints(const scenes::Mesh& cloud, const View& view, const SurfaceBackdrop& backdrop);

// The four far corners of a photo's frustum at `depth` metres.
std::vector<Eigen::Vector3d> FrustumCorners(const scenes::Camera& camera, const scenes::Pose& pose,
                                            double depth);

// Home, every waypoint, home again: the path a plan flies.
std::vector<Eigen::Vector3d> TourPoints(const scenes::FlightPlan& plan);

// The plan's path in `path_bgr`, and for each photo its position and its
// frustum to `frustum_depth` metres in `photo_bgr`; home as a blue dot.
void DrawTour(cv::Mat& bgr, const View& view, const scenes::FlightPlan& plan,
              const cv::Scalar& path_bgr, const cv::Scalar& photo_bgr, double frustum_depth);

}  // namespace aeroscan::apps
