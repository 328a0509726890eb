// Multi-view stereo on the SGM core: for every registered image, its
// selected source views are rectified against it pair by pair, matched with
// SGM over the disparity range the sparse points imply, and the disparities
// turned into depths of the reference view; the depths of the pairs are then
// checked against each other. Depth and normal maps are written in COLMAP's
// layout (dense/stereo/{depth,normal}_maps/NAME.geometric.bin), so COLMAP's
// fusion and GUI read them too.
#pragma once

#include <string>

#include "base/progress.h"
#include "reconstruction/rectification.h"
#include "reconstruction/sparse_model.h"
#include "reconstruction/view_selection.h"
#include "scenes/mesh.h"
#include "scenes/ray_caster.h"
#include "stereo/sgm.h"

namespace aeroscan::reconstruction {

struct MvsOptions {
  ViewSelectionOptions view_selection;
  stereo::SgmOptions sgm;  // disparity range is set per pair from the sparse points
  // Rectified resolution relative to the photos, (0, 2]; 0.5 halves it.
  double scale = 1.0;
  // Per pair, [16, 512]. A pair whose depth range needs more is matched at
  // a lower resolution where it fits (down to a quarter of `scale`).
  int max_disparities = 256;
  // Sparse depths of the reference image, 2nd to 98th percentile, widened
  // by this fraction on both sides, give the disparity range. [0, 1].
  double depth_margin = 0.25;
  // Pairs agree on a pixel when their depths differ by at most this
  // fraction. A pixel needs min_agreeing_pairs agreeing pairs (just one when
  // an image has a single source). (0, 0.2].
  double pair_consistency = 0.02;
  int min_agreeing_pairs = 2;
  int threads = 0;

  void Check() const;
};

struct MvsSummary {
  int images = 0;          // depth maps written
  int skipped_images = 0;  // without enough source views or sparse points
  int pairs = 0;           // SGM runs
  int reduced_pairs = 0;   // of those, matched below `scale` so their depth range fits the search
  double prior_coverage = 0;  // with a prior mesh: mean share of rectified pixels it covers
  double valid_fraction = 0;  // mean share of pixels with a depth
  double sgm_seconds = 0;     // summed over the workers
  int workers = 1;            // views matched at once, each on its share of the cores
  double seconds = 0;
};

// Photos are read from image_dir by their model names. Writes into
// dense_dir/stereo/{depth_maps,normal_maps}. Throws BadInputError for
// missing photos or bad options.
//
// `prior_mesh` (optional, in the model's frame: a coarse mesh of the scene)
// gives SGM-P orientation priors: in each rectified pair, the disparity
// slope of the mesh's surface under every pixel, zero where the mesh is
// absent or jumps.
MvsSummary ComputeDepthMaps(const SparseModel& model, const std::string& image_dir,
                            const std::string& dense_dir, const MvsOptions& options,
                            const ProgressCallback& progress = {},
                            const scenes::Mesh* prior_mesh = nullptr);

// The disparity gradient a mesh implies in the rectified left view of a pair
// (central differences of f·B/z, one-sided next to holes, zero across
// jumps of more than `max_jump` disparities); `covered` (optional) gets the
// share of pixels that see the mesh.
stereo::DisparityGradientPrior PriorFromMesh(const scenes::RayCaster& caster,
                                             const RectifiedPair& pair, int threads,
                                             double* covered = nullptr, float max_jump = 1.0f);

}  // namespace aeroscan::reconstruction
