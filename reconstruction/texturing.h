// A textured mesh from the photos that made it, after Waechter, Moehrle and
// Goesele ("Let There Be Color!", ECCV 2014):
//   1. view selection: each face's data term is its projected area in a
//      photo (which already falls with distance and incidence), in photos
//      that see it unoccluded (a ray from the camera to the face's centre
//      reaches that face first, on the mesh itself, through Embree) within
//      max_incidence_deg;
//   2. smoothing: neighbouring faces keep one photo where it costs little.
//      The paper solves a Potts MRF with graph cuts; here iterated
//      conditional modes minimise the same energy (data cost 1 − area /
//      the face's best area, plus `smoothness` per edge whose faces differ)
//      from the best labels, a documented greedy approximation;
//   3. charts: connected faces on one photo; each chart's bounding box in
//      its photo (plus padding) is copied into an atlas, shelf-packed into
//      pages of at most max_atlas_size² (a mesh too large spills into more
//      pages);
//   4. seams: the paper's global adjustment adds a colour offset per vertex
//      and chart; here one gain per chart and channel is fitted by least
//      squares so that charts agree at the vertices they share (a coarser
//      global step; no local Poisson editing).
// Faces longer than about 32 photo pixels are first bisected (texture
// coordinates interpolate linearly, the photo maps in perspective). Faces no
// photo sees are given a grey patch and counted.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "reconstruction/sparse_model.h"
#include "scenes/camera.h"
#include "scenes/mesh.h"
#include "scenes/pose.h"

namespace aeroscan::reconstruction {

struct TexturingOptions {
  int max_atlas_size = 8192;      // pixels per side of an atlas page, [256, 16384]
  int padding_px = 2;             // around each chart, [1, 16]
  double max_incidence_deg = 80;  // (0, 90)
  double smoothness = 0.5;        // Potts weight per differing edge, >= 0
  int smoothing_iterations = 8;   // [0, 100]
  bool level_seams = true;
  int threads = 0;
  void Check() const;
};

struct TextureView {
  std::string image_path;  // the photo the camera's pixels refer to
  scenes::Camera camera;
  scenes::Pose pose;
};

// The registered photos of a model, each in `photos_dir` under its name.
// Throws BadInputError naming a photo that is not there.
std::vector<TextureView> TextureViewsOf(const SparseModel& model, const std::string& photos_dir);

struct TexturedMesh {
  scenes::Mesh mesh;  // the input, its long edges split
  // Per triangle corner (3 per triangle), in pixels of the face's atlas page
  // (top-left corner convention, as COLMAP's pixels).
  std::vector<Eigen::Vector2f> corner_pixels;
  std::vector<int> face_page;  // atlas page of each triangle
  std::vector<cv::Mat> pages;  // BGR, 8 bit
};

struct TexturingSummary {
  int views = 0;
  long faces = 0;
  long faces_without_view = 0;
  long faces_relabelled = 0;  // by the smoothing
  int charts = 0;
  int pages = 0;
  long atlas_pixels = 0;
  double gain_min = 1, gain_max = 1;  // seam levelling's gains
  double seconds = 0;
};

// Throws BadInputError when no face is seen by any view (a mesh and a model
// in different frames) or a photo cannot be read.
TexturedMesh TextureMesh(const scenes::Mesh& mesh, const std::vector<TextureView>& views,
                         const TexturingOptions& options, TexturingSummary* summary = nullptr);

// OUT_DIR/STEM.obj, STEM.mtl and STEM_atlas_K.png (one material per page),
// and a glTF 2.0 binary with the pages embedded as PNG, or as JPEG of
// `jpeg_quality` (1-100) when it is > 0 (through tinygltf). The glTF is Y-up
// as the format asks: (x, y, z) becomes (x, z, −y). Each file is written
// atomically.
void WriteTexturedObj(const TexturedMesh& textured, const std::string& out_dir,
                      const std::string& stem);
// `frame` names the vertices' frame in the glTF's node name and asset
// extras ("local ENU", or a CRS and the offset its coordinates are less).
void WriteTexturedGlb(const TexturedMesh& textured, const std::string& path, int jpeg_quality = 0,
                      const std::string& frame = "local ENU");

// A light version for viewers that download the model: `mesh` simplified to
// at most `max_faces` faces (edge collapse, meshing.h), textured again from
// the same views (charts survive; decimating a textured mesh would cut
// them; texturing splits long faces again, so the result has more), its
// atlas shrunk to at most `max_atlas_pixels`.
TexturedMesh TexturePreview(const scenes::Mesh& mesh, const std::vector<TextureView>& views,
                            const TexturingOptions& options, long max_faces, long max_atlas_pixels);

// Scales every atlas page (and the corners' pixels with it) by one factor
// so that the pages hold at most `max_pixels` pixels in all; a smaller atlas
// is left as it is. For previews, where download size matters more than
// texel density.
void ShrinkAtlas(TexturedMesh* textured, long max_pixels);

// The texture's colour (BGR, 0-255, bilinear) at barycentric (u, v) of a
// face, as the ray caster reports a hit.
Eigen::Vector3d TexelAt(const TexturedMesh& textured, int face, float u, float v);

// The textured mesh seen from a view, against its photo: each pixel's ray
// (every `step`-th pixel) hits the mesh (Embree), its texel is read from
// the atlas (bilinear), and the PSNR over the pixels the mesh covers is
// returned (8-bit RGB, dB); `covered` gets their number.
double TexturePsnr(const TexturedMesh& textured, const TextureView& view, int step = 2,
                   long* covered = nullptr);
// The same for the mesh's own per-vertex colours (linearly interpolated
// across each face), the texture-less alternative; BadInputError when the
// mesh has none.
double VertexColorPsnr(const scenes::Mesh& mesh, const TextureView& view, int step = 2,
                       long* covered = nullptr);

}  // namespace aeroscan::reconstruction
