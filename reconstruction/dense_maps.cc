#include "reconstruction/dense_maps.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "scenes/colmap_model.h"

namespace aeroscan::reconstruction {

std::vector<DepthView> LoadDepthViews(const SparseModel& model, const DenseMapPaths& paths,
                                      std::vector<std::string>* names,
                                      std::vector<std::string>* missing) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(paths.depth_dir)) {
    throw BadInputError("depth map folder " + paths.depth_dir + " does not exist");
  }
  std::vector<DepthView> views;
  for (const auto& [id, image] : model.images) {
    const fs::path depth_path = fs::path(paths.depth_dir) / (image.name + paths.depth_suffix);
    if (!fs::exists(depth_path)) {
      if (missing) missing->push_back(image.name);
      continue;
    }
    DepthView view;
    view.camera = model.cameras.at(image.camera_id);
    view.pose = image.pose;
    int w = 0, h = 0, c = 0;
    view.depth = scenes::ReadColmapDenseMap(depth_path.string(), &w, &h, &c);
    if (w != view.camera.width || h != view.camera.height || c != 1) {
      throw BadInputError(depth_path.string() + ": " + std::to_string(w) + "x" + std::to_string(h) +
                          "x" + std::to_string(c) + " map for a " +
                          std::to_string(view.camera.width) + "x" +
                          std::to_string(view.camera.height) + " camera (expected one channel)");
    }
    if (!paths.normal_dir.empty()) {
      const fs::path normal_path = fs::path(paths.normal_dir) / (image.name + paths.normal_suffix);
      if (fs::exists(normal_path)) {
        const std::vector<float> n = scenes::ReadColmapDenseMap(normal_path.string(), &w, &h, &c);
        if (w != view.camera.width || h != view.camera.height || c != 3) {
          throw BadInputError(normal_path.string() +
                              ": normal map must be 3 channels of the camera's size");
        }
        // COLMAP normal maps are in the camera frame, channel-major.
        const size_t pixels = static_cast<size_t>(w) * h;
        view.normals.resize(pixels);
        const Eigen::Matrix3f to_world = view.pose.R.transpose().cast<float>();
        for (size_t i = 0; i < pixels; ++i) {
          view.normals[i] = to_world * Eigen::Vector3f(n[i], n[pixels + i], n[2 * pixels + i]);
        }
      }
    }
    if (!paths.image_dir.empty()) {
      const fs::path image_path = fs::path(paths.image_dir) / image.name;
      cv::Mat bgr = cv::imread(image_path.string(), cv::IMREAD_COLOR);
      if (bgr.empty()) throw BadInputError("cannot read photo " + image_path.string());
      if (bgr.cols != view.camera.width || bgr.rows != view.camera.height) {
        cv::resize(bgr, bgr, cv::Size(view.camera.width, view.camera.height), 0, 0, cv::INTER_AREA);
      }
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      view.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
    }
    views.push_back(std::move(view));
    if (names) names->push_back(image.name);
  }
  return views;
}

}  // namespace aeroscan::reconstruction
