#include "reconstruction/calibrated_cameras.h"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::reconstruction {

CalibratedImages ReadMiddleburyCameras(const std::string& path, int width, int height) {
  std::ifstream in(path);
  if (!in) throw BadInputError(path + ": cannot read the camera file");
  std::string line;
  int line_number = 0;
  auto fail = [&](const std::string& why) {
    throw BadInputError(path + " line " + std::to_string(line_number) + ": " + why);
  };
  int count = -1;
  while (count < 0 && std::getline(in, line)) {
    ++line_number;
    std::istringstream s(line);
    if (!(s >> count) || count < 1) fail("expected the image count first, a positive integer");
  }
  if (count < 0) throw BadInputError(path + ": empty camera file");

  CalibratedImages result;
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream s(line);
    std::string name;
    if (!(s >> name)) continue;  // blank line
    double v[21];
    for (double& x : v) {
      if (!(s >> x) || !std::isfinite(x)) fail("expected NAME and 21 numbers (K, R, t)");
    }
    Eigen::Matrix3d K, R;
    K << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    R << v[9], v[10], v[11], v[12], v[13], v[14], v[15], v[16], v[17];
    if (std::abs(K(2, 2) - 1) > 1e-9 || K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0)
      fail("K must be upper triangular with K33 = 1");
    if (std::abs(K(0, 1)) > 1e-6 * K(0, 0)) fail("a skewed K is not supported");
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0)
      fail("R is not a rotation");
    scenes::Camera camera;
    camera.width = width;
    camera.height = height;
    camera.fx = K(0, 0);
    camera.fy = K(1, 1);
    camera.cx = K(0, 2) + 0.5;
    camera.cy = K(1, 2) + 0.5;
    if (result.images.empty()) {
      camera.Check(path + " (" + name + ")");
      result.camera = camera;
    } else {
      const scenes::Camera& first = result.camera;
      const double tolerance = 1e-6 * first.fx;
      if (std::abs(camera.fx - first.fx) > tolerance ||
          std::abs(camera.fy - first.fy) > tolerance ||
          std::abs(camera.cx - first.cx) > tolerance || std::abs(camera.cy - first.cy) > tolerance)
        fail(name + " has other intrinsics than " + result.images.front().name +
             "; one shared camera is supported");
    }
    scenes::ColmapImage image;
    image.image_id = static_cast<int>(result.images.size()) + 1;
    image.name = name;
    // Re-orthonormalise: the file's rotations carry a few digits of rounding.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    image.pose.R = svd.matrixU() * svd.matrixV().transpose();
    image.pose.t = Eigen::Vector3d(v[18], v[19], v[20]);
    result.images.push_back(image);
  }
  if (static_cast<int>(result.images.size()) != count) {
    throw BadInputError(path + ": says " + std::to_string(count) + " images but lists " +
                        std::to_string(result.images.size()));
  }
  return result;
}

void WriteReferencePositions(const std::vector<scenes::ColmapImage>& images,
                             const std::string& path) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    char line[256];
    for (const scenes::ColmapImage& image : images) {
      const Eigen::Vector3d c = image.pose.Center();
      std::snprintf(line, sizeof line, "%s %.9g %.9g %.9g\n", image.name.c_str(), c.x(), c.y(),
                    c.z());
      out << line;
    }
  });
}

}  // namespace aeroscan::reconstruction
