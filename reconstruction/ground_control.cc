#include "reconstruction/ground_control.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "base/error.h"

namespace aeroscan::reconstruction {
namespace {

// The EPSG code of a CRS line: EPSG:N, "WGS84 UTM 32N" or a PROJ UTM string.
std::string CrsOfLine(const std::string& line, const std::string& where) {
  std::smatch m;
  if (std::regex_search(line, m, std::regex(R"(^\s*EPSG:(\d+)\s*$)", std::regex::icase)))
    return "EPSG:" + m[1].str();
  const auto utm = [&](int zone, bool south) {
    if (zone < 1 || zone > 60)
      throw BadInputError(where + ": UTM zone " + std::to_string(zone) + " is not 1-60");
    return "EPSG:" + std::to_string((south ? 32700 : 32600) + zone);
  };
  if (std::regex_search(line, m, std::regex(R"(^\s*WGS84 UTM (\d+)([NS])\s*$)", std::regex::icase)))
    return utm(std::stoi(m[1].str()), std::toupper(m[2].str()[0]) == 'S');
  if (std::regex_search(line, m, std::regex(R"(\+proj=utm\b.*\+zone=(\d+))")) &&
      line.find("WGS84") != std::string::npos)
    return utm(std::stoi(m[1].str()), line.find("+south") != std::string::npos);
  throw BadInputError(where + ": the first line must name the marks' CRS (EPSG:N, " +
                      "\"WGS84 UTM 32N\" or a PROJ UTM string), not \"" + line + "\"");
}

// The point nearest, in least squares, to every ray (centre, unit direction).
bool Triangulate(const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& rays,
                 Eigen::Vector3d* point) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& [centre, direction] : rays) {
    const Eigen::Matrix3d across = Eigen::Matrix3d::Identity() - direction * direction.transpose();
    a += across;
    b += across * centre;
  }
  // Rays that are nearly parallel fix no depth.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(a);
  if (rays.size() < 2 || eig.eigenvalues()(0) < 1e-6) return false;
  *point = a.ldlt().solve(b);
  return point->allFinite();
}

}  // namespace

GroundControl ReadGroundControl(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw BadInputError("--gcp " + path + ": cannot open the file");
  GroundControl control;
  std::map<std::string, size_t> index;  // mark name (or its X Y Z) -> marks
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::string where = path + " line " + std::to_string(number);
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (control.crs.empty()) {
      control.crs = CrsOfLine(line, where);
      continue;
    }
    std::istringstream fields(line);
    Eigen::Vector3d x;
    Eigen::Vector2d pixel;
    std::string photo, name;
    if (!(fields >> x.x() >> x.y() >> x.z() >> pixel.x() >> pixel.y() >> photo) || !x.allFinite() ||
        !pixel.allFinite())
      throw BadInputError(where + ": not X Y Z PIXEL_X PIXEL_Y PHOTO [NAME]: \"" + line + "\"");
    fields >> name;
    const std::string key =
        name.empty() ? fmt::format("{:.4f} {:.4f} {:.4f}", x.x(), x.y(), x.z()) : name;
    auto [it, added] = index.emplace(key, control.marks.size());
    if (added) control.marks.push_back({name.empty() ? "(" + key + ")" : name, x, {}});
    GroundMark& mark = control.marks[it->second];
    if ((mark.position - x).norm() > 1e-6)
      throw BadInputError(where + ": mark " + mark.name +
                          " has another position on an earlier line");
    mark.observations.emplace_back(photo, pixel);
  }
  if (control.crs.empty()) throw BadInputError("--gcp " + path + ": the file is empty");
  if (control.marks.size() < 3)
    throw BadInputError("--gcp " + path + ": " + std::to_string(control.marks.size()) +
                        " marks; georegistration needs at least 3");
  return control;
}

GroundControlFit AlignToGroundControl(SparseModel& model, const std::vector<GroundMark>& marks,
                                      const std::map<std::string, double>& photo_scale,
                                      double max_error_m) {
  GroundControlFit fit;
  std::vector<Eigen::Vector3d> from, to;
  std::vector<std::string> names;
  for (const GroundMark& mark : marks) {
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rays;
    for (const auto& [photo, pixel] : mark.observations) {
      const SparseImage* image = model.FindImage(photo);
      if (!image) continue;
      const scenes::Camera& camera = model.cameras.at(image->camera_id);
      const auto scale = photo_scale.find(photo);
      const Eigen::Vector3d ray =
          camera.Unproject(pixel * (scale == photo_scale.end() ? 1.0 : scale->second));
      rays.emplace_back(image->pose.Center(), (image->pose.R.transpose() * ray).normalized());
    }
    Eigen::Vector3d point;
    if (!Triangulate(rays, &point)) {
      fit.unused.push_back(mark.name);
      continue;
    }
    from.push_back(point);
    to.push_back(mark.position);
    names.push_back(mark.name);
  }
  if (from.size() < 3)
    throw Error(fmt::format(
        "{} ground control marks are seen in two or more registered photos; georegistration "
        "needs 3 (marks seen too little: {})",
        from.size(), fit.unused.size()));
  Eigen::Matrix3Xd src(3, from.size()), dst(3, to.size());
  for (size_t i = 0; i < from.size(); ++i) {
    src.col(i) = from[i];
    dst.col(i) = to[i];
  }
  const Eigen::Matrix4d similarity = Eigen::umeyama(src, dst, true);
  const Eigen::Matrix3d sr = similarity.topLeftCorner<3, 3>();
  const double scale = std::cbrt(sr.determinant());
  const Eigen::Matrix3d rotation = sr / scale;
  const Eigen::Vector3d shift = similarity.topRightCorner<3, 1>();
  double sum = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    const double e = (sr * from[i] + shift - to[i]).norm();
    sum += e * e;
    if (e > fit.largest_m) {
      fit.largest_m = e;
      fit.worst_mark = names[i];
    }
  }
  fit.marks = static_cast<int>(from.size());
  fit.rms_m = std::sqrt(sum / from.size());
  if (fit.largest_m > max_error_m)
    throw BadInputError(fmt::format(
        "ground control mark {} lies {:.2f} m from its surveyed position after the fit (limit "
        "{:.2f} m, --alignment-max-error): check where it was picked, and in which photos",
        fit.worst_mark, fit.largest_m, max_error_m));
  TransformSparseModel(model, scale, rotation, shift);
  return fit;
}

}  // namespace aeroscan::reconstruction
