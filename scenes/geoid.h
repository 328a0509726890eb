// Ellipsoidal ↔ AMSL (EGM96) heights through PROJ and the EGM96 grid of
// proj-data, for mission files, photo metadata and projected outputs alike.
// Refuses to run on PROJ's do-nothing fallback (geoid undulation 0), which
// PROJ 9 silently picks when the grid file is missing.
#pragma once

namespace aeroscan::scenes {

// Geoid undulation N (metres) at a WGS84 position: AMSL = ellipsoidal − N.
// Throws Error naming the missing grid (install proj-data) when EGM96 is
// unavailable.
double GeoidUndulationM(double latitude_deg, double longitude_deg);

inline double EllipsoidalToAmsl(double lat, double lon, double h_ellipsoid) {
  return h_ellipsoid - GeoidUndulationM(lat, lon);
}
inline double AmslToEllipsoidal(double lat, double lon, double h_amsl) {
  return h_amsl + GeoidUndulationM(lat, lon);
}

}  // namespace aeroscan::scenes
