#include "scenes/projected_crs.h"

#include <proj.h>

#include <GeographicLib/UTMUPS.hpp>
#include <cmath>
#include <cstdlib>

#include "base/error.h"

namespace aeroscan::scenes {

struct ProjectedCrs::Proj {
  PJ_CONTEXT* ctx = nullptr;
  PJ* crs = nullptr;
  PJ* transform = nullptr;  // WGS84 (3D, lon/lat order) -> the projected CRS
  ~Proj() {
    if (transform) proj_destroy(transform);
    if (crs) proj_destroy(crs);
    if (ctx) proj_context_destroy(ctx);
  }
};

int UtmEpsgFor(const GeodeticPoint& site) {
  const int zone = GeographicLib::UTMUPS::StandardZone(site.latitude_deg, site.longitude_deg);
  const bool north = site.latitude_deg >= 0;
  if (zone == GeographicLib::UTMUPS::UPS) return north ? 32661 : 32761;
  return (north ? 32600 : 32700) + zone;
}

namespace {

int ParseEpsg(const std::string& spec) {
  const std::string prefix = "EPSG:";
  if (spec.size() <= prefix.size() || spec.compare(0, prefix.size(), prefix) != 0)
    throw BadInputError("--crs " + spec + ": give auto (the site's UTM zone) or EPSG:N");
  char* end = nullptr;
  const long code = std::strtol(spec.c_str() + prefix.size(), &end, 10);
  if (*end != '\0' || code <= 0 || code > 999999)
    throw BadInputError("--crs " + spec + ": the EPSG code must be a positive integer");
  return static_cast<int>(code);
}

}  // namespace

ProjectedCrs::ProjectedCrs(const std::string& spec, const GeodeticPoint& site)
    : proj_(std::make_unique<Proj>()) {
  epsg_ = spec.empty() || spec == "auto" ? UtmEpsgFor(site) : ParseEpsg(spec);
  const std::string code = "EPSG:" + std::to_string(epsg_);
  proj_->ctx = proj_context_create();
  if (!proj_->ctx) throw Error("PROJ: proj_context_create failed");
  proj_log_level(proj_->ctx, PJ_LOG_NONE);  // library code never prints; errors are thrown
  proj_->crs = proj_create(proj_->ctx, code.c_str());
  if (!proj_->crs)
    throw BadInputError("--crs " + code + ": PROJ does not know this CRS (" +
                        proj_context_errno_string(proj_->ctx, proj_context_errno(proj_->ctx)) +
                        ")");
  if (proj_get_type(proj_->crs) != PJ_TYPE_PROJECTED_CRS)
    throw BadInputError("--crs " + code +
                        ": not a projected CRS (metres east and north); use a UTM or national "
                        "grid code");
  const char* name = proj_get_name(proj_->crs);
  name_ = name ? name : code;
  const char* const options[] = {"MULTILINE=NO", nullptr};
  const char* wkt = proj_as_wkt(proj_->ctx, proj_->crs, PJ_WKT1_GDAL, options);
  if (!wkt) throw Error("PROJ: no WKT for " + code);
  wkt_ = wkt;
  PJ* raw = proj_create_crs_to_crs(proj_->ctx, "EPSG:4979", code.c_str(), nullptr);
  if (!raw) throw BadInputError("--crs " + code + ": PROJ finds no transformation from WGS84");
  // Longitude first, whatever the CRS's own axis order.
  proj_->transform = proj_normalize_for_visualization(proj_->ctx, raw);
  proj_destroy(raw);
  if (!proj_->transform) throw Error("PROJ: cannot normalise the transformation to " + code);
}

ProjectedCrs::~ProjectedCrs() = default;
ProjectedCrs::ProjectedCrs(ProjectedCrs&&) noexcept = default;
ProjectedCrs& ProjectedCrs::operator=(ProjectedCrs&&) noexcept = default;

Eigen::Vector3d ProjectedCrs::FromGeodetic(const GeodeticPoint& point) const {
  proj_errno_reset(proj_->transform);
  const PJ_COORD out = proj_trans(
      proj_->transform, PJ_FWD,
      proj_coord(point.longitude_deg, point.latitude_deg, point.ellipsoidal_height_m, 0));
  if (!std::isfinite(out.xyz.x) || !std::isfinite(out.xyz.y))
    throw BadInputError(name_ + ": the point " + std::to_string(point.latitude_deg) + ", " +
                        std::to_string(point.longitude_deg) +
                        " lies outside the CRS's area; choose another --crs");
  // A 2D projected CRS leaves the height as it came: ellipsoidal.
  return {out.xyz.x, out.xyz.y, point.ellipsoidal_height_m};
}

GeodeticPoint ProjectedCrs::ToGeodetic(const Eigen::Vector3d& projected) const {
  proj_errno_reset(proj_->transform);
  const PJ_COORD out = proj_trans(proj_->transform, PJ_INV,
                                  proj_coord(projected.x(), projected.y(), projected.z(), 0));
  return {out.lpz.phi, out.lpz.lam, projected.z()};
}

std::vector<Eigen::Vector3d> ProjectedCrs::FromEnu(const Georeference& frame,
                                                   const std::vector<Eigen::Vector3d>& enu) const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(enu.size());
  for (const Eigen::Vector3d& p : enu) out.push_back(FromGeodetic(frame.ToGeodetic(p)));
  return out;
}

}  // namespace aeroscan::scenes
