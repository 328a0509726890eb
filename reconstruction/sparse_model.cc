#include "reconstruction/sparse_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "scenes/colmap_model.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

class BinaryReader {
 public:
  explicit BinaryReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw BadInputError("cannot open COLMAP model file " + path);
  }
  template <typename T>
  T Read() {
    T value;
    in_.read(reinterpret_cast<char*>(&value), sizeof(T));
    if (!in_)
      throw BadInputError(path_ + ": file ends early; the model is truncated or not binary");
    return value;
  }
  std::string ReadString() {
    std::string s;
    char c;
    while (in_.get(c) && c != '\0') s.push_back(c);
    if (!in_) throw BadInputError(path_ + ": file ends inside an image name");
    return s;
  }
  // Guards counts read from the file against absurd values before reserving.
  std::uint64_t ReadCount(std::uint64_t limit, const char* what) {
    const auto n = Read<std::uint64_t>();
    if (n > limit)
      throw BadInputError(path_ + ": " + what + " count " + std::to_string(n) + " is implausible");
    return n;
  }

 private:
  std::string path_;
  std::ifstream in_;
};

scenes::Camera CameraFromParams(int model_id, int width, int height, const std::vector<double>& p,
                                const std::string& where) {
  const scenes::ColmapCameraModel* model = scenes::FindColmapCameraModel(model_id);
  scenes::Camera c = scenes::CameraFromColmap(
      model ? model->name : "id " + std::to_string(model_id), width, height, p, where);
  c.Check(where);
  return c;
}

SparseModel ReadBinary(const fs::path& folder) {
  SparseModel model;
  {
    const std::string path = (folder / "cameras.bin").string();
    BinaryReader r(path);
    const auto n = r.ReadCount(1u << 20, "camera");
    for (std::uint64_t i = 0; i < n; ++i) {
      const int id = static_cast<int>(r.Read<std::uint32_t>());
      const int model_id = r.Read<std::int32_t>();
      const auto width = r.Read<std::uint64_t>(), height = r.Read<std::uint64_t>();
      const scenes::ColmapCameraModel* known = scenes::FindColmapCameraModel(model_id);
      if (!known)
        throw BadInputError(path + ": unknown camera model id " + std::to_string(model_id));
      std::vector<double> params(known->param_count);
      for (double& v : params) v = r.Read<double>();
      model.cameras[id] =
          CameraFromParams(model_id, static_cast<int>(width), static_cast<int>(height), params,
                           path + " camera " + std::to_string(id));
    }
  }
  {
    const std::string path = (folder / "images.bin").string();
    BinaryReader r(path);
    const auto n = r.ReadCount(1u << 24, "image");
    for (std::uint64_t i = 0; i < n; ++i) {
      SparseImage image;
      image.image_id = static_cast<int>(r.Read<std::uint32_t>());
      double q[4], t[3];
      for (double& v : q) v = r.Read<double>();
      for (double& v : t) v = r.Read<double>();
      image.pose.R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
      image.pose.t = Eigen::Vector3d(t[0], t[1], t[2]);
      image.camera_id = static_cast<int>(r.Read<std::uint32_t>());
      image.name = r.ReadString();
      const auto points = r.ReadCount(1u << 26, "2D point");
      image.points2d.resize(points);
      image.point3d_ids.resize(points);
      for (std::uint64_t k = 0; k < points; ++k) {
        image.points2d[k].x() = r.Read<double>();
        image.points2d[k].y() = r.Read<double>();
        image.point3d_ids[k] = r.Read<std::int64_t>();
      }
      if (!model.cameras.count(image.camera_id)) {
        throw BadInputError(path + ": image " + image.name + " refers to camera " +
                            std::to_string(image.camera_id) + ", which cameras.bin lacks");
      }
      model.images[image.image_id] = std::move(image);
    }
  }
  {
    const std::string path = (folder / "points3D.bin").string();
    BinaryReader r(path);
    const auto n = r.ReadCount(1ull << 32, "3D point");
    for (std::uint64_t i = 0; i < n; ++i) {
      const auto id = static_cast<std::int64_t>(r.Read<std::uint64_t>());
      SparsePoint p;
      for (int a = 0; a < 3; ++a) p.xyz[a] = r.Read<double>();
      for (int a = 0; a < 3; ++a) p.color[a] = r.Read<std::uint8_t>() / 255.0f;
      p.error_px = r.Read<double>();
      const auto track = r.ReadCount(1u << 24, "track");
      p.track.resize(track);
      for (auto& [image_id, index] : p.track) {
        image_id = static_cast<int>(r.Read<std::uint32_t>());
        index = static_cast<int>(r.Read<std::uint32_t>());
      }
      model.points[id] = std::move(p);
    }
  }
  return model;
}

// Text layout: cameras and images through scenes' reader, then the 2D points
// of each image and points3D.txt.
SparseModel ReadText(const fs::path& folder) {
  SparseModel model;
  const scenes::ColmapTextModel text = scenes::ReadColmapTextModel(folder.string());
  for (const auto& [id, camera] : text.cameras) model.cameras[id] = camera;
  for (const auto& image : text.images) {
    SparseImage s;
    s.image_id = image.image_id;
    s.camera_id = image.camera_id;
    s.name = image.name;
    s.pose = image.pose;
    model.images[s.image_id] = std::move(s);
  }
  // The observation lines follow each image line in images.txt.
  {
    std::ifstream in(folder / "images.txt");
    std::string line;
    int current = -1;
    bool expect_points = false;
    while (std::getline(in, line)) {
      if (line.empty() && !expect_points) continue;
      if (!line.empty() && line[0] == '#') continue;
      std::istringstream words(line);
      if (!expect_points) {
        words >> current;
        expect_points = true;
        continue;
      }
      expect_points = false;
      auto it = model.images.find(current);
      if (it == model.images.end()) continue;
      double x, y;
      std::int64_t id;
      while (words >> x >> y >> id) {
        it->second.points2d.emplace_back(x, y);
        it->second.point3d_ids.push_back(id);
      }
    }
  }
  std::ifstream in(folder / "points3D.txt");
  std::string line;
  long number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::int64_t id;
    SparsePoint p;
    int rgb[3];
    if (!(words >> id >> p.xyz.x() >> p.xyz.y() >> p.xyz.z() >> rgb[0] >> rgb[1] >> rgb[2] >>
          p.error_px)) {
      throw BadInputError((folder / "points3D.txt").string() + " line " + std::to_string(number) +
                          ": expected POINT3D_ID X Y Z R G B ERROR TRACK[]");
    }
    for (int a = 0; a < 3; ++a) p.color[a] = rgb[a] / 255.0f;
    int image_id, index;
    while (words >> image_id >> index) p.track.emplace_back(image_id, index);
    model.points[id] = std::move(p);
  }
  return model;
}

}  // namespace

const SparseImage* SparseModel::FindImage(const std::string& name) const {
  for (const auto& [id, image] : images) {
    if (image.name == name) return &image;
  }
  return nullptr;
}

void TransformSparseModel(SparseModel& model, double scale, const Eigen::Matrix3d& rotation,
                          const Eigen::Vector3d& shift) {
  for (auto& [id, image] : model.images) {
    const Eigen::Vector3d centre = scale * rotation * image.pose.Center() + shift;
    image.pose.R = image.pose.R * rotation.transpose();
    image.pose.t = -image.pose.R * centre;
  }
  for (auto& [id, point] : model.points) point.xyz = scale * rotation * point.xyz + shift;
}

double CentreRms(const SparseModel& model, const std::map<std::string, Eigen::Vector3d>& centres,
                 int* matched) {
  double sum = 0;
  *matched = 0;
  for (const auto& [id, image] : model.images) {
    const auto it = centres.find(image.name);
    if (it == centres.end()) continue;
    sum += (image.pose.Center() - it->second).squaredNorm();
    ++*matched;
  }
  return *matched ? std::sqrt(sum / *matched) : -1;
}

SparseModel ReadSparseModel(const std::string& folder) {
  const fs::path dir(folder);
  if (fs::exists(dir / "cameras.bin") && fs::exists(dir / "images.bin") &&
      fs::exists(dir / "points3D.bin")) {
    return ReadBinary(dir);
  }
  if (fs::exists(dir / "cameras.txt") && fs::exists(dir / "images.txt")) return ReadText(dir);
  throw BadInputError("no COLMAP model in " + folder +
                      ": expected cameras/images/points3D as .bin or .txt");
}

void WriteSparseModelText(const SparseModel& model, const std::string& folder) {
  MakeDirectories(folder);
  const fs::path dir(folder);
  WriteFileAtomically((dir / "cameras.txt").string(), [&](std::ostream& out) {
    scenes::UseExactNumbers(out);
    out << "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, "
           "PARAMS[]\n";
    for (const auto& [id, camera] : model.cameras) {
      scenes::WriteColmapCameraLine(out, id, camera);
      out << "\n";
    }
  });
  WriteFileAtomically((dir / "images.txt").string(), [&](std::ostream& out) {
    scenes::UseExactNumbers(out);
    out << "# Image list with two lines of data per image:\n"
           "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, "
           "POINT3D_ID)\n";
    for (const auto& [id, image] : model.images) {
      const Eigen::Quaterniond q(image.pose.R);
      out << id << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " "
          << image.pose.t.x() << " " << image.pose.t.y() << " " << image.pose.t.z() << " "
          << image.camera_id << " " << image.name << "\n";
      for (size_t i = 0; i < image.points2d.size(); ++i) {
        out << (i ? " " : "") << image.points2d[i].x() << " " << image.points2d[i].y() << " "
            << (i < image.point3d_ids.size() ? image.point3d_ids[i] : -1);
      }
      out << "\n";
    }
  });
  WriteFileAtomically((dir / "points3D.txt").string(), [&](std::ostream& out) {
    scenes::UseExactNumbers(out);
    out << "# 3D point list with one line of data per point:\n"
           "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
    for (const auto& [id, p] : model.points) {
      out << id << " " << p.xyz.x() << " " << p.xyz.y() << " " << p.xyz.z();
      for (int a = 0; a < 3; ++a)
        out << " " << std::lround(std::clamp(p.color[a], 0.0f, 1.0f) * 255);
      out << " " << p.error_px;
      for (const auto& [image_id, index] : p.track) out << " " << image_id << " " << index;
      out << "\n";
    }
  });
  for (const char* name : {"cameras.bin", "images.bin", "points3D.bin"}) fs::remove(dir / name);
}

}  // namespace aeroscan::reconstruction
