#include "scenes/colmap_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <locale>
#include <map>
#include <set>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::scenes {
namespace {

namespace fs = std::filesystem;

std::string JoinPath(const std::string& folder, const std::string& name) {
  return (fs::path(folder) / name).string();
}

std::string ReadWholeFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw BadInputError("cannot read " + what + " " + path + ": no such file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + what + " " + path + ": " + std::strerror(errno));
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError("reading " + what + " " + path + " failed");
  return data;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool IsBlankOrComment(const std::string& line) {
  const size_t first = line.find_first_not_of(" \t");
  return first == std::string::npos || line[first] == '#';
}

[[noreturn]] void BadLine(const std::string& path, size_t line, const std::string& what) {
  throw BadInputError(path + ":" + std::to_string(line + 1) + ": " + what);
}

}  // namespace

void UseExactNumbers(std::ios_base& stream) {
  stream.imbue(std::locale::classic());
  stream.precision(17);
}

void WriteColmapCameraLine(std::ostream& out, int camera_id, const Camera& camera) {
  const std::string model = ColmapModelName(camera);
  out << camera_id << " " << model << " " << camera.width << " " << camera.height;
  for (double p : ColmapParams(camera, model)) out << " " << p;
}

void WriteColmapTextModel(const std::string& folder, const Camera& camera,
                          const std::vector<ColmapImage>& images) {
  camera.Check("COLMAP model camera");
  // One camera: every image must refer to it.
  const int camera_id = images.empty() ? 1 : images.front().camera_id;
  std::set<int> ids;
  for (const ColmapImage& image : images) {
    if (image.camera_id != camera_id) {
      throw BadInputError("COLMAP model " + folder + ": image " + image.name + " has camera_id " +
                          std::to_string(image.camera_id) + " but the model has one camera, " +
                          std::to_string(camera_id));
    }
    if (image.image_id <= 0 || !ids.insert(image.image_id).second) {
      throw BadInputError("COLMAP model " + folder + ": image_id " +
                          std::to_string(image.image_id) + " of " + image.name +
                          " must be positive and unique");
    }
    // COLMAP splits the image line at spaces, so a name must be one word.
    if (image.name.empty() || image.name.find_first_of(" \t\r\n") != std::string::npos) {
      throw BadInputError("COLMAP model " + folder + ": image name '" + image.name +
                          "' must be non-empty and contain no spaces");
    }
  }
  if (camera_id <= 0) {
    throw BadInputError("COLMAP model " + folder + ": camera_id must be positive");
  }
  MakeDirectories(folder);

  WriteFileAtomically(JoinPath(folder, "cameras.txt"), [&](std::ostream& out) {
    UseExactNumbers(out);
    out << "# Camera list with one line of data per camera:\n"
        << "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
        << "# Number of cameras: 1\n";
    WriteColmapCameraLine(out, camera_id, camera);
    out << "\n";
  });

  WriteFileAtomically(JoinPath(folder, "images.txt"), [&](std::ostream& out) {
    UseExactNumbers(out);
    out << "# Image list with two lines of data per image:\n"
        << "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
        << "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
        << "# Number of images: " << images.size() << ", mean observations per image: 0\n";
    for (const ColmapImage& image : images) {
      Eigen::Quaterniond q(image.pose.R);
      q.normalize();
      // q and -q are the same rotation; one sign keeps files comparable.
      if (q.w() < 0) q.coeffs() *= -1;
      const Eigen::Vector3d& t = image.pose.t;
      out << image.image_id << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " "
          << t.x() << " " << t.y() << " " << t.z() << " " << image.camera_id << " " << image.name
          << "\n\n";
    }
  });

  WriteFileAtomically(JoinPath(folder, "points3D.txt"), [&](std::ostream& out) {
    out << "# 3D point list with one line of data per point:\n"
        << "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
        << "# Number of points: 0, mean track length: 0\n";
  });
}

ColmapTextModel ReadColmapTextModel(const std::string& folder) {
  ColmapTextModel model;
  std::map<int, size_t> camera_index;

  const std::string cameras_path = JoinPath(folder, "cameras.txt");
  const std::vector<std::string> camera_lines =
      Lines(ReadWholeFile(cameras_path, "COLMAP cameras"));
  for (size_t i = 0; i < camera_lines.size(); ++i) {
    if (IsBlankOrComment(camera_lines[i])) continue;
    std::istringstream in(camera_lines[i]);
    in.imbue(std::locale::classic());
    int id = 0, width = 0, height = 0;
    std::string name;
    if (!(in >> id >> name >> width >> height)) {
      BadLine(cameras_path, i, "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS...");
    }
    std::vector<double> params;
    for (double v; in >> v;) params.push_back(v);
    if (!in.eof()) BadLine(cameras_path, i, "camera parameters must be numbers");
    Camera camera =
        CameraFromColmap(name, width, height, params, cameras_path + ":" + std::to_string(i + 1));
    camera.Check(cameras_path + ":" + std::to_string(i + 1) + ": camera " + std::to_string(id));
    if (!camera_index.emplace(id, model.cameras.size()).second) {
      BadLine(cameras_path, i, "camera " + std::to_string(id) + " is defined twice");
    }
    model.cameras.emplace_back(id, camera);
  }

  const std::string images_path = JoinPath(folder, "images.txt");
  const std::vector<std::string> image_lines = Lines(ReadWholeFile(images_path, "COLMAP images"));
  for (size_t i = 0; i < image_lines.size(); ++i) {
    if (IsBlankOrComment(image_lines[i])) continue;
    std::istringstream in(image_lines[i]);
    in.imbue(std::locale::classic());
    ColmapImage image;
    double qw, qx, qy, qz;
    Eigen::Vector3d& t = image.pose.t;
    if (!(in >> image.image_id >> qw >> qx >> qy >> qz >> t.x() >> t.y() >> t.z() >>
          image.camera_id >> image.name)) {
      BadLine(images_path, i, "expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    }
    const Eigen::Quaterniond q(qw, qx, qy, qz);
    if (!std::isfinite(q.norm()) || q.norm() < 1e-6 || !t.allFinite()) {
      BadLine(images_path, i, "pose of image " + image.name + " is not a finite rotation");
    }
    image.pose.R = q.normalized().toRotationMatrix();
    if (camera_index.count(image.camera_id) == 0) {
      BadLine(images_path, i,
              "image " + image.name + " refers to camera " + std::to_string(image.camera_id) +
                  ", absent from cameras.txt");
    }
    model.images.push_back(image);
    ++i;  // the next line holds the image's 2D points (possibly empty)
  }
  return model;
}

void WriteColmapDenseMap(const std::string& path, int width, int height, int channels,
                         const std::vector<float>& data) {
  if (width <= 0 || height <= 0 || channels <= 0) {
    throw BadInputError("dense map " + path + ": size " + std::to_string(width) + "x" +
                        std::to_string(height) + "x" + std::to_string(channels) +
                        " must be positive");
  }
  const size_t expected = static_cast<size_t>(width) * height * channels;
  if (data.size() != expected) {
    throw BadInputError("dense map " + path + ": " + std::to_string(data.size()) +
                        " values for a " + std::to_string(width) + "x" + std::to_string(height) +
                        "x" + std::to_string(channels) + " map (" + std::to_string(expected) +
                        " expected)");
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << width << "&" << height << "&" << channels << "&";
    std::string bytes(expected * 4, '\0');
    std::memcpy(bytes.data(), data.data(), bytes.size());
    const std::uint16_t one = 1;
    if (*reinterpret_cast<const unsigned char*>(&one) != 1) {  // big-endian host
      for (size_t i = 0; i < bytes.size(); i += 4) std::reverse(&bytes[i], &bytes[i] + 4);
    }
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  });
}

std::vector<float> ReadColmapDenseMap(const std::string& path, int* width, int* height,
                                      int* channels) {
  const std::string data = ReadWholeFile(path, "dense map");
  // Header: three decimal integers, each followed by '&'.
  long long dims[3];
  size_t pos = 0;
  for (long long& d : dims) {
    const size_t start = pos;
    d = 0;
    while (pos < data.size() && pos - start < 10 && data[pos] >= '0' && data[pos] <= '9') {
      d = d * 10 + (data[pos++] - '0');
    }
    if (pos == start || pos >= data.size() || data[pos] != '&' || d <= 0 || d > INT32_MAX) {
      throw BadInputError("dense map " + path +
                          ": header is not COLMAP's WIDTH&HEIGHT&CHANNELS& with positive sizes");
    }
    ++pos;
  }
  // Compared in double so that absurd header sizes cannot overflow.
  const size_t available = data.size() - pos;
  if (4.0 * dims[0] * dims[1] * dims[2] != static_cast<double>(available)) {
    throw BadInputError("dense map " + path + ": header says " + std::to_string(dims[0]) + "x" +
                        std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                        " float32 values but " + std::to_string(available) +
                        " bytes follow; the file is damaged");
  }
  const size_t count = available / 4;
  std::vector<float> values(count);
  std::memcpy(values.data(), data.data() + pos, count * 4);
  const std::uint16_t one = 1;
  if (*reinterpret_cast<const unsigned char*>(&one) != 1) {
    auto* bytes = reinterpret_cast<unsigned char*>(values.data());
    for (size_t i = 0; i < count * 4; i += 4) std::reverse(bytes + i, bytes + i + 4);
  }
  if (width) *width = static_cast<int>(dims[0]);
  if (height) *height = static_cast<int>(dims[1]);
  if (channels) *channels = static_cast<int>(dims[2]);
  return values;
}

}  // namespace aeroscan::scenes
