#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <vector>

#include "base/error.h"
#include "drone_io/photo_metadata.h"
#include "tests/test_support.h"

namespace aeroscan::drone_io {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::DataDir;

fs::path DjiPhoto() { return DataDir() / "drone/turin_nadir/DJI_0010.JPG"; }

using aeroscan::testing::Capture;

PhotoMetadata FullMetadata() {
  PhotoMetadata m;
  m.make = "DJI";
  m.model = "FC6310";
  m.focal_length_mm = 8.8;
  m.focal_length_35mm = 24;
  m.width = 5472;
  m.height = 3648;
  m.datetime = "2025:06:01 10:11:12";
  m.latitude_deg = -33.91234567;  // south and west: refs S and W
  m.longitude_deg = -70.12345678;
  m.gps_altitude_m = 612.345;
  m.relative_altitude_m = 80.25;
  m.absolute_altitude_m = 612.35;
  m.gimbal_pitch_deg = -45.5;
  m.gimbal_yaw_deg = -179.9;
  m.gimbal_roll_deg = 0.0;
  m.flight_yaw_deg = 12.34;
  m.flight_pitch_deg = -3.21;
  m.flight_roll_deg = 1.5;
  m.calibrated_focal_length_px = 3666.666504;
  m.calibrated_optical_center_x_px = 2736.0;
  m.calibrated_optical_center_y_px = 1824.0;
  DewarpData dewarp;
  dewarp.date = "2024-05-06";
  dewarp.fx = 3680.25;
  dewarp.fy = 3678.5;
  dewarp.cx_offset = -12.5;
  dewarp.cy_offset = 7.25;
  dewarp.k1 = -0.2731;
  dewarp.k2 = 0.1123;
  dewarp.p1 = 0.0004;
  dewarp.p2 = -0.0002;
  dewarp.k3 = -0.0345;
  m.dewarp_data = dewarp;
  m.dewarp_flag = 0;
  m.rtk_flag = 50;
  m.rtk_std_lon_m = 0.01053;
  m.rtk_std_lat_m = 0.0138;
  m.rtk_std_hgt_m = 0.0205;
  return m;
}

void ExpectEqual(const PhotoMetadata& a, const PhotoMetadata& b) {
  EXPECT_EQ(a.make, b.make);
  EXPECT_EQ(a.model, b.model);
  EXPECT_NEAR(a.focal_length_mm, b.focal_length_mm, 1e-3);
  EXPECT_EQ(a.focal_length_35mm, b.focal_length_35mm);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.datetime, b.datetime);
  auto near = [](const std::optional<double>& x, const std::optional<double>& y, double tol,
                 const char* name) {
    ASSERT_EQ(x.has_value(), y.has_value()) << name;
    if (x) {
      EXPECT_NEAR(*x, *y, tol) << name;
    }
  };
  near(a.latitude_deg, b.latitude_deg, 1e-7, "latitude");
  near(a.longitude_deg, b.longitude_deg, 1e-7, "longitude");
  near(a.gps_altitude_m, b.gps_altitude_m, 0.01, "gps_altitude");
  near(a.relative_altitude_m, b.relative_altitude_m, 0.01, "relative_altitude");
  near(a.absolute_altitude_m, b.absolute_altitude_m, 0.01, "absolute_altitude");
  near(a.gimbal_pitch_deg, b.gimbal_pitch_deg, 0.01, "gimbal_pitch");
  near(a.gimbal_yaw_deg, b.gimbal_yaw_deg, 0.01, "gimbal_yaw");
  near(a.gimbal_roll_deg, b.gimbal_roll_deg, 0.01, "gimbal_roll");
  near(a.flight_yaw_deg, b.flight_yaw_deg, 0.01, "flight_yaw");
  near(a.flight_pitch_deg, b.flight_pitch_deg, 0.01, "flight_pitch");
  near(a.flight_roll_deg, b.flight_roll_deg, 0.01, "flight_roll");
  near(a.calibrated_focal_length_px, b.calibrated_focal_length_px, 1e-5, "focal_px");
  near(a.calibrated_optical_center_x_px, b.calibrated_optical_center_x_px, 1e-5, "cx");
  near(a.calibrated_optical_center_y_px, b.calibrated_optical_center_y_px, 1e-5, "cy");
  ASSERT_EQ(a.dewarp_data.has_value(), b.dewarp_data.has_value());
  if (a.dewarp_data) {
    EXPECT_EQ(a.dewarp_data->date, b.dewarp_data->date);
    EXPECT_EQ(FormatDewarpData(*a.dewarp_data), FormatDewarpData(*b.dewarp_data));
  }
  EXPECT_EQ(a.dewarp_flag, b.dewarp_flag);
  EXPECT_EQ(a.rtk_flag, b.rtk_flag);
  near(a.rtk_std_lon_m, b.rtk_std_lon_m, 1e-5, "rtk_std_lon");
  near(a.rtk_std_lat_m, b.rtk_std_lat_m, 1e-5, "rtk_std_lat");
  near(a.rtk_std_hgt_m, b.rtk_std_hgt_m, 1e-5, "rtk_std_hgt");
}

class PhotoMetadataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aeroscan_photo_metadata_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  // A writable copy of the real DJI photo (the shared data is read-only).
  std::string CopyOfDjiPhoto(const std::string& name) {
    const fs::path path = dir_ / name;
    fs::copy_file(DjiPhoto(), path, fs::copy_options::overwrite_existing);
    fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write);
    return path.string();
  }

  // A JPEG with no EXIF, XMP or IPTC at all, made here so these tests need
  // no shared data.
  std::string BareJpeg(const std::string& name) {
    const std::string path = (dir_ / name).string();
    cv::Mat image(48, 64, CV_8UC3);
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x)
        image.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 4, y * 5, (x + y) * 2);
    }
    EXPECT_TRUE(cv::imwrite(path, image));
    return path;
  }

  fs::path dir_;
};

#define SKIP_WITHOUT_DJI_PHOTO()                   \
  if (!fs::exists(DjiPhoto()))                     \
  GTEST_SKIP() << "no DJI photo at " << DjiPhoto() \
               << "; set AEROSCAN_DATA_DIR to the shared data folder"

TEST_F(PhotoMetadataTest, ReadsRealDjiPhoto) {
  SKIP_WITHOUT_DJI_PHOTO();
  const PhotoMetadata m = ReadPhotoMetadata(DjiPhoto().string());
  EXPECT_EQ(m.make, "DJI");
  EXPECT_EQ(m.model, "FC6360");
  EXPECT_NEAR(m.focal_length_mm, 5.74, 1e-9);
  EXPECT_EQ(m.focal_length_35mm, 40);
  EXPECT_EQ(m.width, 1600);
  EXPECT_EQ(m.height, 1300);
  EXPECT_EQ(m.datetime, "2026:01:26 13:50:17");
  // EXIF: 45/1 1/1 537444/10000 N, 7/1 37/1 136771/10000 E, 349583/1000 ref 0;
  // XMP GpsLatitude 45.03159568 agrees to 1e-8.
  ASSERT_TRUE(m.latitude_deg && m.longitude_deg && m.gps_altitude_m);
  EXPECT_NEAR(*m.latitude_deg, 45.0 + 1.0 / 60 + 53.7444 / 3600, 1e-12);
  EXPECT_NEAR(*m.latitude_deg, 45.03159568, 1e-7);
  EXPECT_NEAR(*m.longitude_deg, 7.62046587, 1e-7);
  EXPECT_NEAR(*m.gps_altitude_m, 349.583, 1e-9);
  ASSERT_TRUE(m.relative_altitude_m && m.absolute_altitude_m);
  EXPECT_DOUBLE_EQ(*m.relative_altitude_m, 44.47);  // written "+44.47"
  EXPECT_DOUBLE_EQ(*m.absolute_altitude_m, 349.58);
  EXPECT_DOUBLE_EQ(m.gimbal_pitch_deg.value(), -90.0);
  EXPECT_DOUBLE_EQ(m.gimbal_yaw_deg.value(), 106.8);
  EXPECT_DOUBLE_EQ(m.gimbal_roll_deg.value(), 0.0);
  EXPECT_DOUBLE_EQ(m.flight_yaw_deg.value(), 107.0);
  EXPECT_DOUBLE_EQ(m.flight_pitch_deg.value(), 0.0);
  EXPECT_DOUBLE_EQ(m.flight_roll_deg.value(), 0.8);
  EXPECT_DOUBLE_EQ(m.calibrated_focal_length_px.value(), 1913.333374);
  EXPECT_DOUBLE_EQ(m.calibrated_optical_center_x_px.value(), 800.0);
  EXPECT_DOUBLE_EQ(m.calibrated_optical_center_y_px.value(), 650.0);
  // drone-dji:DewarpData "2022-03-02;1973.0899658,1955.6500244,-19.0419922,
  // -11.4249878,-0.4227500,0.3691010,0.0040638,0.0040638,-0.2643060".
  ASSERT_TRUE(m.dewarp_data.has_value());
  EXPECT_EQ(m.dewarp_data->date, "2022-03-02");
  EXPECT_DOUBLE_EQ(m.dewarp_data->fx, 1973.0899658);
  EXPECT_DOUBLE_EQ(m.dewarp_data->cy_offset, -11.4249878);
  EXPECT_DOUBLE_EQ(m.dewarp_data->k3, -0.264306);
  EXPECT_EQ(m.dewarp_flag, 0);
  EXPECT_EQ(m.rtk_flag, 50);
  EXPECT_DOUBLE_EQ(m.rtk_std_lon_m.value(), 0.01053);
  EXPECT_DOUBLE_EQ(m.rtk_std_hgt_m.value(), 0.0205);
}

TEST(DewarpData, ParsesDjisLayoutAndRefusesAnythingElse) {
  const auto d = ParseDewarpData(
      "2022-03-02;1973.0899658,1955.65,-19.04,-11.42,-0.42275,0.369101,0.004,0.005,-0.264306");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->date, "2022-03-02");
  EXPECT_DOUBLE_EQ(d->fx, 1973.0899658);
  EXPECT_DOUBLE_EQ(d->fy, 1955.65);
  EXPECT_DOUBLE_EQ(d->cx_offset, -19.04);
  EXPECT_DOUBLE_EQ(d->cy_offset, -11.42);
  EXPECT_DOUBLE_EQ(d->k1, -0.42275);
  EXPECT_DOUBLE_EQ(d->k2, 0.369101);
  EXPECT_DOUBLE_EQ(d->p1, 0.004);
  EXPECT_DOUBLE_EQ(d->p2, 0.005);
  EXPECT_DOUBLE_EQ(d->k3, -0.264306);
  EXPECT_EQ(ParseDewarpData(FormatDewarpData(*d))->fx, d->fx);
  EXPECT_FALSE(ParseDewarpData(""));
  EXPECT_FALSE(ParseDewarpData("1973,1955,0,0,0,0,0,0,0"));               // no date
  EXPECT_FALSE(ParseDewarpData("2022-03-02;1973,1955,0,0,0,0,0,0"));      // eight numbers
  EXPECT_FALSE(ParseDewarpData("2022-03-02;1973,1955,0,0,0,0,0,0,0,0"));  // ten
  EXPECT_FALSE(ParseDewarpData("2022-03-02;1973,1955,0,0,x,0,0,0,0"));    // not a number
  EXPECT_FALSE(ParseDewarpData("2022-03-02;0,1955,0,0,0,0,0,0,0"));       // no focal length
}

TEST_F(PhotoMetadataTest, BareJpegReadsAsEmpty) {
  const PhotoMetadata m = ReadPhotoMetadata(BareJpeg("bare.jpg"));
  EXPECT_TRUE(m.make.empty());
  EXPECT_TRUE(m.datetime.empty());
  EXPECT_EQ(m.focal_length_mm, 0);
  EXPECT_EQ(m.width, 64);  // from the JPEG itself when EXIF has no size
  EXPECT_FALSE(m.latitude_deg || m.longitude_deg || m.gps_altitude_m);
  EXPECT_FALSE(m.relative_altitude_m || m.absolute_altitude_m);
  EXPECT_FALSE(m.gimbal_pitch_deg || m.gimbal_yaw_deg || m.gimbal_roll_deg);
  EXPECT_FALSE(m.flight_yaw_deg || m.flight_pitch_deg || m.flight_roll_deg);
  EXPECT_FALSE(m.calibrated_focal_length_px || m.calibrated_optical_center_x_px ||
               m.calibrated_optical_center_y_px);
}

TEST_F(PhotoMetadataTest, RoundTripsEveryFieldOnBareJpeg) {
  const std::string path = BareJpeg("full.jpg");
  const PhotoMetadata written = FullMetadata();
  WritePhotoMetadata(path, written);
  ExpectEqual(ReadPhotoMetadata(path), written);

  // Layout as DJI's: unsigned rationals, deg/1 min/1 sec/10000, version 2.3.0.0.
  Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(path);
  image->readMetadata();
  Exiv2::ExifData& exif = image->exifData();
  const auto lat = exif.findKey(Exiv2::ExifKey("Exif.GPSInfo.GPSLatitude"));
  ASSERT_NE(lat, exif.end());
  EXPECT_EQ(lat->typeId(), Exiv2::unsignedRational);
  ASSERT_EQ(lat->count(), 3u);
  EXPECT_EQ(lat->toRational(0).second, 1);
  EXPECT_EQ(lat->toRational(1).second, 1);
  EXPECT_EQ(lat->toRational(2).second, 10000);
  EXPECT_EQ(exif["Exif.GPSInfo.GPSLatitudeRef"].toString(), "S");
  EXPECT_EQ(exif["Exif.GPSInfo.GPSLongitudeRef"].toString(), "W");
  EXPECT_EQ(exif["Exif.GPSInfo.GPSVersionID"].toString(), "2 3 0 0");
  EXPECT_EQ(exif["Exif.GPSInfo.GPSVersionID"].typeId(), Exiv2::unsignedByte);
  EXPECT_EQ(exif["Exif.GPSInfo.GPSAltitudeRef"].typeId(), Exiv2::unsignedByte);
  EXPECT_EQ(exif["Exif.Photo.FocalLength"].typeId(), Exiv2::unsignedRational);
  EXPECT_EQ(exif["Exif.Photo.FocalLengthIn35mmFilm"].typeId(), Exiv2::unsignedShort);
  EXPECT_EQ(exif["Exif.Image.DateTime"].toString(), written.datetime);
  EXPECT_EQ(exif["Exif.Photo.DateTimeDigitized"].toString(), written.datetime);
}

TEST_F(PhotoMetadataTest, KeepsSubArcsecondPrecisionAtMinuteBoundaries) {
  const std::string path = BareJpeg("boundary.jpg");
  for (double lat : {45.99999999, 0.00000001, -89.99999995, 12.5}) {
    PhotoMetadata m;
    m.latitude_deg = lat;
    m.longitude_deg = 179.99999999;
    WritePhotoMetadata(path, m);
    const PhotoMetadata r = ReadPhotoMetadata(path);
    EXPECT_NEAR(r.latitude_deg.value(), lat, 1e-7);
    EXPECT_NEAR(r.longitude_deg.value(), 179.99999999, 1e-7);
  }
}

TEST_F(PhotoMetadataTest, OverwritesExistingDjiFieldsAndKeepsTheRest) {
  SKIP_WITHOUT_DJI_PHOTO();
  const std::string path = CopyOfDjiPhoto("overwrite.jpg");
  PhotoMetadata m;
  m.latitude_deg = 46.5;
  m.longitude_deg = 8.25;
  m.relative_altitude_m = 120.0;
  m.gimbal_pitch_deg = -30.0;
  WritePhotoMetadata(path, m);
  const PhotoMetadata r = ReadPhotoMetadata(path);
  EXPECT_NEAR(r.latitude_deg.value(), 46.5, 1e-9);
  EXPECT_NEAR(r.longitude_deg.value(), 8.25, 1e-9);
  EXPECT_DOUBLE_EQ(r.relative_altitude_m.value(), 120.0);
  EXPECT_DOUBLE_EQ(r.gimbal_pitch_deg.value(), -30.0);
  // Untouched fields are the photo's own.
  EXPECT_EQ(r.model, "FC6360");
  EXPECT_DOUBLE_EQ(r.absolute_altitude_m.value(), 349.58);
  EXPECT_DOUBLE_EQ(r.calibrated_focal_length_px.value(), 1913.333374);
  const std::string dump = Capture("exiv2 -pa '" + path + "' 2>/dev/null");
  if (!dump.empty()) {
    EXPECT_NE(dump.find("Xmp.drone-dji.DewarpData"), std::string::npos);
    EXPECT_NE(dump.find("+120.00"), std::string::npos);
  }
}

TEST_F(PhotoMetadataTest, NegativeAltitudeUsesBelowSeaLevelRef) {
  const std::string path = BareJpeg("dead_sea.jpg");
  PhotoMetadata m;
  m.gps_altitude_m = -412.34;
  WritePhotoMetadata(path, m);
  EXPECT_NEAR(ReadPhotoMetadata(path).gps_altitude_m.value(), -412.34, 1e-6);

  Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(path);
  image->readMetadata();
  Exiv2::ExifData& exif = image->exifData();
  EXPECT_EQ(exif["Exif.GPSInfo.GPSAltitudeRef"].toLong(), 1);
  const Exiv2::Rational alt = exif["Exif.GPSInfo.GPSAltitude"].toRational();
  EXPECT_NEAR(static_cast<double>(alt.first) / alt.second, 412.34, 1e-6);

  m.gps_altitude_m = 5.0;  // back above sea level: ref returns to 0
  WritePhotoMetadata(path, m);
  EXPECT_NEAR(ReadPhotoMetadata(path).gps_altitude_m.value(), 5.0, 1e-6);
}

TEST_F(PhotoMetadataTest, ExternalToolsSeeWrittenFields) {
  const std::string path = BareJpeg("external.jpg");
  WritePhotoMetadata(path, FullMetadata());
  const std::string exiv2 = Capture("exiv2 -pa '" + path + "' 2>&1");
  if (exiv2.find("Exif.") == std::string::npos) {
    GTEST_SKIP() << "the exiv2 command line tool is not installed";
  }
  EXPECT_NE(exiv2.find("Exif.GPSInfo.GPSLatitude "), std::string::npos) << exiv2;
  EXPECT_NE(exiv2.find("Xmp.drone-dji.RelativeAltitude"), std::string::npos) << exiv2;
  EXPECT_NE(exiv2.find("+80.25"), std::string::npos) << exiv2;
  EXPECT_NE(exiv2.find("Xmp.tiff.Model"), std::string::npos) << exiv2;

  // exiftool decodes the signed composite position independently of exiv2.
  const std::string exiftool = Capture(
      "exiftool -n -s3 -Composite:GPSLatitude -Composite:GPSLongitude "
      "-XMP-drone-dji:RelativeAltitude '" +
      path + "' 2>/dev/null");
  if (!exiftool.empty()) {
    double lat = 0, lon = 0, rel = 0;
    ASSERT_EQ(std::sscanf(exiftool.c_str(), "%lf %lf %lf", &lat, &lon, &rel), 3) << exiftool;
    EXPECT_NEAR(lat, -33.91234567, 1e-7);
    EXPECT_NEAR(lon, -70.12345678, 1e-7);
    EXPECT_NEAR(rel, 80.25, 1e-9);
  }
}

TEST_F(PhotoMetadataTest, MissingFileOrNonImageIsBadInput) {
  const std::string missing = (dir_ / "missing.jpg").string();
  try {
    ReadPhotoMetadata(missing);
    FAIL() << "expected BadInputError";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string text = (dir_ / "notes.jpg").string();
  std::ofstream(text) << "not a photo\n";
  try {
    ReadPhotoMetadata(text);
    FAIL() << "expected BadInputError";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
  EXPECT_THROW(WritePhotoMetadata(missing, FullMetadata()), IoError);
  EXPECT_THROW(WritePhotoMetadata(text, FullMetadata()), IoError);
}

TEST_F(PhotoMetadataTest, WritesAndReadsFromManyThreads) {
  // The simulator tags photos in parallel; exiv2's XMP toolkit must cope.
  constexpr int kThreads = 8;
  std::vector<std::string> paths;
  for (int i = 0; i < kThreads; ++i) paths.push_back(BareJpeg("t" + std::to_string(i) + ".jpg"));
  std::vector<std::optional<double>> read(kThreads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      PhotoMetadata m = FullMetadata();
      m.relative_altitude_m = 10.0 + i;
      WritePhotoMetadata(paths[i], m);
      read[i] = ReadPhotoMetadata(paths[i]).relative_altitude_m;
    });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kThreads; ++i) EXPECT_DOUBLE_EQ(read[i].value(), 10.0 + i);
}

TEST(HeadingToDjiYaw, MapsHeadingIntoMinus180To180) {
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(0.0), 0.0);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(90.0), 90.0);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(180.0), 180.0);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(180.5), -179.5);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(270.0), -90.0);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(359.5), -0.5);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(360.0), 0.0);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(-180.0), 180.0);
  EXPECT_DOUBLE_EQ(HeadingToDjiYawDeg(540.0), 180.0);
}

}  // namespace
}  // namespace aeroscan::drone_io
