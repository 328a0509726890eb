// The textured mesh as glTF 2.0 binary, through tinygltf (Debian's
// libtinygltf-dev). The atlases are embedded already PNG-encoded, so
// tinygltf's own image coding (stb) is not compiled in.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_USE_CPP14
#include <tiny_gltf.h>

#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "reconstruction/texturing.h"

namespace aeroscan::reconstruction {
namespace {

// Appends raw bytes to the buffer (4-byte aligned) and returns their view.
int AddView(tinygltf::Model& model, const void* data, size_t bytes, int target) {
  std::vector<unsigned char>& buffer = model.buffers[0].data;
  while (buffer.size() % 4) buffer.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.size();
  view.byteLength = bytes;
  if (target) view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buffer.insert(buffer.end(), p, p + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

int AddAccessor(tinygltf::Model& model, int view, int component, int type, size_t count,
                std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = component;
  a.type = type;
  a.count = count;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size()) - 1;
}

}  // namespace

void WriteTexturedGlb(const TexturedMesh& textured, const std::string& path, int jpeg_quality,
                      const std::string& frame) {
  if (jpeg_quality > 100)
    throw BadInputError("glTF: jpeg_quality = " + std::to_string(jpeg_quality) +
                        ", must be <= 100");
  const scenes::Mesh& mesh = textured.mesh;
  const size_t corners = mesh.triangles.size() * 3;
  // One vertex per triangle corner: a corner's texture coordinate is its own.
  std::vector<float> positions(corners * 3), uvs(corners * 2);
  std::vector<double> lo(3, 1e300), hi(3, -1e300);
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& v = mesh.vertices[mesh.triangles[f][k]];
      const double yup[3] = {v.x(), v.z(), -v.y()};  // glTF is Y-up
      for (int c = 0; c < 3; ++c) {
        positions[(3 * f + k) * 3 + c] = static_cast<float>(yup[c]);
        lo[c] = std::min(lo[c], static_cast<double>(static_cast<float>(yup[c])));
        hi[c] = std::max(hi[c], static_cast<double>(static_cast<float>(yup[c])));
      }
      const cv::Mat& page = textured.pages[textured.face_page[f]];
      const Eigen::Vector2f& p = textured.corner_pixels[3 * f + k];
      uvs[(3 * f + k) * 2] = p.x() / page.cols;  // glTF: (0, 0) is the image's top left
      uvs[(3 * f + k) * 2 + 1] = p.y() / page.rows;
    }
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "aeroscan";
  model.asset.extras = tinygltf::Value(tinygltf::Value::Object{{"frame", tinygltf::Value(frame)}});
  model.buffers.emplace_back();
  const int position_accessor = AddAccessor(
      model, AddView(model, positions.data(), positions.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
      TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, corners, lo, hi);
  const int uv_accessor =
      AddAccessor(model, AddView(model, uvs.data(), uvs.size() * 4, TINYGLTF_TARGET_ARRAY_BUFFER),
                  TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, corners);
  tinygltf::Mesh gltf_mesh;
  for (size_t k = 0; k < textured.pages.size(); ++k) {
    std::vector<unsigned char> encoded;
    const bool jpeg = jpeg_quality > 0;
    if (!cv::imencode(
            jpeg ? ".jpg" : ".png", textured.pages[k], encoded,
            jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, jpeg_quality} : std::vector<int>{}))
      throw Error("glTF: cannot encode atlas page " + std::to_string(k));
    tinygltf::Image image;
    image.bufferView = AddView(model, encoded.data(), encoded.size(), 0);
    image.mimeType = jpeg ? "image/jpeg" : "image/png";
    model.images.push_back(image);
    tinygltf::Texture texture;
    texture.source = static_cast<int>(k);
    model.textures.push_back(texture);
    tinygltf::Material material;
    material.name = "atlas_" + std::to_string(k);
    material.pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(k);
    material.pbrMetallicRoughness.metallicFactor = 0;
    material.pbrMetallicRoughness.roughnessFactor = 1;
    material.doubleSided = true;
    model.materials.push_back(material);
    std::vector<std::uint32_t> indices;
    for (size_t f = 0; f < mesh.triangles.size(); ++f)
      if (textured.face_page[f] == static_cast<int>(k))
        for (int c = 0; c < 3; ++c) indices.push_back(static_cast<std::uint32_t>(3 * f + c));
    if (indices.empty()) continue;
    tinygltf::Primitive primitive;
    primitive.attributes["POSITION"] = position_accessor;
    primitive.attributes["TEXCOORD_0"] = uv_accessor;
    primitive.indices = AddAccessor(
        model,
        AddView(model, indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
        TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());
    primitive.material = static_cast<int>(k);
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    gltf_mesh.primitives.push_back(primitive);
  }
  model.meshes.push_back(gltf_mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "aeroscan model (" + frame + ", Y up)";
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  WriteFileAtomically(path, [&](std::ostream& out) {
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, false, true))
      throw IoError(path + ": tinygltf cannot write the glTF");
  });
}

}  // namespace aeroscan::reconstruction
