#include "scenes/geoid.h"

#include <proj.h>

#include <cmath>
#include <memory>
#include <string>

#include "base/error.h"

namespace aeroscan::scenes {
namespace {

constexpr char kGrid[] = "egm96_15.gtx";

// An explicit vgridshift pipeline rather than EPSG:4979 -> EPSG:4326+5773:
// the CRS route lets PROJ fall back to a ballpark (N = 0) operation when the
// grid is missing, while a named grid without '@' makes proj_create fail.
// With +multiplier=1, z_out = z_in + N, so feeding z = 0 returns N itself.
constexpr char kPipeline[] =
    "+proj=pipeline"
    " +step +proj=unitconvert +xy_in=deg +xy_out=rad"
    " +step +proj=vgridshift +grids=egm96_15.gtx +multiplier=1"
    " +step +proj=unitconvert +xy_in=rad +xy_out=deg";

std::string MissingGridMessage(const std::string& why) {
  return std::string("Geoid: cannot use the EGM96 grid ") + kGrid + " (" + why +
         "); install proj-data (Debian: apt-get install proj-data) or put " + kGrid +
         " in a directory on PROJ_DATA.";
}

// One PROJ context and operation per thread: PJ objects are not thread-safe,
// and creating them costs a file open, so each thread keeps its own.
class GeoidTransform {
 public:
  GeoidTransform() : ctx_(proj_context_create()) {
    if (ctx_ == nullptr) throw Error(MissingGridMessage("proj_context_create failed"));
    // Library code never prints; PROJ would log the failure to stderr, and
    // we report it in the exception instead.
    proj_log_level(ctx_, PJ_LOG_NONE);
    pj_ = proj_create(ctx_, kPipeline);
    if (pj_ == nullptr) {
      const std::string why = proj_context_errno_string(ctx_, proj_context_errno(ctx_));
      proj_context_destroy(ctx_);
      throw Error(MissingGridMessage(why));
    }
  }
  ~GeoidTransform() {
    proj_destroy(pj_);
    proj_context_destroy(ctx_);
  }
  GeoidTransform(const GeoidTransform&) = delete;
  GeoidTransform& operator=(const GeoidTransform&) = delete;

  double Undulation(double latitude_deg, double longitude_deg) const {
    proj_errno_reset(pj_);
    const PJ_COORD out = proj_trans(pj_, PJ_FWD, proj_coord(longitude_deg, latitude_deg, 0.0, 0.0));
    const double n = out.xyz.z;
    // EGM96 undulations lie within about [-107, 86] m; anything else means
    // the grid did not answer (out of coverage, unreadable file).
    if (proj_errno(pj_) != 0 || !std::isfinite(n) || std::abs(n) > 150.0) {
      throw Error(MissingGridMessage("no undulation at latitude " + std::to_string(latitude_deg) +
                                     ", longitude " + std::to_string(longitude_deg) + ": " +
                                     proj_context_errno_string(ctx_, proj_errno(pj_))));
    }
    return n;
  }

 private:
  PJ_CONTEXT* ctx_;
  PJ* pj_ = nullptr;
};

}  // namespace

double GeoidUndulationM(double latitude_deg, double longitude_deg) {
  if (!std::isfinite(latitude_deg) || !std::isfinite(longitude_deg) ||
      std::abs(latitude_deg) > 90.0) {
    throw BadInputError("GeoidUndulationM: latitude " + std::to_string(latitude_deg) +
                        ", longitude " + std::to_string(longitude_deg) +
                        " is not a WGS84 position; pass degrees, latitude in [-90, 90].");
  }
  // Not cached on failure, so a later call (after installing the grid) retries.
  thread_local std::unique_ptr<GeoidTransform> transform;
  if (!transform) transform = std::make_unique<GeoidTransform>();
  return transform->Undulation(latitude_deg, longitude_deg);
}

}  // namespace aeroscan::scenes
