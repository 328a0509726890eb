// What a drone writes into each photo: EXIF GPS, camera, and DJI's XMP
// (drone-dji namespace), read and written with exiv2 as DJI cameras lay
// them out (compare `exiv2 -pa` on ../shared/data/drone/turin_nadir).
#pragma once

#include <optional>
#include <string>

#include "scenes/camera.h"

namespace aeroscan::drone_io {

// DJI's factory lens calibration (XMP drone-dji:DewarpData), OpenCV's model:
// "DATE;fx,fy,cx,cy,k1,k2,p1,p2,k3" with fx, fy in pixels and cx, cy the
// principal point's offset in pixels from CalibratedOpticalCenterX/Y.
struct DewarpData {
  std::string date;
  double fx = 0, fy = 0;
  double cx_offset = 0, cy_offset = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
};
// Nullopt unless `text` is a date, a semicolon and nine finite numbers.
std::optional<DewarpData> ParseDewarpData(const std::string& text);
std::string FormatDewarpData(const DewarpData& dewarp);
// The camera a DewarpData describes: `nominal` (size, sensor, names) with its
// focal lengths and distortion, the principal point at nominal's (the
// optical centre DJI writes) plus the offset.
scenes::Camera CameraFromDewarpData(const DewarpData& dewarp, const scenes::Camera& nominal);
// The DewarpData of a camera without rational terms (k4 = k5 = k6 = 0), its
// principal point as an offset from (centre_x, centre_y).
DewarpData DewarpDataOfCamera(const scenes::Camera& camera, double centre_x, double centre_y,
                              const std::string& date);

struct PhotoMetadata {
  std::string make;            // EXIF Make, e.g. "DJI"
  std::string model;           // EXIF Model, e.g. "FC6360"
  double focal_length_mm = 0;  // EXIF FocalLength
  int focal_length_35mm = 0;   // EXIF FocalLengthIn35mmFilm
  int width = 0, height = 0;   // EXIF PixelX/YDimension: the stored pixels
  // EXIF Orientation, 1-8: how the stored pixels are turned or mirrored to
  // be shown (scenes::Camera::Oriented); 1 when absent or out of range.
  int orientation = 1;
  std::string datetime;  // "YYYY:MM:DD HH:MM:SS"

  // EXIF GPS. gps_altitude_m is AMSL (GPSAltitudeRef 0) or, when negative,
  // below sea level (ref 1); reading returns the signed value.
  std::optional<double> latitude_deg, longitude_deg, gps_altitude_m;

  // DJI XMP. Relative altitude is above the take-off point; absolute is AMSL.
  std::optional<double> relative_altitude_m, absolute_altitude_m;
  std::optional<double> gimbal_pitch_deg, gimbal_yaw_deg, gimbal_roll_deg;
  std::optional<double> flight_yaw_deg, flight_pitch_deg, flight_roll_deg;
  std::optional<double> calibrated_focal_length_px;
  std::optional<double> calibrated_optical_center_x_px, calibrated_optical_center_y_px;
  std::optional<DewarpData> dewarp_data;  // absent or unreadable: nullopt
  std::optional<int> dewarp_flag;         // 1: the photo is already undistorted
  // RTK: RtkFlag 50 is a fixed solution; RtkStdLon/Lat/Hgt its standard
  // deviations in metres.
  std::optional<int> rtk_flag;
  std::optional<double> rtk_std_lon_m, rtk_std_lat_m, rtk_std_hgt_m;
};

// Writes every set field into the existing image file (in place). Throws
// IoError naming the file on failure.
void WritePhotoMetadata(const std::string& image_path, const PhotoMetadata& metadata);
// Reads what is present; absent fields stay empty. Throws BadInputError
// naming the file when it is not a readable image.
PhotoMetadata ReadPhotoMetadata(const std::string& image_path);

// DJI writes yaw in (-180, 180]; headings elsewhere are [0, 360).
double HeadingToDjiYawDeg(double heading_deg);

}  // namespace aeroscan::drone_io
