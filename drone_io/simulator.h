// Flies a FlightPlan over a scene in simulation: renders a photo at every
// capture waypoint and writes what a real flight leaves behind (JPEGs with
// EXIF GPS and DJI XMP), plus the ground truth a real flight lacks (true
// poses as a COLMAP text model, true depth maps).
#pragma once

#include <string>

#include "base/progress.h"
#include "scenes/flight_plan.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::drone_io {

struct SimulatorOptions {
  scenes::RenderOptions render;
  // Photos are rendered at this width (height keeps the aspect ratio); 0 =
  // the plan camera's full resolution. EXIF reports the rendered size.
  int image_width = 0;
  int jpeg_quality = 92;    // 1..100
  bool write_depth = true;  // true/depth/NAME.bin (COLMAP dense-map layout)
  // Time stamp of the first photo (EXIF DateTimeOriginal); later photos add
  // the plan's flight time.
  std::string start_datetime = "2026:06:21 10:00:00";

  void Check() const;
};

// Layout written into output_dir:
//   images/IMG_0001.JPG ...       photos with metadata
//   true/sparse/{cameras,images,points3D}.txt   true poses (COLMAP text)
//   true/depth/IMG_0001.JPG.bin   z-depth, COLMAP dense-map layout
//   photos.json                   per photo: name, ENU centre, heading, pitch
struct SimulationSummary {
  int photos = 0;
  double seconds = 0;
  std::string images_dir;
};

SimulationSummary SimulateFlight(const scenes::Scene& scene, const scenes::FlightPlan& plan,
                                 const SimulatorOptions& options, const std::string& output_dir,
                                 const ProgressCallback& progress = {});

}  // namespace aeroscan::drone_io
