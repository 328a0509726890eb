#include "scenes/projected_crs.h"

#include <proj.h>

#include <GeographicLib/UTMUPS.hpp>
#include <cmath>
#include <cstdlib>

#include "base/error.h"
#include "scenes/geoid.h"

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

Heights ParseHeights(const std::string& text) {
  if (text == "ellipsoidal") return Heights::kEllipsoidal;
  if (text == "egm96") return Heights::kEgm96;
  throw BadInputError("--heights " + text + ": give ellipsoidal (WGS84) or egm96 (geoid)");
}

const char* ProjectedCrs::heights_text() const {
  return heights_ == Heights::kEgm96 ? "EGM96 geoid (EPSG:5773), metres"
                                     : "WGS84 ellipsoidal, metres";
}

ProjectedCrs::ProjectedCrs(const std::string& spec, const GeodeticPoint& site, Heights heights)
    : proj_(std::make_unique<Proj>()), heights_(heights) {
  epsg_ = spec.empty() || spec == "auto" ? UtmEpsgFor(site) : ParseEpsg(spec);
  const std::string horizontal = "EPSG:" + std::to_string(epsg_);
  proj_->ctx = proj_context_create();
  if (!proj_->ctx) throw Error("PROJ: proj_context_create failed");
  proj_log_level(proj_->ctx, PJ_LOG_NONE);  // library code never prints; errors are thrown
  proj_->crs = proj_create(proj_->ctx, horizontal.c_str());
  if (!proj_->crs)
    throw BadInputError("--crs " + horizontal + ": PROJ does not know this CRS (" +
                        proj_context_errno_string(proj_->ctx, proj_context_errno(proj_->ctx)) +
                        ")");
  if (proj_get_type(proj_->crs) != PJ_TYPE_PROJECTED_CRS)
    throw BadInputError("--crs " + horizontal +
                        ": not a projected CRS (metres east and north); use a UTM or national "
                        "grid code");
  // EGM96 heights: the compound CRS of the projected one and EPSG:5773
  // names them in the WKT; the heights themselves come from the one geoid
  // (geoid.h), which refuses to run without its grid.
  if (heights_ == Heights::kEgm96) {
    try {
      GeoidUndulationM(site.latitude_deg, site.longitude_deg);
    } catch (const Error& e) {
      throw BadInputError(std::string("--heights egm96: no EGM96 geoid grid: ") + e.what());
    }
    const std::string compound = horizontal + "+5773";
    PJ* with_heights = proj_create(proj_->ctx, compound.c_str());
    if (!with_heights) throw Error("PROJ: cannot make the compound CRS " + compound);
    proj_destroy(proj_->crs);
    proj_->crs = with_heights;
  }
  const char* name = proj_get_name(proj_->crs);
  name_ = name ? name : horizontal;
  const char* const options[] = {"MULTILINE=NO", nullptr};
  const char* wkt = proj_as_wkt(proj_->ctx, proj_->crs, PJ_WKT1_GDAL, options);
  if (!wkt) throw Error("PROJ: no WKT for " + horizontal);
  wkt_ = wkt;
  PJ* raw = proj_create_crs_to_crs(proj_->ctx, "EPSG:4979", horizontal.c_str(), nullptr);
  if (!raw)
    throw BadInputError("--crs " + horizontal + ": PROJ finds no transformation from WGS84");
  // Longitude first, whatever the CRS's own axis order.
  proj_->transform = proj_normalize_for_visualization(proj_->ctx, raw);
  proj_destroy(raw);
  if (!proj_->transform) throw Error("PROJ: cannot normalise the transformation to " + horizontal);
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
  // The projected CRS is 2D: the height is the ellipsoidal one, or that
  // less the geoid's undulation there.
  const double h = point.ellipsoidal_height_m;
  return {out.xyz.x, out.xyz.y,
          heights_ == Heights::kEgm96
              ? h - GeoidUndulationM(point.latitude_deg, point.longitude_deg)
              : h};
}

GeodeticPoint ProjectedCrs::ToGeodetic(const Eigen::Vector3d& projected) const {
  proj_errno_reset(proj_->transform);
  const PJ_COORD out = proj_trans(proj_->transform, PJ_INV,
                                  proj_coord(projected.x(), projected.y(), projected.z(), 0));
  const double h = heights_ == Heights::kEgm96
                       ? projected.z() + GeoidUndulationM(out.lpz.phi, out.lpz.lam)
                       : projected.z();
  return {out.lpz.phi, out.lpz.lam, h};
}

std::vector<Eigen::Vector3d> ProjectedCrs::FromEnu(const Georeference& frame,
                                                   const std::vector<Eigen::Vector3d>& enu) const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(enu.size());
  for (const Eigen::Vector3d& p : enu) out.push_back(FromGeodetic(frame.ToGeodetic(p)));
  return out;
}

}  // namespace aeroscan::scenes
